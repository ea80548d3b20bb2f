#include "morse_function.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

// Huge pages for scratch arrays on Linux; not under AddressSanitizer, which checks only the heap.
#if defined(__linux__) && !defined(__SANITIZE_ADDRESS__)
#include <sys/mman.h>
#define GENUSMAP_HUGE_PAGES 1
#endif

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "cotangent.h"
#include "errors.h"

namespace genusmap {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

thread_local MorseSolveStats last_stats;

// ---- Weights and tolerances -------------------------------------------------------------------

// Cotangent edge weights are clamped to this floor: non-negative weights give the discrete maximum
// principle, strictly positive ones its strict form. topology.md: with 1e-6 a direct solve gave
// exactly 1 minimum, 1 maximum and 2g saddles on 30 closed meshes, where plain cotangent weights
// failed on cow.off and knight-502v.off.
constexpr double kMinWeight = 1e-6;
// A zero-area corner would have an infinite cotangent: numeric::DegenerateCorner::kFloorSine caps
// |cot| at 1e10.

// Relative residuals |b - A x| / |b| of the iterative solve, one verified attempt each, every one
// continuing from the last. Measured with this solver (from zero): every procedural and shared mesh,
// cow.off included, verifies at 1e-3 already; topology.md saw spurious critical points on cow.off at
// 1e-6 with other preconditioners. 1e-6 leaves values within about 1e-7 of the direct solution.
constexpr double kTolerances[] = {1e-6, 1e-8, 1e-10, 1e-12, 1e-14};
constexpr int kMaxIterationsPerAttempt = 300;
// Systems this small are solved directly: as fast (measured on the public suite: 3-8 ms at 3-7k
// vertices either way), and exact.
constexpr int kDirectRows = 5000;

// ---- Scratch memory ----------------------------------------------------------------------------

// Large scratch arrays (from 1 MB) are whole, aligned transparent huge pages (Linux's "madvise"
// mode, Debian's default) and are not zero-filled on resize. Measured on the project's 2-core VMs:
// the first touch of fresh 4 KiB pages costs about 3 ms per MB, 30x more than with huge pages; a
// first 1M-face call took 0.61 s with ordinary pages, 0.38-0.49 s with huge ones.
template <class T>
struct ScratchAllocator {
  using value_type = T;
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
  static constexpr std::size_t kLarge = kHugePage / 2;  // from here on, whole aligned huge pages

  ScratchAllocator() = default;
  template <class U>
  ScratchAllocator(const ScratchAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
#if defined(GENUSMAP_HUGE_PAGES) && defined(MADV_HUGEPAGE)
    if (n * sizeof(T) >= kLarge) {
      // Map one huge page more than needed and trim to a huge-page-aligned run of whole pages.
      const std::size_t bytes = mapped_bytes(n);
      void* p = mmap(nullptr, bytes + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p == MAP_FAILED) throw std::bad_alloc();
      char* const base = static_cast<char*>(p);
      char* const aligned =
          base + (kHugePage - reinterpret_cast<std::uintptr_t>(base) % kHugePage) % kHugePage;
      if (aligned > base) munmap(base, std::size_t(aligned - base));
      if (base + kHugePage > aligned) munmap(aligned + bytes, std::size_t(base + kHugePage - aligned));
      madvise(aligned, bytes, MADV_HUGEPAGE);  // advice only: failure leaves ordinary pages
      return reinterpret_cast<T*>(aligned);
    }
#endif
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) noexcept {
#if defined(GENUSMAP_HUGE_PAGES) && defined(MADV_HUGEPAGE)
    if (n * sizeof(T) >= kLarge) {
      munmap(p, mapped_bytes(n));
      return;
    }
#endif
    std::allocator<T>().deallocate(p, n);
  }
  static std::size_t mapped_bytes(std::size_t n) {
    return (n * sizeof(T) + kHugePage - 1) / kHugePage * kHugePage;
  }
  // Default-initialise: every element is written before it is read.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const ScratchAllocator&, const ScratchAllocator&) { return true; }
};

template <class T>
using Array = std::vector<T, ScratchAllocator<T>>;

// ---- Deterministic parallel loops --------------------------------------------------------------

// Fixed block size: every reduction adds per-block partial sums in block order, and the hybrid
// Gauss-Seidel smoother sweeps these blocks, so the bits of every result are independent of the
// number of threads.
constexpr std::size_t kBlock = 4096;

std::size_t num_blocks(std::size_t n) { return (n + kBlock - 1) / kBlock; }

/// body(begin, end) for the fixed blocks of 0..n.
template <class Body>
void for_blocks(std::size_t n, const Body& body) {
  tbb::parallel_for(std::size_t{0}, num_blocks(n),
                    [&](std::size_t b) { body(b * kBlock, std::min(n, (b + 1) * kBlock)); });
}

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

/// Maximum over i < n of term(i) (order-independent, but blocked like the sums).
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

double dot(std::span<const double> a, std::span<const double> b) {
  return deterministic_sum(a.size(), [&](std::size_t i) { return a[i] * b[i]; });
}

// ---- Compressed sparse rows ------------------------------------------------------------------

/// Row-major sparse matrix, columns sorted within each row: Eigen's compressed format, so that
/// eigen() hands the same arrays to Eigen's solvers.
struct Csr {
  int rows = 0, cols = 0;
  Array<int> offset = Array<int>(1, 0);  // rows + 1
  Array<int> column;
  Array<double> value;

