// Constrained silhouette (seed s.5): the Jacobi set of screen x and y, and the four paths
// x_min -> y_max -> x_max -> y_min on reduced meshes of genus 0..8, coarse fixtures and the shared
// suite: corners extremal and admissible, one simple loop off every cut loop, two regions, the
// front facing the viewer. The orientation predicates it relies on are tested in predicates_test.
#include "silhouette.h"
#include "base_partition.h"

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "errors.h"
#include "genus_reduction.h"
#include "jacobi_loops.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "predicates.h"
#include "procedural.h"
#include "test_helpers.h"
#include "topology_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

// ---- Reduced meshes ------------------------------------------------------------------------

/// The genus-0 reduction of `mesh` along the Jacobi loops of `orientation`.
GenusReduction reduced(Mesh mesh, const Orientation& orientation = Orientation::standard()) {
  mesh.build_corner_table();
  const TopologyReport report = validate_mesh(mesh);
  REQUIRE(report.genus.has_value());
  if (*report.genus == 0) return reduce_genus(mesh, {});
  const TunnelLoops found = find_tunnel_loops(mesh, orientation);
  return reduce_genus(found.loops.mesh, loop_vertices(found.loops));
}

std::uint64_t edge_key(Index a, Index b) {
  return a < b ? (std::uint64_t{a} << 32 | b) : (std::uint64_t{b} << 32 | a);
}

bool is_edge(const Mesh& mesh, Index a, Index b) {
  return mesh.find_half_edge(a, b) != kInvalid || mesh.find_half_edge(b, a) != kInvalid;
}

