// Exact orientation predicates: orient2d_exact and orient2d_sos against exact integer, long double
// and polynomial oracles, on nearly collinear points where doubles fail and on ties broken by
// Simulation of Simplicity.
#include "predicates.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <vector>

using namespace genusmap;

namespace {

using Int128 = __int128;

int sign_of(Int128 v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); }

int orient(const std::array<double, 2>& a, Index ia, const std::array<double, 2>& b, Index ib,
           const std::array<double, 2>& c, Index ic) {
  return orient2d_sos(a.data(), ia, b.data(), ib, c.data(), ic);
}

/// The textbook double formula, with its rounding errors.
int naive_sign(const std::array<double, 2>& a, const std::array<double, 2>& b,
               const std::array<double, 2>& c) {
  const double det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
  return det > 0 ? 1 : (det < 0 ? -1 : 0);
}

/// Exact sign for integer coordinates below 2^60 in magnitude.
int integer_sign(const std::array<Int128, 2>& a, const std::array<Int128, 2>& b,
                 const std::array<Int128, 2>& c) {
  return sign_of((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

// ---- An independent Simulation of Simplicity oracle --------------------------------------------
// Point v is perturbed to (x + e^(2^(2v)), y + e^(2^(2v+1))); the determinant of the rows
// (x, y, 1) is expanded as a polynomial in e, and its sign for tiny e > 0 is the sign of the lowest
// nonzero coefficient. Nothing here uses the closed form the engine implements.
using Poly = std::map<std::int64_t, long long>;  // exponent of e -> coefficient

Poly times(const Poly& p, const Poly& q) {
  Poly r;
  for (const auto& [ea, ca] : p)
    for (const auto& [eb, cb] : q) r[ea + eb] += ca * cb;
  return r;
}

int sos_oracle(const std::array<std::array<long long, 2>, 3>& p, const std::array<Index, 3>& index) {
  std::array<std::array<Poly, 3>, 3> m;
  for (int r = 0; r < 3; ++r) {
    m[r][0] = {{0, p[r][0]}, {std::int64_t{1} << (2 * index[r]), 1}};
    m[r][1] = {{0, p[r][1]}, {std::int64_t{1} << (2 * index[r] + 1), 1}};
    m[r][2] = {{0, 1}};
  }
  Poly det;
  const std::array<std::array<int, 3>, 6> perms = {
      {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}}};
  for (int k = 0; k < 6; ++k) {
    const long long s = k < 3 ? 1 : -1;
    const auto& s3 = perms[k];
    for (const auto& [e, c] : times(times(m[0][s3[0]], m[1][s3[1]]), m[2][s3[2]])) det[e] += s * c;
  }
  for (const auto& [e, c] : det)
    if (c != 0) return c > 0 ? 1 : -1;
  return 0;
}

}  // namespace

TEST_CASE("orient2d_sos is exact on nearly collinear points where doubles fail", "[predicates]") {
  // Shewchuk's example: a moves by single ulps near (0.5, 0.5) off the line through b and c.
  const double ulp = std::ldexp(1.0, -53);
  const std::array<double, 2> b = {12, 12}, c = {24, 24};
  const Int128 scale = Int128{1} << 53;  // every coordinate is an integer multiple of 2^-53
  const std::array<Int128, 2> bi = {12 * scale, 12 * scale}, ci = {24 * scale, 24 * scale};
  int naive_wrong = 0, collinear = 0;
  for (int i = 0; i < 256; ++i)
    for (int j = 0; j < 256; ++j) {
      const std::array<double, 2> a = {0.5 + i * ulp, 0.5 + j * ulp};
      const std::array<Int128, 2> ai = {scale / 2 + i, scale / 2 + j};
      const int exact = integer_sign(ai, bi, ci);
      const int got = orient(a, 0, b, 1, c, 2);
      INFO("i " << i << ", j " << j);
      REQUIRE(got != 0);
      if (exact != 0)
        REQUIRE(got == exact);
      else
        ++collinear;
      naive_wrong += naive_sign(a, b, c) != exact;
      // Every ordering of the same three points agrees.
      REQUIRE(orient(b, 1, c, 2, a, 0) == got);
      REQUIRE(orient(c, 2, a, 0, b, 1) == got);
      REQUIRE(orient(b, 1, a, 0, c, 2) == -got);
      REQUIRE(orient(a, 0, c, 2, b, 1) == -got);
      REQUIRE(orient(c, 2, b, 1, a, 0) == -got);
    }
  INFO(naive_wrong << " naive signs wrong, " << collinear << " exactly collinear");
  REQUIRE(collinear == 256);        // the diagonal i == j
  REQUIRE(naive_wrong > 256 * 10);  // the test means something: doubles really fail here
}

TEST_CASE("orient2d_sos agrees with exact integer and long double arithmetic", "[predicates]") {
  std::mt19937_64 rng(20260111);
  SECTION("near-collinear integer triples up to 2^30, exact in __int128") {
    // Half the triples are a + (F(n+1), F(n)), a + (F(n), F(n-1)) for Fibonacci numbers near 2^28:
    // by Cassini's identity their determinant is +-1 while its products are near 2^56.
    std::vector<long long> fibonacci = {0, 1};
    while (fibonacci.back() < (1LL << 29)) fibonacci.push_back(fibonacci.end()[-1] + fibonacci.end()[-2]);
    std::uniform_int_distribution<long long> coordinate(-(1LL << 28), 1LL << 28), tiny(-1, 1);
    std::uniform_int_distribution<std::size_t> large_fibonacci(fibonacci.size() - 5, fibonacci.size() - 2);
    std::uniform_int_distribution<int> coin(0, 1);
    int naive_wrong = 0;
    for (int n = 0; n < 20000; ++n) {
      const long long ax = coordinate(rng), ay = coordinate(rng);
      const std::array<long long, 2> a = {ax, ay};
      std::array<long long, 2> b, c;
      if (n % 2 == 0) {
        const std::size_t k = large_fibonacci(rng);
        const long long sx = coin(rng) ? 1 : -1, sy = coin(rng) ? 1 : -1;
        b = {ax + sx * fibonacci[k + 1], ay + sy * fibonacci[k]};
        c = {ax + sx * fibonacci[k], ay + sy * fibonacci[k - 1]};
        if (coin(rng)) std::swap(b, c);
      } else {
        const long long dx = coordinate(rng), dy = coordinate(rng);
        b = {ax + dx, ay + dy};
        c = {ax + 3 * dx + tiny(rng), ay + 3 * dy + tiny(rng)};
      }
      const std::array<double, 2> ad = {double(a[0]), double(a[1])}, bd = {double(b[0]), double(b[1])},
                                  cd = {double(c[0]), double(c[1])};
      const int exact = integer_sign({a[0], a[1]}, {b[0], b[1]}, {c[0], c[1]});
      const int got = orient(ad, 7, bd, 3, cd, 5);
      REQUIRE(got != 0);
      if (exact != 0) REQUIRE(got == exact);
      naive_wrong += naive_sign(ad, bd, cd) != exact;
      if constexpr (std::numeric_limits<long double>::digits >= 64) {
        // Products below 2^60 and their sums below 2^63 are exact in an 80-bit long double.
        const long double ld =
            (static_cast<long double>(b[0]) - a[0]) * (static_cast<long double>(c[1]) - a[1]) -
            (static_cast<long double>(b[1]) - a[1]) * (static_cast<long double>(c[0]) - a[0]);
        REQUIRE((ld > 0 ? 1 : (ld < 0 ? -1 : 0)) == exact);
      }
    }
    REQUIRE(naive_wrong > 1000);  // doubles really fail here
  }
  SECTION("random doubles of mixed magnitudes against long double where it is certain") {
    std::uniform_real_distribution<double> unit(-1, 1);
    std::uniform_int_distribution<int> exponent(-40, 40);
    int compared = 0;
    for (int n = 0; n < 20000; ++n) {
      const double scale = std::ldexp(1.0, exponent(rng));
      const std::array<double, 2> a = {unit(rng) * scale, unit(rng) * scale},
                                  b = {unit(rng) * scale, unit(rng)}, c = {unit(rng), unit(rng) * scale};
      using L = long double;
      const L terms[6] = {L(a[0]) * b[1],  -L(a[0]) * c[1], L(b[0]) * c[1],
                          -L(b[0]) * a[1], L(c[0]) * a[1],  -L(c[0]) * b[1]};
      L det = 0, magnitude = 0;
      for (L t : terms) {
        det += t;
        magnitude += std::abs(t);
      }
      const L tolerance = 16 * std::numeric_limits<L>::epsilon() * magnitude;
      if (std::abs(det) <= tolerance) continue;
      ++compared;
      REQUIRE(orient(a, 0, b, 1, c, 2) == (det > 0 ? 1 : -1));
    }
    REQUIRE(compared > 19000);
  }
}

TEST_CASE("orient2d_sos breaks every tie by Simulation of Simplicity and never returns 0", "[predicates]") {
  // A 3 x 3 grid (many collinear triples) and three copies of grid points (coincident points).
  std::vector<std::array<long long, 2>> points;
  for (long long x = 0; x < 3; ++x)
    for (long long y = 0; y < 3; ++y) points.push_back({x, y});
  points.push_back({1, 1});
  points.push_back({0, 2});
  points.push_back({2, 0});
  // Shuffle which index each point gets, so index order and position order differ.
  std::mt19937 rng(7);
  std::shuffle(points.begin(), points.end(), rng);
  int ties = 0;
  const Index n = Index(points.size());
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j)
      for (Index k = 0; k < n; ++k) {
        if (i == j || j == k || i == k) continue;
        const std::array<double, 2> a = {double(points[i][0]), double(points[i][1])},
                                    b = {double(points[j][0]), double(points[j][1])},
                                    c = {double(points[k][0]), double(points[k][1])};
        const int got = orient(a, i, b, j, c, k);
        INFO("indices " << i << " " << j << " " << k);
        REQUIRE(got != 0);
        REQUIRE(got == sos_oracle({points[i], points[j], points[k]}, {i, j, k}));
        REQUIRE(orient(b, j, a, i, c, k) == -got);
        ties += naive_sign(a, b, c) == 0;
      }
  REQUIRE(ties > 100);
}