  int nonzeros() const { return offset.back(); }
  Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> eigen() const {
    return {rows, cols, nonzeros(), offset.data(), column.data(), value.data()};
  }
  double row_dot(std::size_t i, std::span<const double> x) const {
    double s = 0;
    for (int k = offset[i]; k < offset[i + 1]; ++k) s += value[k] * x[column[k]];
    return s;
  }
};

void prefix_sum(Array<int>& offset) {
  for (std::size_t i = 1; i < offset.size(); ++i) offset[i] += offset[i - 1];
}

/// y = A x.
void multiply(const Csr& a, std::span<const double> x, std::span<double> y) {
  for_rows(std::size_t(a.rows), [&](std::size_t i) { y[i] = a.row_dot(i, x); });
}

/// y += A x.
void multiply_add(const Csr& a, std::span<const double> x, std::span<double> y) {
  for_rows(std::size_t(a.rows), [&](std::size_t i) { y[i] += a.row_dot(i, x); });
}

/// r = b - A x.
void residual(const Csr& a, std::span<const double> x, std::span<const double> b, std::span<double> r) {
  for_rows(std::size_t(a.rows), [&](std::size_t i) { r[i] = b[i] - a.row_dot(i, x); });
}

Csr transpose(const Csr& a) {
  Csr t;
  t.rows = a.cols;
  t.cols = a.rows;
  t.offset.assign(std::size_t(t.rows) + 1, 0);
  for (int k = 0; k < a.nonzeros(); ++k) ++t.offset[a.column[k] + 1];
  prefix_sum(t.offset);
  t.column.resize(a.nonzeros());
  t.value.resize(a.nonzeros());
  Array<int> fill(t.offset.begin(), t.offset.end() - 1);
  for (int i = 0; i < a.rows; ++i)
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
      const int slot = fill[a.column[k]]++;
      t.column[slot] = i;
      t.value[slot] = a.value[k];
    }
  return t;
}

/// C = A B, row by row, each row summed in a fixed order (A's row, then B's rows). Columns are
/// sorted within rows only when `sorted` (an intermediate product needs no order).
Csr multiply(const Csr& a, const Csr& b, bool sorted) {
  struct Scratch {
    std::vector<int> mark;  // mark[j] == tag while the row of that tag is being formed
    std::vector<double> sum;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    return Scratch{std::vector<int>(b.cols, -1), std::vector<double>(b.cols)};
  });
  const std::size_t n = std::size_t(a.rows);
  Csr c;
  c.rows = a.rows;
  c.cols = b.cols;
  c.offset.resize(n + 1);
  c.offset[0] = 0;
  // Symbolic pass: the size of every row. Tags are the row indices.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      std::vector<int>& mark = scratch.local().mark;
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        int count = 0;
                        for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
                          for (int m = b.offset[a.column[k]]; m < b.offset[a.column[k] + 1]; ++m)
                            if (mark[b.column[m]] != int(i)) {
                              mark[b.column[m]] = int(i);
                              ++count;
                            }
                        c.offset[i + 1] = count;
                      }
                    });
  prefix_sum(c.offset);
  c.column.resize(c.nonzeros());
  c.value.resize(c.nonzeros());
  // Numeric pass. Its tags, -(i + 2), differ from the first pass's (>= 0) and from the initial -1.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Scratch& s = scratch.local();
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const int tag = -int(i) - 2;
                        int* cols = c.column.data() + c.offset[i];
                        int count = 0;
                        for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
                          const double aik = a.value[k];
                          for (int m = b.offset[a.column[k]]; m < b.offset[a.column[k] + 1]; ++m) {
                            const int j = b.column[m];
                            if (s.mark[j] != tag) {
                              s.mark[j] = tag;
                              s.sum[j] = aik * b.value[m];
                              cols[count++] = j;
                            } else {
                              s.sum[j] += aik * b.value[m];
                            }
                          }
                        }
                        if (sorted) std::sort(cols, cols + count);
                        for (int k = 0; k < count; ++k) c.value[c.offset[i] + k] = s.sum[cols[k]];
                      }
                    });
  return c;
}

Array<double> diagonal_of(const Csr& a) {
  Array<double> d(a.rows);
  for_rows(std::size_t(a.rows), [&](std::size_t i) {
    d[i] = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (a.column[k] == int(i)) d[i] = a.value[k];
  });
  return d;
}

