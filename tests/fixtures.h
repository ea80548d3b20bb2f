#pragma once
// Hand-made meshes with known index layouts, shared by the tests and the benchmarks.
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "mesh.h"

namespace genusmap::test {

inline Mesh tetrahedron() {
  const std::vector<double> p = {1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1};
  const std::vector<Index> t = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};  // outward
  return Mesh(p, t);
}

/// Octahedron; vertices 0..3 are its equator (a loop of edges), 4 the top, 5 the bottom.
inline Mesh octahedron() {
  const std::vector<double> p = {1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  const std::vector<Index> t = {0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 1, 0, 5, 2, 1, 5, 3, 2, 5, 0, 3, 5};
  return Mesh(p, t);
}

/// Torus with vertex (i, j) at index i * nv + j: i around the hole, j around the tube. For a fixed
/// i, the vertices i * nv + 0 .. i * nv + nv - 1 form a closed edge loop (a meridian).
inline Mesh grid_torus(Index nu, Index nv, double R = 2.0, double r = 0.7) {
  std::vector<double> p;
  std::vector<Index> t;
  for (Index i = 0; i < nu; ++i)
    for (Index j = 0; j < nv; ++j) {
      const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
      p.insert(p.end(),
               {(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  auto id = [&](Index i, Index j) { return (i % nu) * nv + (j % nv); };
  for (Index i = 0; i < nu; ++i)
    for (Index j = 0; j < nv; ++j)
      t.insert(t.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)});
  return Mesh(p, t);
}

/// A flat n x n grid of squares split in two: an open disk with one boundary loop.
inline Mesh grid_disk(Index n) {
  std::vector<double> p;
  std::vector<Index> t;
  for (Index i = 0; i <= n; ++i)
    for (Index j = 0; j <= n; ++j) p.insert(p.end(), {double(i), double(j), 0.0});
  auto id = [&](Index i, Index j) { return i * (n + 1) + j; };
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j)
      t.insert(t.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)});
  return Mesh(p, t);
}

/// A chain of g grid tori (nu x nv each, nu even and >= 6, nv >= 4) along x, each joined to the
/// next by a four-sided tube between facing quads, with its loops known by construction.
struct TorusChain {
  Mesh mesh;
  std::vector<std::vector<Index>> meridians;   ///< one per torus, around its tube
  std::vector<std::vector<Index>> longitudes;  ///< one per torus, its inner equator
  std::vector<std::vector<Index>> necks;       ///< the g - 1 tube ends: separating loops
};

inline TorusChain torus_chain(Index genus, Index nu, Index nv) {
  const double R = 2.0, r = 0.7, gap = 1.0;
  const Mesh torus = grid_torus(nu, nv, R, r);
  const Index per = nu * nv, half = nu / 2;
  const auto id = [&](Index t, Index i, Index j) { return t * per + (i % nu) * nv + (j % nv); };
  std::vector<double> p;
  std::vector<Index> tri;
  TorusChain chain;
  for (Index t = 0; t < genus; ++t) {
    for (Index v = 0; v < per; ++v)
      p.insert(p.end(), {torus.x()[v] + t * (2 * (R + r) + gap), torus.y()[v], torus.z()[v]});
    // Quad (0, 0) faces +x and quad (nu/2 - 1, 0) faces -x: the two ends of a tube, mirror images
    // of each other across the plane between neighbouring tori.
    for (Index f = 0; f < torus.num_faces(); ++f) {
      const Index quad = f / 2;
      if ((t + 1 < genus && quad == 0) || (t > 0 && quad == (half - 1) * nv)) continue;
      for (Index k = 0; k < 3; ++k) tri.push_back(t * per + torus.vertex(3 * f + k));
    }
    std::vector<Index> meridian, longitude;
    for (Index j = 0; j < nv; ++j) meridian.push_back(id(t, 3 * nu / 4, j));
    for (Index i = 0; i < nu; ++i) longitude.push_back(id(t, i, nv / 2));
    chain.meridians.push_back(meridian);
    chain.longitudes.push_back(longitude);
  }
  for (Index t = 0; t + 1 < genus; ++t) {
    // The removed quad a b c d of torus t (counter-clockwise seen from outside) and its mirror
    // image in torus t + 1; the tube holds a -> b -> c -> d and the mirror's reverse.
    const std::array<Index, 4> a = {id(t, 0, 0), id(t, 1, 0), id(t, 1, 1), id(t, 0, 1)};
    const std::array<Index, 4> b = {id(t + 1, half, 0), id(t + 1, half - 1, 0), id(t + 1, half - 1, 1),
                                    id(t + 1, half, 1)};
    for (Index k = 0; k < 4; ++k) {
      const Index k1 = (k + 1) % 4;
      tri.insert(tri.end(), {a[k], a[k1], b[k1], a[k], b[k1], b[k]});
    }
    chain.necks.push_back({a[0], a[1], a[2], a[3]});
  }
  chain.mesh = Mesh(p, tri);
  chain.mesh.build_corner_table();
  return chain;
}

}  // namespace genusmap::test