TEST_CASE("orient2d_exact is 0 exactly on collinear points and exact elsewhere", "[predicates]") {
  // The grid of single-ulp moves of a near (0.5, 0.5) off the line through b and c, as above.
  const double ulp = std::ldexp(1.0, -53);
  const std::array<double, 2> b = {12, 12}, c = {24, 24};
  const Int128 scale = Int128{1} << 53;
  const std::array<Int128, 2> bi = {12 * scale, 12 * scale}, ci = {24 * scale, 24 * scale};
  int collinear = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      const std::array<double, 2> a = {0.5 + i * ulp, 0.5 + j * ulp};
      const std::array<Int128, 2> ai = {scale / 2 + i, scale / 2 + j};
      const int exact = integer_sign(ai, bi, ci);
      INFO("i " << i << ", j " << j);
      const int got = orient2d_exact(a.data(), b.data(), c.data());
      REQUIRE(got == exact);
      REQUIRE(orient2d_exact(b.data(), c.data(), a.data()) == got);
      REQUIRE(orient2d_exact(c.data(), b.data(), a.data()) == -got);
      // Where the points are not collinear, the perturbation changes nothing.
      if (got != 0) REQUIRE(orient(a, 0, b, 1, c, 2) == got);
      collinear += got == 0;
    }
  REQUIRE(collinear == 64);
  // Coincident points are collinear too.
  REQUIRE(orient2d_exact(b.data(), b.data(), c.data()) == 0);
  REQUIRE(orient2d_exact(b.data(), b.data(), b.data()) == 0);
}