// ---- Smoother ----------------------------------------------------------------------------------
//
// Gauss-Seidel within the fixed blocks of rows, Jacobi between them (values of other blocks are
// read as they were before the sweep, with the l1 diagonal below): parallel over blocks, and the
// same bits for any number of threads. A forward sweep before the coarse correction and a backward one after
// keep the V-cycle symmetric, as conjugate gradients want of a preconditioner.

/// 1 / (a_ii + sum of |a_ij| over the columns j outside row i's block): the l1 variant of hybrid
/// Gauss-Seidel (Baker, Falgout, Kolev, Yang, "Multigrid smoothers for ultraparallel computing",
/// SISC 2011), which makes the smoother convergent, and so the V-cycle positive definite, for any
/// symmetric positive-definite matrix; rows without couplings across blocks are plain Gauss-Seidel.
Array<double> l1_inverse_diagonal(const Csr& a) {
  Array<double> d(a.rows);
  for_blocks(std::size_t(a.rows), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      double diagonal = 0, across = 0;
      for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
        const std::size_t j = std::size_t(a.column[k]);
        if (j == i)
          diagonal = a.value[k];
        else if (j < begin || j >= end)
          across += std::abs(a.value[k]);
      }
      d[i] = 1.0 / (diagonal + across);
    }
  });
  return d;
}

/// x = one forward sweep from x = 0.
void forward_sweep_from_zero(const Csr& a, std::span<const double> inverse_diagonal,
                             std::span<const double> b, std::span<double> x) {
  const int* column = a.column.data();
  const double* value = a.value.data();
  for_blocks(std::size_t(a.rows), [&](std::size_t begin, std::size_t end) {
    const int lo = int(begin);
    for (int i = lo; i < int(end); ++i) {
      // Columns are sorted, and only this block's rows before i are non-zero yet.
      int k = a.offset[i];
      const int stop = a.offset[i + 1];
      while (k < stop && column[k] < lo) ++k;
      double s = b[i];
      for (; k < stop && column[k] < i; ++k) s -= value[k] * x[column[k]];
      x[i] = s * inverse_diagonal[i];
    }
  });
}

/// x += one backward sweep; `before` receives a copy of x.
void backward_sweep(const Csr& a, std::span<const double> inverse_diagonal, std::span<const double> b,
                    std::span<double> x, std::span<double> before) {
  for_rows(x.size(), [&](std::size_t i) { before[i] = x[i]; });
  const int* column = a.column.data();
  const double* value = a.value.data();
  for_blocks(std::size_t(a.rows), [&](std::size_t begin, std::size_t end) {
    const int lo = int(begin), hi = int(end);
    for (int i = hi; i-- > lo;) {
      // Sorted columns: other blocks', this block's, other blocks' again.
      int k = a.offset[i];
      const int stop = a.offset[i + 1];
      double s = b[i];
      for (; k < stop && column[k] < lo; ++k) s -= value[k] * before[column[k]];
      for (; k < stop && column[k] < hi; ++k) s -= value[k] * x[column[k]];
      for (; k < stop; ++k) s -= value[k] * before[column[k]];
      x[i] += s * inverse_diagonal[i];
    }
  });
}

// ---- Smoothed aggregation multigrid ------------------------------------------------------------
//
// Vanek, Mandel, Brezina, "Algebraic multigrid by smoothed aggregation for second and fourth order
// elliptic problems" (Computing 1996): aggregates of strongly coupled unknowns, their indicator
// vectors smoothed by one damped Jacobi step of the filtered matrix as the prolongation, Galerkin
// coarse operators R A P with R = P^T. One V(1,1)-cycle preconditions each conjugate-gradient
// iteration. All kernels are row by row or over fixed blocks; the aggregation is one sequential
// greedy pass in row order: the hierarchy does not depend on the thread count.

constexpr double kStrongCoupling = 0.08;  // |a_ij| > eps sqrt(a_ii a_jj), halved on every level
constexpr int kCoarsestRows = 1000;       // factorised by a sparse Cholesky decomposition
constexpr int kMaxLevels = 16;

/// Aggregate of every row (Vanek et al.'s three greedy passes); `count` receives their number.
Array<int> aggregate(const Csr& a, const Array<char>& strong, int& count) {
  const int n = a.rows;
  Array<int> agg(n, -1);
  count = 0;
  // 1: a row whose strong neighbours are all free starts an aggregate with them.
  for (int i = 0; i < n; ++i) {
    if (agg[i] != -1) continue;
    bool free = true, any = false;
    for (int k = a.offset[i]; k < a.offset[i + 1] && free; ++k)
      if (strong[k]) {
        any = true;
        free = agg[a.column[k]] == -1;
      }
    if (!free || !any) continue;
    agg[i] = count;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k]) agg[a.column[k]] = count;
    ++count;
  }
  // 2: the others join the aggregate of their strongest neighbour from pass 1 (read from `agg`,
  // written to `joined`: no chains).
  Array<int> joined(n, -1);
  for (int i = 0; i < n; ++i) {
    if (agg[i] != -1) continue;
    double best = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k] && agg[a.column[k]] != -1 && std::abs(a.value[k]) > best) {
        best = std::abs(a.value[k]);
        joined[i] = agg[a.column[k]];
      }
  }
  for (int i = 0; i < n; ++i)
    if (joined[i] != -1) agg[i] = joined[i];
  // 3: rows still alone form aggregates with their free strong neighbours, or on their own.
  for (int i = 0; i < n; ++i) {
    if (agg[i] != -1) continue;
    agg[i] = count;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k] && agg[a.column[k]] == -1) agg[a.column[k]] = count;
    ++count;
  }
  return agg;
}