/// Everything trace_constrained_silhouette() promises, checked against the reduction it was given.
void require_good_silhouette(const GenusReduction& before, const GenusReduction& after,
                             const ConstrainedSilhouette& s, const Orientation& orientation,
                             bool expect_front_facing = true) {
  const Mesh& mesh = after.mesh;
  const Index nv = mesh.num_vertices(), nf = mesh.num_faces();
  const auto problems = check_invariants(mesh);
  INFO((problems.empty() ? std::string() : problems.front()));
  REQUIRE(problems.empty());
  const TopologyReport report = validate_mesh(mesh);
  REQUIRE(report.closed());
  REQUIRE(report.manifold());
  REQUIRE(report.components == 1);
  REQUIRE(report.genus == 0);

  // Refinement only appends; the bookkeeping follows it.
  const Index old_v = before.mesh.num_vertices(), old_f = before.mesh.num_faces();
  REQUIRE(nv >= old_v);
  REQUIRE(after.scaffold_face.size() == nf);
  REQUIRE(after.scaffold_vertex.size() == nv);
  REQUIRE(after.original_vertex.size() == nv);
  for (Index v = 0; v < old_v; ++v) {
    REQUIRE(mesh.position(v) == before.mesh.position(v));
    REQUIRE(after.scaffold_vertex[v] == before.scaffold_vertex[v]);
    REQUIRE(after.original_vertex[v] == before.original_vertex[v]);
  }
  for (Index v = old_v; v < nv; ++v) {
    REQUIRE(!after.scaffold_vertex[v]);
    REQUIRE(after.original_vertex[v] == kInvalid);
  }
  for (Index f = 0; f < old_f; ++f) REQUIRE(after.scaffold_face[f] == before.scaffold_face[f]);
  for (Index f = old_f; f < nf; ++f) REQUIRE(!after.scaffold_face[f]);

  // The scaffold patches are untouched: same faces, same boundaries, still cut-loop edges.
  std::vector<char> on_cut_loop(nv, 0);
  REQUIRE(after.patches.size() == before.patches.size());
  for (std::size_t p = 0; p < after.patches.size(); ++p) {
    const ScaffoldPatch& patch = after.patches[p];
    REQUIRE(patch.boundary == before.patches[p].boundary);
    for (Index f = patch.first_face; f < patch.first_face + patch.face_count; ++f)
      for (Index k = 0; k < 3; ++k) REQUIRE(mesh.vertex(3 * f + k) == before.mesh.vertex(3 * f + k));
    for (std::size_t i = 0; i < patch.boundary.size(); ++i) {
      const Index a = patch.boundary[i], b = patch.boundary[(i + 1) % patch.boundary.size()];
      on_cut_loop[a] = 1;
      const Index c = mesh.find_half_edge(a, b);
      REQUIRE(c != kInvalid);
      REQUIRE(!after.scaffold_face[Mesh::face(c)]);
      REQUIRE(after.scaffold_face[Mesh::face(mesh.opposite(c))]);
    }
  }

  // Corners: distinct, admissible, extremal in label order among the admissible vertices left.
  const ScreenCoordinates screen = screen_coordinates(before.mesh, orientation);
  std::vector<char> admissible(old_v, 0);
  for (Index v = 0; v < old_v; ++v)
    admissible[v] = !before.scaffold_vertex[v] && before.original_vertex[v] != kInvalid && !on_cut_loop[v];
  const std::array<std::pair<const std::vector<double>*, bool>, 4> rules = {
      {{&screen.x, false}, {&screen.y, true}, {&screen.x, true}, {&screen.y, false}}};
  for (int k = 0; k < 4; ++k) {
    const Index corner = s.corners[k];
    INFO("corner " << k << " = vertex " << corner);
    REQUIRE(corner < old_v);
    REQUIRE(admissible[corner]);
    const auto& value = *rules[k].first;
    for (Index v = 0; v < old_v; ++v) {
      if (!admissible[v] || v == corner) continue;
      if (rules[k].second)
        REQUIRE(std::pair(value[v], -double(v)) < std::pair(value[corner], -double(corner)));
      else
        REQUIRE(std::pair(value[v], v) > std::pair(value[corner], corner));
    }
    admissible[corner] = 0;  // later labels take the next best
  }
  REQUIRE(s.jacobi_edges > 0);

  // Four edge paths corner to corner, together one simple closed loop, off every cut loop.
  std::vector<Index> loop;
  std::set<std::uint64_t> loop_edges;
  for (int k = 0; k < 4; ++k) {
    const auto& path = s.paths[k];
    INFO("path " << k);
    REQUIRE(path.size() >= 2);
    REQUIRE(path.front() == s.corners[k]);
    REQUIRE(path.back() == s.corners[(k + 1) % 4]);
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      REQUIRE(is_edge(mesh, path[i], path[i + 1]));
      loop_edges.insert(edge_key(path[i], path[i + 1]));
      const Index c = mesh.find_half_edge(path[i], path[i + 1]);
      REQUIRE(!after.scaffold_face[Mesh::face(c)]);  // so no path edge is a cut-loop edge
      REQUIRE(!after.scaffold_face[Mesh::face(mesh.opposite(c))]);
    }
    loop.insert(loop.end(), path.begin(), path.end() - 1);
  }
  REQUIRE(std::set<Index>(loop.begin(), loop.end()).size() == loop.size());
  REQUIRE(loop_edges.size() == loop.size());
  for (Index v : loop) {
    REQUIRE(!on_cut_loop[v]);
    REQUIRE(!after.scaffold_vertex[v]);
  }

  // Exactly two regions; the front is right of the loop's direction, the back left of it.
  std::vector<int> region(nf, -1);
  int regions = 0;
  for (Index seed = 0; seed < nf; ++seed) {
    if (region[seed] >= 0) continue;
    std::vector<Index> stack{seed};
    region[seed] = regions;
    while (!stack.empty()) {
      const Index f = stack.back();
      stack.pop_back();
      for (Index c = 3 * f; c < 3 * f + 3; ++c) {
        const Index g = Mesh::face(mesh.opposite(c));
        if (region[g] >= 0 ||
            loop_edges.count(edge_key(mesh.vertex(Mesh::next(c)), mesh.vertex(Mesh::prev(c)))))
          continue;
        region[g] = regions;
        stack.push_back(g);
      }
    }
    ++regions;
  }
  REQUIRE(regions == 2);
  REQUIRE(s.front_face.size() == nf);
  const int front = region[Mesh::face(mesh.find_half_edge(s.paths[0][1], s.paths[0][0]))];
  for (Index f = 0; f < nf; ++f) REQUIRE(bool(s.front_face[f]) == (region[f] == front));
  for (const auto& path : s.paths)
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      REQUIRE(s.front_face[Mesh::face(mesh.find_half_edge(path[i + 1], path[i]))]);
      REQUIRE(!s.front_face[Mesh::face(mesh.find_half_edge(path[i], path[i + 1]))]);
    }

  // The front faces the viewer (on ordinary meshes), and its area is reported.
  const ScreenCoordinates refined = screen_coordinates(mesh, orientation);
  double area = 0, total = 0;
  for (Index f = 0; f < nf; ++f) {
    const Index a = mesh.vertex(3 * f), b = mesh.vertex(3 * f + 1), c = mesh.vertex(3 * f + 2);
    const double signed_area = 0.5 * ((refined.x[b] - refined.x[a]) * (refined.y[c] - refined.y[a]) -
                                      (refined.y[b] - refined.y[a]) * (refined.x[c] - refined.x[a]));
    total += std::abs(signed_area);
    if (s.front_face[f]) area += signed_area;
  }
  REQUIRE(s.front_projected_area == Approx(area).margin(1e-9 * total));
  if (expect_front_facing) REQUIRE(s.front_projected_area > 0);
}

