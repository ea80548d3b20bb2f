// OpenSubdiv refinement (engine/subdivision.h): face counts per scheme and level, topology kept
// (closed, manifold, genus, orientation), the schemes' own rules (Loop edge points, bilinear points
// on the input surface), pinned boundaries that keep two open parts watertight, and results that do
// not depend on the number of threads.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <functional>
#include <map>

#include <tbb/global_control.h>

#include "errors.h"
#include "mesh_validation.h"
#include "procedural.h"
#include "spatial_index.h"
#include "subdivision.h"

using namespace genusmap;

namespace {

std::vector<double> packed_positions(const Mesh& mesh) {
  std::vector<double> p(3 * std::size_t(mesh.num_vertices()));
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    p[3 * v] = mesh.x()[v];
    p[3 * v + 1] = mesh.y()[v];
    p[3 * v + 2] = mesh.z()[v];
  }
  return p;
}

/// The faces of `mesh` for which keep(face) holds, with only the vertices they use (renumbered in
/// order of first use).
Mesh sub_mesh(const Mesh& mesh, const std::function<bool(Index)>& keep) {
  std::vector<Index> renumber(mesh.num_vertices(), kInvalid);
  std::vector<double> positions;
  std::vector<Index> triangles;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    if (!keep(f)) continue;
    for (int k = 0; k < 3; ++k) {
      const Index v = mesh.vertex(3 * f + k);
      if (renumber[v] == kInvalid) {
        renumber[v] = Index(positions.size() / 3);
        positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
      }
      triangles.push_back(renumber[v]);
    }
  }
  return Mesh(positions, triangles);
}

/// Two meshes as one, vertices merged where their positions are bit-identical.
Mesh welded_union(const Mesh& a, const Mesh& b) {
  std::map<std::array<double, 3>, Index> ids;
  std::vector<double> positions;
  std::vector<Index> triangles;
  for (const Mesh* m : {&a, &b})
    for (Index c = 0; c < m->num_corners(); ++c) {
      const Index v = m->vertex(c);
      const std::array<double, 3> key{m->x()[v], m->y()[v], m->z()[v]};
      auto [it, inserted] = ids.emplace(key, Index(positions.size() / 3));
      if (inserted) positions.insert(positions.end(), key.begin(), key.end());
      triangles.push_back(it->second);
    }
  return Mesh(positions, triangles);
}

/// Enclosed volume (positive when the faces point outward).
double signed_volume(const Mesh& mesh) {
  double six = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f)
    six += mesh.position(mesh.vertex(3 * f))
               .dot(mesh.position(mesh.vertex(3 * f + 1)).cross(mesh.position(mesh.vertex(3 * f + 2))));
  return six / 6;
}

}  // namespace

TEST_CASE("Loop subdivision multiplies the faces by 4 per level and keeps a closed surface's topology",
          "[subdivision]") {
  const Mesh sphere = make_sphere(1);  // 80 faces
  const Mesh torus = make_torus(2.0, 0.6, 12, 8);
  for (const Mesh* input : {&sphere, &torus}) {
    const TopologyReport before = validate_mesh(*input);
    for (int level = 1; level <= 3; ++level) {
      const Mesh refined = subdivide(*input, {level, SubdivisionScheme::loop, true});
      CAPTURE(level, input->num_faces());
      CHECK(refined.num_faces() == input->num_faces() * (Index(1) << (2 * level)));
      const TopologyReport after = validate_mesh(refined);
      CHECK(after.closed());
      CHECK(after.manifold());
      CHECK(after.inconsistent_edges == 0);
      CHECK(after.components == 1);
      CHECK(after.degenerate_faces == 0);
      CHECK(after.zero_area_faces == 0);
      REQUIRE(after.genus);
      CHECK(*after.genus == *before.genus);
      CHECK(signed_volume(refined) > 0);  // still outward
    }
  }
}