/// P = (I - omega D_F^-1 A_F) T: T the aggregates' indicator columns, A_F the matrix with its weak
/// couplings lumped onto the diagonal (row sums kept), omega = 4 / (3 rho(D_F^-1 A_F)).
Csr smoothed_prolongation(const Csr& a, double theta) {
  const std::size_t n = std::size_t(a.rows);
  const Array<double> d = diagonal_of(a);
  Array<char> strong(a.nonzeros());
  Array<double> filtered(n);
  for_rows(n, [&](std::size_t i) {
    double df = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
      const int j = a.column[k];
      const double v = a.value[k];
      strong[k] = j != int(i) && v * v > theta * theta * d[i] * d[j];
      if (!strong[k]) df += v;
    }
    // Lumping can leave a tiny diagonal on Galerkin levels with positive couplings.
    filtered[i] = df > 0.1 * d[i] ? df : d[i];
  });
  int count = 0;
  const Array<int> agg = aggregate(a, strong, count);

  // Gershgorin: a safe bound, 2 on a Laplacian with non-negative row sums.
  const double rho = parallel_max(n, [&](std::size_t i) {
    double s = filtered[i];
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k]) s += std::abs(a.value[k]);
    return s / filtered[i];
  });
  const double omega = 4.0 / (3.0 * rho);

  // Row i has an entry for its own aggregate and those of its strong neighbours.
  auto row_entries = [&](std::size_t i, int* cols, double* vals) {
    int m = 0;
    auto add = [&](int col, double v) {
      for (int q = 0; q < m; ++q)
        if (cols[q] == col) {
          if (vals) vals[q] += v;
          return;
        }
      // Insertion keeps the row sorted.
      int q = m++;
      for (; q > 0 && cols[q - 1] > col; --q) {
        cols[q] = cols[q - 1];
        if (vals) vals[q] = vals[q - 1];
      }
      cols[q] = col;
      if (vals) vals[q] = v;
    };
    const double scale = omega / filtered[i];
    add(agg[i], 1.0 - omega);
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k]) add(agg[a.column[k]], -scale * a.value[k]);
    return m;
  };
  Csr p;
  p.rows = int(n);
  p.cols = count;
  p.offset.resize(n + 1);
  p.offset[0] = 0;
  for_rows(n, [&](std::size_t i) {
    // At most one entry per coupling of row i (its diagonal included).
    const int degree = a.offset[i + 1] - a.offset[i];
    int small[32];
    std::vector<int> large(degree > 32 ? degree : 0);
    p.offset[i + 1] = row_entries(i, degree > 32 ? large.data() : small, nullptr);
  });
  prefix_sum(p.offset);
  p.column.resize(p.nonzeros());
  p.value.resize(p.nonzeros());
  for_rows(n, [&](std::size_t i) { row_entries(i, &p.column[p.offset[i]], &p.value[p.offset[i]]); });
  return p;
}

struct Level {
  Csr a;  // empty on the finest level, whose matrix belongs to the caller
  Array<double> inverse_diagonal;
  Csr p, r;                     // prolongation from and restriction to the next coarser level
  Array<double> x, b, scratch;  // cycle storage
};

class SmoothedAggregation {
public:
  /// \pre fine is symmetric positive definite and outlives this object.
  explicit SmoothedAggregation(const Csr& fine) : fine_(fine) {
    levels_.emplace_back();
    double theta = kStrongCoupling;
    while (matrix(levels_.size() - 1).rows > kCoarsestRows && int(levels_.size()) < kMaxLevels) {
      const Csr& a = matrix(levels_.size() - 1);
      Csr p = smoothed_prolongation(a, theta);
      if (p.cols > 0.8 * p.rows) break;  // coarsening stalls: factorise this level
      Csr r = transpose(p);
      Csr coarse = multiply(r, multiply(a, p, false), true);
      levels_.back().p = std::move(p);
      levels_.back().r = std::move(r);
      levels_.emplace_back();
      levels_.back().a = std::move(coarse);
      theta *= 0.5;
    }
    for (std::size_t l = 0; l < levels_.size(); ++l) {
      Level& level = levels_[l];
      const std::size_t n = std::size_t(matrix(l).rows);
      level.inverse_diagonal = l1_inverse_diagonal(matrix(l));
      if (l > 0) {
        level.x.resize(n);
        level.b.resize(n);
      }
      level.scratch.resize(n);
    }
    const Eigen::SparseMatrix<double> coarsest = matrix(levels_.size() - 1).eigen();
    coarsest_.compute(coarsest);
  }
  SmoothedAggregation(const SmoothedAggregation&) = delete;
  SmoothedAggregation& operator=(const SmoothedAggregation&) = delete;