/// Traces on a copy of `reduction` and checks the result; returns the traced silhouette.
ConstrainedSilhouette traced_and_checked(const GenusReduction& reduction, const Orientation& orientation,
                                         bool expect_front_facing = true) {
  GenusReduction work = reduction;
  const ConstrainedSilhouette s = trace_constrained_silhouette(work, orientation);
  require_good_silhouette(reduction, work, s, orientation, expect_front_facing);
  return s;
}

std::vector<Orientation> test_orientations() {
  return {Orientation::standard(), Orientation::from_up_view({0.2, 1, 0.1}, {0.3, -0.2, -1}),
          Orientation::from_up_view({1, 0.3, -0.2}, {-0.4, 0.1, -1})};
}

}  // namespace

// ---- Jacobi set ------------------------------------------------------------------------------

namespace {

/// The Jacobi edges by the Edelsbrunner-Harer rule, independently of the engine's per-face form,
/// and the check that every vertex has even degree (the set is a union of closed curves).
std::vector<char> require_closed_jacobi_set(const Mesh& mesh, const ScreenCoordinates& screen) {
  const std::vector<char> jacobi = jacobi_set_corners(mesh, screen);
  REQUIRE(jacobi.size() == mesh.num_corners());
  std::vector<int> degree(mesh.num_vertices(), 0);
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index o = mesh.opposite(c);
    REQUIRE(jacobi[c] == jacobi[o]);
    const Index u = mesh.vertex(Mesh::next(c)), v = mesh.vertex(Mesh::prev(c)), w = mesh.vertex(c),
                d = mesh.vertex(o);
    const double pu[2] = {screen.x[u], screen.y[u]}, pv[2] = {screen.x[v], screen.y[v]},
                 pw[2] = {screen.x[w], screen.y[w]}, pd[2] = {screen.x[d], screen.y[d]};
    REQUIRE(bool(jacobi[c]) == (orient2d_sos(pu, u, pv, v, pw, w) == orient2d_sos(pu, u, pv, v, pd, d)));
    if (jacobi[c] && c < o) {
      ++degree[u];
      ++degree[v];
    }
  }
  for (Index v = 0; v < mesh.num_vertices(); ++v) REQUIRE(degree[v] % 2 == 0);
  return jacobi;
}

}  // namespace