TEST_CASE("Loop edge points follow the Loop rule 3/8 (a + b) + 1/8 (c + d)", "[subdivision]") {
  const Mesh input = make_sphere(0);  // icosahedron
  const Mesh refined = subdivide(input, {1, SubdivisionScheme::loop, true});
  CHECK(refined.num_vertices() == input.num_vertices() + 30);  // one new vertex per edge
  Mesh m = input;
  m.build_corner_table();
  int checked = 0;
  for (Index c = 0; c < m.num_corners(); ++c) {
    const Index o = m.opposite(c);
    if (o < c) continue;  // each edge once
    const Eigen::Vector3d a = m.position(m.vertex(Mesh::next(c))), b = m.position(m.vertex(Mesh::prev(c)));
    const Eigen::Vector3d d1 = m.position(m.vertex(c)), d2 = m.position(m.vertex(o));
    const Eigen::Vector3d expected = 0.375 * (a + b) + 0.125 * (d1 + d2);
    double nearest = 1e9;
    for (Index v = 0; v < refined.num_vertices(); ++v)
      nearest = std::min(nearest, (refined.position(v) - expected).norm());
    CHECK(nearest < 1e-12);
    ++checked;
  }
  CHECK(checked == 30);
  // Loop smooths: the icosahedron's radii range from 0.79 (face centres) to 1 (vertices); the
  // refined points stay inside it (convex combinations) and are nearly round.
  const Mesh level3 = subdivide(input, {3, SubdivisionScheme::loop, true});
  double lo = 1e9, hi = 0;
  for (Index v = 0; v < level3.num_vertices(); ++v) {
    lo = std::min(lo, level3.position(v).norm());
    hi = std::max(hi, level3.position(v).norm());
  }
  CHECK(hi <= 1 + 1e-12);
  CHECK((hi - lo) / hi < 0.05);
}

TEST_CASE("Catmull-Clark and bilinear split a triangle into 3 quads, then 4 per level, as triangles",
          "[subdivision]") {
  const Mesh input = make_torus(2.0, 0.6, 10, 6);
  for (SubdivisionScheme scheme : {SubdivisionScheme::catmark, SubdivisionScheme::bilinear})
    for (int level = 1; level <= 2; ++level) {
      const Mesh refined = subdivide(input, {level, scheme, true});
      CAPTURE(to_string(scheme), level);
      CHECK(refined.num_faces() == input.num_faces() * 6 * (Index(1) << (2 * (level - 1))));
      const TopologyReport report = validate_mesh(refined);
      CHECK(report.closed());
      CHECK(report.manifold());
      CHECK(report.inconsistent_edges == 0);
      REQUIRE(report.genus);
      CHECK(*report.genus == 1);
    }
}

TEST_CASE("Bilinear refinement keeps the input vertices and puts every new point on the input surface",
          "[subdivision]") {
  const Mesh input = make_sphere(1);
  const Mesh refined = subdivide(input, {2, SubdivisionScheme::bilinear, true});
  for (Index v = 0; v < input.num_vertices(); ++v) {
    double nearest = 1e9;
    for (Index w = 0; w < refined.num_vertices(); ++w)
      nearest = std::min(nearest, (refined.position(w) - input.position(v)).norm());
    CHECK(nearest == 0.0);
  }
  const TriangleTree3 surface(input);
  double worst = 0;
  for (Index w = 0; w < refined.num_vertices(); ++w)
    worst = std::max(worst, surface.closest(refined.position(w)).distance);
  CHECK(worst < 1e-12);
}

/// Three open parts of a sphere that meet in pairs along seams and all three at the poles.
std::array<Mesh, 3> sphere_sectors() {
  const Mesh sphere = make_sphere(2);
  auto sector = [&](Index f) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += sphere.position(sphere.vertex(3 * f + k));
    const double angle = std::atan2(c.y(), c.x()) + M_PI;  // [0, 2 pi]
    return std::min(2, int(angle / (2 * M_PI / 3)));
  };
  return {sub_mesh(sphere, [&](Index f) { return sector(f) == 0; }),
          sub_mesh(sphere, [&](Index f) { return sector(f) == 1; }),
          sub_mesh(sphere, [&](Index f) { return sector(f) == 2; })};
}