  /// False when the coarsest level cannot be factorised (a singular system: a disconnected mesh).
  bool usable() const { return coarsest_.info() == Eigen::Success; }
  const Csr& matrix(std::size_t level = 0) const { return level == 0 ? fine_ : levels_[level].a; }

  /// z = M^-1 r: one V-cycle from a zero guess.
  void apply(std::span<const double> r, std::span<double> z) { cycle(0, r, z); }

private:
  void cycle(std::size_t l, std::span<const double> b, std::span<double> x) {
    if (l + 1 == levels_.size()) {
      const Eigen::Index n = Eigen::Index(b.size());
      Eigen::Map<Eigen::VectorXd>(x.data(), n) =
          coarsest_.solve(Eigen::Map<const Eigen::VectorXd>(b.data(), n));
      return;
    }
    Level& level = levels_[l];
    Level& coarse = levels_[l + 1];
    const Csr& a = matrix(l);
    forward_sweep_from_zero(a, level.inverse_diagonal, b, x);
    residual(a, x, b, level.scratch);
    multiply(level.r, level.scratch, coarse.b);
    cycle(l + 1, coarse.b, coarse.x);
    multiply_add(level.p, coarse.x, x);
    backward_sweep(a, level.inverse_diagonal, b, x, level.scratch);
  }

  const Csr& fine_;
  std::vector<Level> levels_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> coarsest_;
};

struct IterationResult {
  int iterations = 0;
  double residual = 0;  // true relative residual |b - A x| / |b|
};

/// Preconditioned conjugate gradients from x until |r| <= tol |b|, with the Polak-Ribiere beta
/// (flexible CG), so that the last bits of asymmetry of the Galerkin operators cannot stall it.
/// Stops early at the rounding floor (the residual not halved in 25 iterations) or on a breakdown.
IterationResult conjugate_gradients(SmoothedAggregation& mg, std::span<const double> b, std::span<double> x,
                                    double tol, int max_iterations) {
  const Csr& a = mg.matrix();
  const std::size_t n = b.size();
  Array<double> r(n), r_old(n), z(n), p(n), q(n);
  IterationResult result;
  const double b_norm = std::sqrt(dot(b, b));
  if (b_norm == 0) {
    std::fill(x.begin(), x.end(), 0.0);
    return result;
  }
  residual(a, x, b, r);
  double r_norm = std::sqrt(dot(r, r));
  if (r_norm > tol * b_norm) {
    mg.apply(r, z);
    for_rows(n, [&](std::size_t i) { p[i] = z[i]; });
    double rz = dot(r, z);
    double best = r_norm;
    int since_best = 0;
    while (result.iterations < max_iterations && rz > 0) {
      // q = A p with p.q in the same pass; then x, r and r.r in one pass.
      const double pq = deterministic_sum(n, [&](std::size_t i) {
        q[i] = a.row_dot(i, p);
        return p[i] * q[i];
      });
      if (!(pq > 0)) break;
      const double alpha = rz / pq;
      r_norm = std::sqrt(deterministic_sum(n, [&](std::size_t i) {
        x[i] += alpha * p[i];
        r_old[i] = r[i];
        r[i] -= alpha * q[i];
        return r[i] * r[i];
      }));
      ++result.iterations;
      if (r_norm <= tol * b_norm) break;
      if (r_norm < 0.5 * best) {
        best = r_norm;
        since_best = 0;
      } else if (++since_best >= 25) {
        break;
      }
      mg.apply(r, z);
      double rz_new = 0, r_old_z = 0;
      deterministic_sums(
          n,
          [&](std::size_t i) {
            return std::pair{r[i] * z[i], r_old[i] * z[i]};
          },
          rz_new, r_old_z);
      const double beta = (rz_new - r_old_z) / rz;
      rz = rz_new;
      for_rows(n, [&](std::size_t i) { p[i] = z[i] + beta * p[i]; });
    }
  }
  residual(a, x, b, r);  // the recurrence drifts from the true residual at tight tolerances
  result.residual = std::sqrt(dot(r, r)) / b_norm;
  return result;
}

// ---- The Dirichlet problem -------------------------------------------------------------------

/// The unknowns: every vertex but the two fixed ones, in vertex order.
struct FreeNumbering {
  Index lo = 0, hi = 0;  // the fixed vertices, lo < hi
  Index free_of(Index v) const { return v - (v > lo) - (v > hi); }
  Index vertex_of(Index i) const {
    Index v = i;
    if (v >= lo) ++v;
    if (v >= hi) ++v;
    return v;
  }
};

void atomic_min(std::atomic<Index>& target, Index value) {
  Index current = target.load(std::memory_order_relaxed);
  while (value < current && !target.compare_exchange_weak(current, value)) {
  }
}

