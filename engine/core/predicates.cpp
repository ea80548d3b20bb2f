#include "predicates.h"

#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <utility>

namespace genusmap {

// ---- Exact orientation ---------------------------------------------------------------------
//
// Shewchuk, "Adaptive precision floating-point arithmetic and fast robust geometric predicates"
// (1997): a floating-point filter, then the six products of the determinant as two-doubles
// (TwoProduct, exact with a fused multiply-add) summed into a nonoverlapping expansion. Exact
// unless a product overflows or underflows (coordinates within 2^+-480 of 1, or zero, are safe).

namespace {

/// Shewchuk's ccwerrboundA: |det - exact| <= kOrientErrorBound * (|detleft| + |detright|).
constexpr double kEpsilon = 0x1p-53;
constexpr double kOrientErrorBound = (3.0 + 16.0 * kEpsilon) * kEpsilon;

/// x + y == a + b exactly, x = fl(a + b) (Knuth's TwoSum).
void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double b_virtual = x - a;
  const double a_virtual = x - b_virtual;
  y = (a - a_virtual) + (b - b_virtual);
}

/// Sign of a sum of doubles, exactly: Shewchuk's Grow-Expansion keeps the partial sum as a
/// nonoverlapping expansion (components increasing in magnitude), whose sign is that of its most
/// significant nonzero component.
template <std::size_t N>
int exact_sign_of_sum(const std::array<double, N>& terms) {
  std::array<double, N> expansion{};
  std::size_t length = 0;
  for (double q : terms) {
    for (std::size_t i = 0; i < length; ++i) {
      double sum, error;
      two_sum(q, expansion[i], sum, error);
      expansion[i] = error;
      q = sum;
    }
    expansion[length++] = q;
  }
  for (std::size_t i = length; i-- > 0;)
    if (expansion[i] != 0) return expansion[i] > 0 ? 1 : -1;
  return 0;
}

/// Exact sign of ax by - ax cy + bx cy - bx ay + cx ay - cx by.
int exact_orient2d_sign(const double* a, const double* b, const double* c) {
  const std::array<std::pair<double, double>, 6> products = {
      {{a[0], b[1]}, {-a[0], c[1]}, {b[0], c[1]}, {-b[0], a[1]}, {c[0], a[1]}, {-c[0], b[1]}}};
  std::array<double, 12> terms;
  for (std::size_t i = 0; i < products.size(); ++i) {
    const auto [u, v] = products[i];
    const double p = u * v;
    terms[2 * i] = p;
    terms[2 * i + 1] = std::fma(u, v, -p);  // TwoProduct: p + error == u v exactly
  }
  return exact_sign_of_sum(terms);
}

int compare(double u, double v) { return u < v ? -1 : (u > v ? 1 : 0); }

}  // namespace

int orient2d_exact(const double* a, const double* b, const double* c) {
  const double detleft = (a[0] - c[0]) * (b[1] - c[1]);
  const double detright = (a[1] - c[1]) * (b[0] - c[0]);
  const double det = detleft - detright;
  const double bound = kOrientErrorBound * (std::abs(detleft) + std::abs(detright));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  return exact_orient2d_sign(a, b, c);
}

int orient2d_sos(const double* a, Index ia, const double* b, Index ib, const double* c, Index ic) {
  assert(ia != ib && ib != ic && ia != ic);
  if (const int s = orient2d_exact(a, b, c); s != 0) return s;

  // Simulation of Simplicity (Edelsbrunner-Muecke): rows (x, y, 1) sorted by vertex index
  // i < j < k, perturbed by x_i >> y_i >> x_j >> y_j >> x_k >> y_k. The perturbed determinant's
  // leading coefficients are its partial derivatives by x_i, y_i, x_j, then the mixed
  // derivative by y_i and x_j (the terms of x_i y_i and x_i x_j vanish): y_j - y_k, x_k - x_j,
  // y_k - y_i, then -1.
  std::array<std::pair<Index, const double*>, 3> rows = {{{ia, a}, {ib, b}, {ic, c}}};
  int parity = 1;
  auto order = [&](std::size_t u, std::size_t v) {
    if (rows[u].first > rows[v].first) {
      std::swap(rows[u], rows[v]);
      parity = -parity;
    }
  };
  order(0, 1);
  order(1, 2);
  order(0, 1);
  const double *pi = rows[0].second, *pj = rows[1].second, *pk = rows[2].second;
  int s = compare(pj[1], pk[1]);
  if (s == 0) s = compare(pk[0], pj[0]);
  if (s == 0) s = compare(pk[1], pi[1]);
  if (s == 0) s = -1;
  return parity * s;
}

}  // namespace genusmap