TEST_CASE("Pinned boundaries keep open parts of a surface watertight after refinement", "[subdivision]") {
  const std::array<Mesh, 3> parts = sphere_sectors();
  const TopologyReport sector = validate_mesh(parts[0]);
  REQUIRE(sector.boundary_loops == 1);
  REQUIRE(validate_mesh(welded_union(welded_union(parts[0], parts[1]), parts[2])).closed());

  for (SubdivisionScheme scheme : {SubdivisionScheme::loop, SubdivisionScheme::catmark}) {
    CAPTURE(to_string(scheme));
    const int level = 2;
    auto refined_union = [&](bool pin) {
      std::array<Mesh, 3> r;
      for (int i = 0; i < 3; ++i) r[i] = subdivide(parts[i], {level, scheme, pin});
      return welded_union(welded_union(r[0], r[1]), r[2]);
    };
    const TopologyReport joined = validate_mesh(refined_union(true));
    CHECK(joined.closed());
    CHECK(joined.manifold());
    REQUIRE(joined.genus);
    CHECK(*joined.genus == 0);
    // A pinned boundary is the input polyline split into 2^level equal pieces.
    CHECK(validate_mesh(subdivide(parts[0], {level, scheme, true})).boundary_edges ==
          sector.boundary_edges * 4);

    // Smoothed as creases instead, each part moves the poles (where three parts meet) its own way
    // and the seams part there: the check above can fail.
    CHECK_FALSE(validate_mesh(refined_union(false)).closed());
  }
}

TEST_CASE("Refined values do not depend on the number of threads", "[subdivision]") {
  const Mesh input = make_genus_surface(2, 4000);
  const Subdivision s =
      build_subdivision(input.triangles(), input.num_vertices(), {2, SubdivisionScheme::loop, true});
  const std::vector<double> positions = packed_positions(input);
  std::vector<double> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = s.apply(positions);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = s.apply(positions);
  }
  CHECK(one == two);
  // Linear in the values: refine(a + b) = refine(a) + refine(b) up to rounding.
  std::vector<double> shifted = positions;
  for (double& x : shifted) x += 0.5;
  const std::vector<double> moved = s.apply(shifted);
  double worst = 0;
  for (std::size_t i = 0; i < moved.size(); ++i) worst = std::max(worst, std::abs(moved[i] - one[i] - 0.5));
  CHECK(worst < 1e-12);
}

TEST_CASE("Subdivision refuses bad levels, schemes and topology", "[subdivision]") {
  const Mesh input = make_sphere(0);
  CHECK_THROWS_AS(subdivide(input, {0, SubdivisionScheme::loop, true}), InvalidInput);
  CHECK_THROWS_AS(subdivide(input, {kMaxSubdivisionLevel + 1, SubdivisionScheme::loop, true}), InvalidInput);
  CHECK_THROWS_AS(subdivision_scheme("sqrt3"), InvalidInput);
  CHECK(subdivision_scheme("catmark") == SubdivisionScheme::catmark);
  const std::vector<Index> out_of_range{0, 1, 5};
  CHECK_THROWS_WITH(build_subdivision(out_of_range, 3, {1, SubdivisionScheme::loop, true}),
                    Catch::Contains("out of range"));
  const std::vector<Index> unused{0, 1, 2};
  CHECK_THROWS_WITH(build_subdivision(unused, 4, {1, SubdivisionScheme::loop, true}),
                    Catch::Contains("no triangle"));
  const Subdivision s =
      build_subdivision(input.triangles(), input.num_vertices(), {1, SubdivisionScheme::loop, true});
  CHECK_THROWS_AS(s.apply(std::vector<double>(5)), InvalidInput);
}