/// \throw InvalidInput unless every vertex has a closed fan of faces around it.
void require_closed(const Mesh& mesh) {
  std::atomic<Index> unused{kInvalid}, open{kInvalid};
  tbb::parallel_for(tbb::blocked_range<Index>(0, mesh.num_vertices(), 4096),
                    [&](const tbb::blocked_range<Index>& r) {
                      for (Index v = r.begin(); v != r.end(); ++v) {
                        if (mesh.vertex_corner(v) == kInvalid)
                          atomic_min(unused, v);
                        else if (mesh.is_boundary_vertex(v))
                          atomic_min(open, v);
                      }
                    });
  if (open != kInvalid)
    throw InvalidInput("vertex " + std::to_string(open.load()) +
                       " is on a boundary: a fair Morse function needs a closed surface");
  if (unused != kInvalid)
    throw InvalidInput("vertex " + std::to_string(unused.load()) +
                       " belongs to no face: a fair Morse function needs one closed surface");
}

/// Edge-connected components, for the message of a failed solve only.
Index count_components(const Mesh& mesh) {
  std::vector<Index> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), Index{0});
  auto root = [&](Index v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  Index components = mesh.num_vertices();
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index a = root(mesh.vertex(c)), b = root(mesh.vertex(Mesh::next(c)));
    if (a != b) {
      parent[std::max(a, b)] = std::min(a, b);
      --components;
    }
  }
  return components;
}

/// L u = 0 at the free vertices, u(minimum) = 0, u(maximum) = 1, with the fixed rows and columns
/// eliminated: a symmetric positive-definite matrix (on a connected mesh) and b = the weights of
/// the edges to the maximum.
struct DirichletSystem {
  Csr matrix;
  Array<double> rhs;
  FreeNumbering numbering;
};

DirichletSystem assemble(const Mesh& mesh, Index minimum, Index maximum) {
  DirichletSystem s;
  s.numbering = {std::min(minimum, maximum), std::max(minimum, maximum)};
  const Index n = mesh.num_vertices() - 2;
  Csr& a = s.matrix;
  a.rows = a.cols = int(n);
  a.offset.resize(std::size_t(n) + 1);
  a.offset[0] = 0;
  s.rhs.resize(n);
  for_rows(n, [&](std::size_t i) {
    const Index start = mesh.vertex_corner(s.numbering.vertex_of(Index(i)));
    int count = 1;
    for (Index c = start;;) {
      const Index u = mesh.vertex(Mesh::next(c));
      count += u != minimum && u != maximum;
      c = mesh.swing_next(c);
      if (c == start) break;
    }
    a.offset[i + 1] = count;
  });
  prefix_sum(a.offset);
  a.column.resize(a.nonzeros());
  a.value.resize(a.nonzeros());
  Array<double> cot(mesh.num_corners());
  tbb::parallel_for(tbb::blocked_range<Index>(0, mesh.num_corners(), 4096),
                    [&](const tbb::blocked_range<Index>& r) {
                      for (Index c = r.begin(); c != r.end(); ++c)
                        cot[c] = numeric::corner_cotangent(mesh, c, numeric::DegenerateCorner::kFloorSine);
                    });
  // Weight of the edge vertex(c) -> vertex(next(c)): half the cotangents at its two opposite
  // corners, clamped. Both ends add the same two numbers, so the matrix is exactly symmetric.
  auto edge_weight = [&](Index c) {
    const Index e = Mesh::prev(c);
    const double w = 0.5 * (cot[e] + cot[mesh.opposite(e)]);
    return w >= kMinWeight ? w : kMinWeight;  // also replaces NaN
  };
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 1024), [&](const tbb::blocked_range<Index>& r) {
    std::vector<std::pair<int, double>> row;
    for (Index i = r.begin(); i != r.end(); ++i) {
      const Index start = mesh.vertex_corner(s.numbering.vertex_of(i));
      row.clear();
      double diagonal = 0, rhs = 0;
      for (Index c = start;;) {
        const Index u = mesh.vertex(Mesh::next(c));
        const double w = edge_weight(c);
        diagonal += w;
        if (u == maximum)
          rhs += w;
        else if (u != minimum)
          row.emplace_back(int(s.numbering.free_of(u)), -w);
        c = mesh.swing_next(c);
        if (c == start) break;
      }
      row.emplace_back(int(i), diagonal);
      std::sort(row.begin(), row.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
      const int o = a.offset[i];
      for (std::size_t k = 0; k < row.size(); ++k) {
        a.column[o + k] = row[k].first;
        a.value[o + k] = row[k].second;
      }
      s.rhs[i] = rhs;
    }
  });
  return s;
}

// ---- Critical points ---------------------------------------------------------------------------

