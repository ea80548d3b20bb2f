#pragma once
/// Parallel loops and reductions whose results do not depend on the number of threads, bit for bit:
/// every sum adds per-block partial sums in block order over blocks of a fixed size. The kernels of
/// the sparse solvers (csr.h, multigrid_cg.h) and the fair Morse function are built on them.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace genusmap::numeric {

/// The fixed block size of every reduction (and of the multigrid's hybrid Gauss-Seidel blocks).
inline constexpr std::size_t kBlock = 4096;

inline std::size_t num_blocks(std::size_t n) { return (n + kBlock - 1) / kBlock; }

/// body(begin, end) for the fixed blocks of 0..n, in parallel.
template <class Body>
void for_blocks(std::size_t n, const Body& body) {
  tbb::parallel_for(std::size_t{0}, num_blocks(n),
                    [&](std::size_t b) { body(b * kBlock, std::min(n, (b + 1) * kBlock)); });
}

/// body(i) for i < n, in parallel (any partition: for bodies that only write entry i).
template <class Body>
void for_rows(std::size_t n, const Body& body) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) body(i);
                    });
}

/// Sum over i < n of term(i), in a fixed association order.
template <class Term>
double deterministic_sum(std::size_t n, const Term& term) {
  std::vector<double> partial(num_blocks(n));
  for_blocks(n, [&](std::size_t begin, std::size_t end) {
    double s = 0;
    for (std::size_t i = begin; i < end; ++i) s += term(i);
    partial[begin / kBlock] = s;
  });
  double s = 0;
  for (double p : partial) s += p;
  return s;
}

/// Two sums at once: term(i) returns a pair.
template <class Term>
void deterministic_sums(std::size_t n, const Term& term, double& first, double& second) {
  std::vector<std::pair<double, double>> partial(num_blocks(n));
  for_blocks(n, [&](std::size_t begin, std::size_t end) {
    double s = 0, t = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const auto [a, b] = term(i);
      s += a;
      t += b;
    }
    partial[begin / kBlock] = {s, t};
  });
  first = second = 0;
  for (const auto& [a, b] : partial) {
    first += a;
    second += b;
  }
}

/// Maximum over i < n of term(i) and 0 (order-independent, but blocked like the sums).
template <class Term>
double parallel_max(std::size_t n, const Term& term) {
  std::vector<double> partial(num_blocks(n), 0.0);
  for_blocks(n, [&](std::size_t begin, std::size_t end) {
    double m = 0;
    for (std::size_t i = begin; i < end; ++i) m = std::max(m, term(i));
    partial[begin / kBlock] = m;
  });
  return partial.empty() ? 0.0 : *std::max_element(partial.begin(), partial.end());
}

/// a . b, deterministic_sum's association order. \pre a.size() == b.size().
inline double dot(std::span<const double> a, std::span<const double> b) {
  return deterministic_sum(a.size(), [&](std::size_t i) { return a[i] * b[i]; });
}

}  // namespace genusmap::numeric