TEST_CASE("the Jacobi set of a sphere seen along -Z runs around its equator", "[silhouette]") {
  Mesh sphere = make_sphere(3);
  sphere.build_corner_table();
  const ScreenCoordinates screen = screen_coordinates(sphere, Orientation::standard());
  const std::vector<char> jacobi = require_closed_jacobi_set(sphere, screen);
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  std::size_t edges = 0;
  for (Index c = 0; c < sphere.num_corners(); ++c) {
    if (!jacobi[c]) continue;
    ++edges;
    const Index v = sphere.vertex(Mesh::next(c));
    REQUIRE(std::abs(sphere.z()[v]) < 0.2);  // within an edge length of z = 0
    x_min = std::min(x_min, sphere.x()[v]);
    x_max = std::max(x_max, sphere.x()[v]);
    y_min = std::min(y_min, sphere.y()[v]);
    y_max = std::max(y_max, sphere.y()[v]);
  }
  REQUIRE(edges >= 2 * 20);
  // All the way round.
  REQUIRE(x_min < -0.95);
  REQUIRE(x_max > 0.95);
  REQUIRE(y_min < -0.95);
  REQUIRE(y_max > 0.95);
}

TEST_CASE("the Jacobi set of a torus is its two equators seen from above and closed curves from any view",
          "[silhouette]") {
  const Index nu = 48, nv = 24;
  Mesh torus = make_torus(2.0, 0.7, nu, nv);
  torus.build_corner_table();
  {
    const ScreenCoordinates screen = screen_coordinates(torus, Orientation::standard());
    const std::vector<char> jacobi = require_closed_jacobi_set(torus, screen);
    std::size_t edges = 0;
    for (Index c = 0; c < torus.num_corners(); ++c) {
      if (!jacobi[c]) continue;
      edges += 1;
      const Index v = torus.vertex(Mesh::next(c));
      REQUIRE(std::abs(torus.z()[v]) < 1e-9);
      const double radius = std::hypot(torus.x()[v], torus.y()[v]);
      REQUIRE((std::abs(radius - 2.7) < 1e-9 || std::abs(radius - 1.3) < 1e-9));
    }
    REQUIRE(edges == 2 * 2 * nu);  // two rings of nu edges, two corners each
  }
  for (const Orientation& o : test_orientations())
    require_closed_jacobi_set(torus, screen_coordinates(torus, o));
  const Mesh plate = [] {
    Mesh m = make_genus_surface(3, 3000);
    m.build_corner_table();
    return m;
  }();
  for (const Orientation& o : test_orientations())
    require_closed_jacobi_set(plate, screen_coordinates(plate, o));
}

// ---- trace_constrained_silhouette ------------------------------------------------------------

TEST_CASE("the constrained silhouette of a sphere follows its equator", "[silhouette]") {
  const GenusReduction sphere = reduced(make_sphere(3));
  const ConstrainedSilhouette s = traced_and_checked(sphere, Orientation::standard());
  const Mesh& m = sphere.mesh;
  REQUIRE(m.x()[s.corners[kXMin]] == Approx(-1));
  REQUIRE(m.y()[s.corners[kYMax]] == Approx(1));
  REQUIRE(m.x()[s.corners[kXMax]] == Approx(1));
  REQUIRE(m.y()[s.corners[kYMin]] == Approx(-1));
  for (int k = 0; k < 4; ++k) REQUIRE(s.restricted[k]);
  GenusReduction work = sphere;
  const ConstrainedSilhouette again = trace_constrained_silhouette(work, Orientation::standard());
  for (const auto& path : again.paths)
    for (Index v : path) REQUIRE(std::abs(work.mesh.z()[v]) < 0.2);
  // Close to the whole disk of radius 1 faces the viewer.
  REQUIRE(s.front_projected_area > 0.9 * 3.14159);
  REQUIRE(s.front_projected_area < 3.1416);
}