/// Lower-link components of every vertex under the strict total order below(u, v); the critical
/// vertices sorted by that order.
template <class Below>
CriticalPoints classify(const Mesh& mesh, const Below& below) {
  assert(mesh.has_corner_table());
  const Index nv = mesh.num_vertices();
  struct Found {
    Index vertex;
    Index components;  // of the lower link; kInvalid: the whole link (a maximum)
  };
  std::vector<std::vector<Found>> found(num_blocks(nv));
  for_blocks(nv, [&](std::size_t begin, std::size_t end) {
    std::vector<Found>& out = found[begin / kBlock];
    for (Index v = Index(begin); v < Index(end); ++v) {
      const Index start = mesh.vertex_corner(v);
      if (start == kInvalid) continue;
      // The link is a cycle: count its runs of lower vertices.
      const bool first = below(mesh.vertex(Mesh::next(start)), v);
      bool previous = first;
      Index lower = first, size = 1, components = 0;
      for (Index c = mesh.swing_next(start); c != start; c = mesh.swing_next(c)) {
        assert(c != kInvalid);
        const bool is_lower = below(mesh.vertex(Mesh::next(c)), v);
        components += is_lower && !previous;
        lower += is_lower;
        ++size;
        previous = is_lower;
      }
      components += first && !previous;
      if (lower == 0)
        out.push_back({v, 0});
      else if (lower == size)
        out.push_back({v, kInvalid});
      else if (components >= 2)
        out.push_back({v, components});
    }
  });
  std::vector<Found> all;
  for (const auto& block : found) all.insert(all.end(), block.begin(), block.end());
  std::sort(all.begin(), all.end(),
            [&](const Found& l, const Found& r) { return below(l.vertex, r.vertex); });
  CriticalPoints cp;
  cp.vertices.reserve(all.size());
  for (const Found& f : all) {
    cp.vertices.push_back(f.vertex);
    if (f.components == 0) {
      cp.type.push_back(CriticalType::kMinimum);
      cp.multiplicity.push_back(1);
      ++cp.minima;
    } else if (f.components == kInvalid) {
      cp.type.push_back(CriticalType::kMaximum);
      cp.multiplicity.push_back(1);
      ++cp.maxima;
    } else {
      cp.type.push_back(CriticalType::kSaddle);
      cp.multiplicity.push_back(std::uint8_t(std::min<Index>(f.components - 1, 255)));
      cp.saddles += f.components - 1;
    }
  }
  return cp;
}

/// Simulation of Simplicity: by value, ties by vertex index. The same order as the ranks built from
/// it, so classifying with it is classify_critical_points() without the sort.
struct SosBelow {
  std::span<const double> f;
  bool operator()(Index u, Index v) const { return f[u] < f[v] || (f[u] == f[v] && u < v); }
};

}  // namespace

CriticalPoints classify_critical_points(const Mesh& mesh, std::span<const Index> rank) {
  assert(rank.size() == mesh.num_vertices());
  return classify(mesh, [rank](Index u, Index v) { return rank[u] < rank[v]; });
}

