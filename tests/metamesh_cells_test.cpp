// One cell of the metamesh refinement (metamesh_cells.h) on a synthetic cell: a source triangle in
// the plane z = 0 at t = 0, mapped at t = 1 onto a curved height field; candidates are points of
// that surface. The cell stays a valid triangulation in the domain and at t = 0, gets the points the
// tolerance needs, keeps its boundary, and is the same every time.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "metamesh_cells.h"

using namespace genusmap;
using namespace genusmap::detail;

namespace {

/// The domain is the t = 0 plane; t = 1 lifts a domain point onto the height field.
CellPoint cell_point(double u, double v) {
  CellPoint p;
  p.uv = {u, v};
  p.p0 = {u, v, 0};
  const double h = 0.3 * std::sin(3 * u) * std::cos(2 * v);
  p.p1 = {u, v, h};
  const Eigen::Vector3d n(-0.9 * std::cos(3 * u) * std::cos(2 * v), 0.6 * std::sin(3 * u) * std::sin(2 * v),
                          1);
  p.n1 = n.normalized();
  return p;
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// The cell: triangle (0,0) (1,0) (0,1); two points on its hypotenuse; `count` candidates inside.
CellInput make_cell(int count, unsigned seed) {
  CellInput in;
  in.points = {cell_point(0, 0), cell_point(1, 0), cell_point(0, 1)};
  in.existing = 3;
  in.triangles = {{0, 1, 2}};
  in.scaffold = {0};
  in.fixed = {{0, 0, 0}};
  for (const double t : {0.3, 0.7}) {
    in.points.push_back(cell_point(1 - t, t));
    in.boundary.push_back({1, 2});
  }
  in.boundary_points = 2;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.02, 0.98);
  while (in.points.size() < in.existing + in.boundary_points + std::size_t(count)) {
    const double u = unit(rng), v = unit(rng);
    if (u + v > 0.96) continue;
    in.points.push_back(cell_point(u, v));
    in.candidate_triangle.push_back(0);
    in.candidate_spacing0.push_back(0.05);
    in.candidate_spacing1.push_back(0.05);
    in.candidate_target.push_back(Index(in.points.size()));
    in.candidate_scaffold.push_back(0);
  }
  return in;
}

}  // namespace

TEST_CASE("a cell gets the target points its tolerance needs and stays valid at both ends",
          "[metamesh][cells]") {
  const CellInput in = make_cell(200, 7);
  CellOptions options;
  options.tolerance = 0.01;
  const CellOutput out = triangulate_cell(in, options);
  REQUIRE(out.changed);
  CHECK(!out.inserted.empty());
  CHECK(out.inserted.size() < 200);  // only where needed: a flat part of the field takes none
  // Every face counter-clockwise in the domain (so at t = 0, the same plane here), none degenerate.
  double area = 0;
  for (const auto& t : out.triangles) {
    const Eigen::Vector2d a = in.points[t[0]].uv, b = in.points[t[1]].uv, c = in.points[t[2]].uv;
    const double signed_area = 0.5 * cross(b - a, c - a);
    REQUIRE(signed_area > 0);
    area += signed_area;
  }
  // The faces tile the triangle: no overlap, no gap.
  CHECK(area == Approx(0.5).epsilon(1e-12));
  // The boundary stays: its points are used, no face has an edge across the cell's outside.
  std::vector<int> used(in.points.size(), 0);
  for (const auto& t : out.triangles)
    for (const Index v : t) ++used[v];
  for (std::size_t i = 0; i < in.existing + in.boundary_points; ++i) CHECK(used[i] > 0);
  // Inserted candidates are used; the others are within the tolerance of the cell at t = 1.
  for (const Index c : out.inserted) CHECK(used[c] > 0);
  CHECK(out.max_error <= options.tolerance);
  CHECK(out.folded == 0);
  // No face thinner than a degree at t = 0 in this well-spread set.
  for (const auto& t : out.triangles)
    CHECK(min_angle(in.points[t[0]].p0, in.points[t[1]].p0, in.points[t[2]].p0) > 0.0175);
}

TEST_CASE("a cell is triangulated the same every time", "[metamesh][cells][determinism]") {
  const CellInput in = make_cell(120, 11);
  CellOptions options;
  options.tolerance = 0.005;
  const CellOutput a = triangulate_cell(in, options), b = triangulate_cell(in, options);
  CHECK(a.triangles == b.triangles);
  CHECK(a.inserted == b.inserted);
  CHECK(a.flips == b.flips);
}

TEST_CASE("a looser tolerance inserts fewer target points", "[metamesh][cells]") {
  const CellInput in = make_cell(200, 3);
  CellOptions fine, coarse;
  fine.tolerance = 0.002;
  coarse.tolerance = 0.02;
  const CellOutput f = triangulate_cell(in, fine), c = triangulate_cell(in, coarse);
  CHECK(c.inserted.size() < f.inserted.size());
  CHECK(f.max_error <= fine.tolerance);
  CHECK(c.max_error <= coarse.tolerance);
}