TEST_CASE("constrained silhouettes of generated surfaces of genus 0 to 8", "[silhouette]") {
  for (int genus = 0; genus <= 8; ++genus)
    for (Index faces : {Index(250 * (genus + 1)), Index(3000 + 300 * genus)}) {
      const Mesh mesh = make_genus_surface(genus, faces);
      for (const Orientation& o : test_orientations()) {
        INFO("genus " << genus << ", faces " << faces << ", rotation\n" << o.rotation);
        const GenusReduction r = reduced(mesh, o);
        REQUIRE(r.patches.size() == std::size_t(2 * genus));
        const ConstrainedSilhouette s = traced_and_checked(r, o);
        // The plate's rim is its silhouette: the paths can follow it.
        if (o.rotation == Eigen::Matrix3d::Identity())
          for (int k = 0; k < 4; ++k) REQUIRE(s.restricted[k]);
      }
    }
}

TEST_CASE("constrained silhouettes of the coarsest meshes", "[silhouette]") {
  std::vector<std::pair<std::string, Mesh>> cases = {
      {"tetrahedron", tetrahedron()},  {"octahedron", octahedron()},
      {"icosahedron", make_sphere(0)}, {"torus 3x3", grid_torus(3, 3)},
      {"torus 4x3", grid_torus(4, 3)}, {"torus 16x10", make_torus(2, 0.7, 16, 10)}};
  for (auto& [name, mesh] : cases)
    for (const Orientation& o : test_orientations()) {
      INFO(name << ", rotation\n" << o.rotation);
      const GenusReduction r = reduced(mesh, o);
      // Seen along -Z the tetrahedron's edges project onto a square's diagonals and its corners
      // make a bow tie on screen, which has no area.
      const bool degenerate_view = name == "tetrahedron" && o.rotation == Eigen::Matrix3d::Identity();
      traced_and_checked(r, o, !degenerate_view);
    }
  // The tetrahedron's four vertices are all corners.
  GenusReduction tet = reduced(tetrahedron());
  const ConstrainedSilhouette s = trace_constrained_silhouette(tet, Orientation::standard());
  REQUIRE(std::set<Index>(s.corners.begin(), s.corners.end()) == std::set<Index>{0, 1, 2, 3});
}

TEST_CASE("constrained silhouettes of the shared meshes", "[silhouette][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  for (const char* name : {"torus-25v.obj", "cube-26v.obj", "kitten-750v.obj", "sphere-382v.obj",
                           "fertility.off", "bunny-3k.off", "3holes.off"}) {
    const Mesh mesh = io::read_mesh(folder / name).mesh;
    for (const Orientation& o : test_orientations()) {
      INFO(name << ", rotation\n" << o.rotation);
      // Seen along an axis the cube's sides are edge-on and ties put two corners on one screen point.
      const bool degenerate_view =
          std::string(name) == "cube-26v.obj" && o.rotation == Eigen::Matrix3d::Identity();
      traced_and_checked(reduced(mesh, o), o, !degenerate_view);
    }
  }
}