MorseFunction fair_morse_function(const Mesh& mesh, const Orientation& orientation) {
  assert(mesh.has_corner_table());
  const auto start_time = Clock::now();
  MorseSolveStats stats;
  const Index nv = mesh.num_vertices();
  require_closed(mesh);
  // Closed and orientable (it has a corner table), so chi = 2 (components - genus).
  const long long chi = (long long)nv - mesh.num_corners() / 2 + mesh.num_faces();
  if (nv < 4 || chi > 2)
    throw InvalidInput(
        "a fair Morse function needs one connected surface; this mesh has Euler characteristic " +
        std::to_string(chi) + ", so several components");
  if (3ull * mesh.num_corners() + nv > std::uint64_t(std::numeric_limits<int>::max()))
    throw InvalidInput("a mesh of " + std::to_string(mesh.num_faces()) +
                       " faces is too large for the Morse function solver's 32-bit sparse indices");
  const Index genus = Index((2 - chi) / 2);

  // Screen height, and the fixed vertices: first and last in its SoS order.
  Array<double> height(nv);
  {
    const Eigen::Vector3d up = orientation.rotation.row(1);
    const auto x = mesh.x(), y = mesh.y(), z = mesh.z();
    for_rows(nv, [&](std::size_t v) { height[v] = up.x() * x[v] + up.y() * y[v] + up.z() * z[v]; });
  }
  // NaN or infinite coordinates make some height non-finite (0 * inf is NaN too).
  if (parallel_max(nv, [&](std::size_t v) { return std::isfinite(height[v]) ? 0.0 : 1.0; }) > 0)
    throw InvalidInput("the mesh has non-finite vertex coordinates");
  const SosBelow height_below{height};
  using Extremes = std::pair<Index, Index>;
  // Plain variables, not a structured binding: lambdas below use them, which clang 14 refuses.
  const Extremes extremes = tbb::parallel_reduce(
      tbb::blocked_range<Index>(0, nv), Extremes{0, 0},
      [&](const tbb::blocked_range<Index>& r, Extremes e) {
        for (Index v = r.begin(); v != r.end(); ++v) {
          if (height_below(v, e.first)) e.first = v;
          if (height_below(e.second, v)) e.second = v;
        }
        return e;
      },
      [&](Extremes l, Extremes r) {
        return Extremes{height_below(r.first, l.first) ? r.first : l.first,
                        height_below(l.second, r.second) ? r.second : l.second};
      });
  const Index minimum = extremes.first, maximum = extremes.second;

  const DirichletSystem system = assemble(mesh, minimum, maximum);
  const Index n = nv - 2;
  stats.assembly_seconds = seconds_since(start_time);

  MorseFunction result;
  result.minimum = minimum;
  result.maximum = maximum;
  result.value.resize(nv);
  result.value[minimum] = 0.0;
  result.value[maximum] = 1.0;
  auto scatter = [&](std::span<const double> x) {
    for_rows(n, [&](std::size_t i) { result.value[system.numbering.vertex_of(Index(i))] = x[i]; });
  };
  CriticalPoints cp;
  bool finite = true;
  auto verified = [&] {
    // A broken solve can leave NaN, which no order (and no sort) can take.
    finite = parallel_max(nv, [&](std::size_t v) { return std::isfinite(result.value[v]) ? 0.0 : 1.0; }) == 0;
    if (!finite) return false;
    cp = classify(mesh, SosBelow{result.value});
    // minima - saddles + maxima = chi holds for any order; the saddles are counted all the same.
    return cp.minima == 1 && cp.maxima == 1 && cp.saddles == 2 * genus && cp.vertices.front() == minimum &&
           cp.vertices.back() == maximum;
  };

  const auto solve_start = Clock::now();
  bool ok = false;
  if (int(n) > kDirectRows) {
    // From zero: the screen height rescaled to the fixed values is no better a start (measured: the
    // same iteration counts, give or take one), the harmonic function having log-like peaks at the
    // fixed vertices that the height lacks.
    Array<double> x(n);
    for_rows(n, [&](std::size_t i) { x[i] = 0; });
    SmoothedAggregation mg(system.matrix);
    stats.setup_seconds = seconds_since(solve_start);
    stats.attempts = 0;
    for (double tol : kTolerances) {
      if (!mg.usable()) break;
      const IterationResult it = conjugate_gradients(mg, system.rhs, x, tol, kMaxIterationsPerAttempt);
      stats.iterations += it.iterations;
      stats.residual = it.residual;
      ++stats.attempts;
      scatter(x);
      if ((ok = verified())) break;
    }
  }
  bool factorised = true;
  if (!ok) {
    // The whole solve below the multigrid's size, and the last resort above it.
    const Eigen::SparseMatrix<double> matrix = system.matrix.eigen();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
    factorised = ldlt.info() == Eigen::Success;
    if (factorised) {
      const Eigen::Map<const Eigen::VectorXd> b(system.rhs.data(), Eigen::Index(n));
      const Eigen::VectorXd x = ldlt.solve(b);
      scatter(std::span<const double>(x.data(), n));
      const double b_norm = b.norm();
      stats.residual = b_norm > 0 ? (b - matrix * x).norm() / b_norm : 0;
      ok = verified();
    }
    stats.direct = true;
    if (int(n) > kDirectRows) ++stats.attempts;
  }
  stats.solve_seconds = seconds_since(solve_start);
  last_stats = stats;
  if (!ok) {
    const Index components = count_components(mesh);
    if (components > 1)
      throw TopologyError("the mesh has " + std::to_string(components) +
                          " components: a fair Morse function needs one connected surface");
  }
  if (!factorised || (!ok && !finite))
    throw TopologyError(
        "the Morse function system of this mesh is singular or gives non-finite values even "
        "when solved directly: its geometry is degenerate");
  if (!ok)
    throw TopologyError(
        "the fair Morse function of this mesh has " + std::to_string(cp.minima) + " minima, " +
        std::to_string(cp.maxima) + " maxima and " + std::to_string(cp.saddles) +
        " saddles even after a direct solve, where 1, 1 and 2g = " + std::to_string(2 * genus) +
        " are expected: its geometry is beyond a harmonic height function in double precision "
        "(a long thin dead end, or degenerate triangles)");

  // A single minimum and maximum at the fixed vertices put every value in [0, 1].
  struct Key {
    double value;
    Index vertex;
    bool operator<(const Key& o) const { return value < o.value || (value == o.value && vertex < o.vertex); }
  };
  Array<Key> keys(nv);
  for_rows(nv, [&](std::size_t v) { keys[v] = {result.value[v], Index(v)}; });
  tbb::parallel_sort(keys.begin(), keys.end());
  result.order.resize(nv);
  result.rank.resize(nv);
  for_rows(nv, [&](std::size_t i) {
    result.order[i] = keys[i].vertex;
    result.rank[keys[i].vertex] = Index(i);
  });
  return result;
}

MorseSolveStats last_morse_solve_stats() { return last_stats; }

}  // namespace genusmap