TEST_CASE("trace_constrained_silhouette refuses what it cannot trace", "[silhouette]") {
  SECTION("a mesh that still has a tunnel") {
    Mesh torus = make_torus(2, 0.7, 16, 8);
    torus.build_corner_table();
    GenusReduction r = reduce_genus(torus, {});
    try {
      trace_constrained_silhouette(r, Orientation::standard());
      FAIL("a torus was accepted");
    } catch (const TopologyError& e) {
      REQUIRE_THAT(e.what(), Catch::Contains("not genus 0") && Catch::Contains("genus 1"));
    }
  }
  SECTION("fewer than four admissible vertices") {
    GenusReduction r = reduced(tetrahedron());
    r.scaffold_vertex[2] = 1;  // as if it were scaffold
    r.original_vertex[2] = kInvalid;
    REQUIRE_THROWS_WITH(trace_constrained_silhouette(r, Orientation::standard()),
                        Catch::Contains("fewer than four") && Catch::Contains("y_min"));
  }
  SECTION("a corner walled in by scaffold") {
    // Octahedron vertex 1 (0, 1, 0) is y_max; its four faces marked scaffold make its link a cut loop
    // that no path may cross.
    GenusReduction r = reduced(octahedron());
    for (Index f = 0; f < r.mesh.num_faces(); ++f)
      for (Index k = 0; k < 3; ++k)
        if (r.mesh.vertex(3 * f + k) == 1) r.scaffold_face[f] = 1;
    REQUIRE_THROWS_WITH(trace_constrained_silhouette(r, Orientation::standard()),
                        Catch::Contains("no constrained silhouette path") && Catch::Contains("to vertex 1"));
  }
  SECTION("an open mesh") {
    Mesh disk = grid_disk(3);
    disk.build_corner_table();
    GenusReduction r;
    r.mesh = disk;
    r.scaffold_face.assign(disk.num_faces(), 0);
    r.scaffold_vertex.assign(disk.num_vertices(), 0);
    for (Index v = 0; v < disk.num_vertices(); ++v) r.original_vertex.push_back(v);
    REQUIRE_THROWS_WITH(trace_constrained_silhouette(r, Orientation::standard()),
                        Catch::Contains("not closed"));
  }
}

TEST_CASE("a constrained silhouette through waypoints: each on the path between its corners",
          "[silhouette]") {
  // A genus-2 plate seen from the front: its rim's diagonal extremes, one per path, and one more
  // on the first path; the two on the first path in clockwise order from x_min.
  const GenusReduction plate = reduced(make_genus_surface(2, 3000));
  const Mesh& m = plate.mesh;
  auto extreme = [&](double dx, double dy) {
    Index best = kInvalid;
    for (Index v = 0; v < m.num_vertices(); ++v) {
      if (plate.scaffold_vertex[v] || plate.original_vertex[v] == kInvalid) continue;
      if (best == kInvalid || dx * m.x()[v] + dy * m.y()[v] > dx * m.x()[best] + dy * m.y()[best]) best = v;
    }
    return best;
  };
  const std::vector<Index> waypoints = {extreme(1, 1), extreme(-1, 1), extreme(1, -1), extreme(-1, -1),
                                        extreme(-1, 0.3)};
  GenusReduction work = plate;
  const ConstrainedSilhouette s = trace_constrained_silhouette(work, Orientation::standard(), waypoints);
  REQUIRE(s.waypoints == waypoints);
  CHECK(s.waypoint_segment == std::vector<int>{1, 0, 2, 3, 0});
  CHECK(s.segment_waypoints[0] == std::vector<std::size_t>{4, 1});
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const auto& path = s.paths[s.waypoint_segment[i]];
    CHECK(std::find(path.begin() + 1, path.end() - 1, waypoints[i]) != path.end() - 1);
  }
  // The partition: the waypoints are corners 4.., each cutting its path, and the layout is sound.
  const BasePartition p = silhouette_partition(work.mesh, s);
  REQUIRE(p.corner_vertex.size() == 9);
  CHECK(p.sides.size() == 9);
  for (std::size_t i = 0; i < waypoints.size(); ++i) CHECK(p.corner_vertex[4 + i] == waypoints[i]);
  CHECK(base_partition_defect(work.mesh, p).empty());

  // Refused: a waypoint given twice, out of range.
  GenusReduction again = plate;
  CHECK_THROWS_WITH(
      trace_constrained_silhouette(again, Orientation::standard(),
                                   std::vector<Index>{waypoints[0], waypoints[0]}),
      Catch::Contains("silhouette landmark 1: vertex " + std::to_string(waypoints[0]) + " is given twice"));
  CHECK_THROWS_AS(
      trace_constrained_silhouette(again, Orientation::standard(), std::vector<Index>{m.num_vertices()}),
      WaypointError);
}
