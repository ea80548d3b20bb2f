// Mesh core: corner table construction and the editing operations, with the invariant checker
// run after every operation.
#include <catch2/catch.hpp>

#include <random>

#include "errors.h"
#include "mesh.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using genusmap::test::grid_disk;
using genusmap::test::grid_torus;
using genusmap::test::octahedron;
using genusmap::test::tetrahedron;

namespace {

void require_consistent(const Mesh& mesh) {
  const auto problems = check_invariants(mesh);
  INFO((problems.empty() ? std::string() : problems.front()));
  REQUIRE(problems.empty());
}

int genus_of(const Mesh& mesh) {
  const TopologyReport r = validate_mesh(mesh);
  REQUIRE(r.genus.has_value());
  return *r.genus;
}

}  // namespace

TEST_CASE("corner table of closed meshes is mutual and consistent", "[mesh]") {
  for (Mesh mesh : {tetrahedron(), octahedron(), grid_torus(12, 8)}) {
    mesh.build_corner_table();
    require_consistent(mesh);
    for (Index c = 0; c < mesh.num_corners(); ++c) {
      REQUIRE(mesh.opposite(c) != kInvalid);
      REQUIRE(mesh.opposite(mesh.opposite(c)) == c);
    }
    for (Index v = 0; v < mesh.num_vertices(); ++v) REQUIRE(!mesh.is_boundary_vertex(v));
  }
}

TEST_CASE("corner table of an open disk marks boundary fans", "[mesh]") {
  Mesh mesh = grid_disk(4);
  mesh.build_corner_table();
  require_consistent(mesh);
  Index boundary_corners = 0;
  for (Index c = 0; c < mesh.num_corners(); ++c) boundary_corners += mesh.opposite(c) == kInvalid;
  REQUIRE(boundary_corners == 16);
  REQUIRE(mesh.is_boundary_vertex(0));
  REQUIRE(!mesh.is_boundary_vertex(6));  // (1, 1) is interior
  const auto loops = mesh.boundary_loops();
  REQUIRE(loops.size() == 1);
  REQUIRE(loops[0].size() == 16);
  for (std::size_t i = 0; i < loops[0].size(); ++i)
    REQUIRE(mesh.find_half_edge(loops[0][i], loops[0][(i + 1) % loops[0].size()]) != kInvalid);
}

TEST_CASE("corner table refuses what it cannot represent", "[mesh]") {
  SECTION("edge with three faces") {
    const std::vector<double> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
    const std::vector<Index> t = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    Mesh mesh(p, t);
    REQUIRE_THROWS_WITH(mesh.build_corner_table(), Catch::Contains("non-manifold edge"));
    REQUIRE(!mesh.has_corner_table());
  }
  SECTION("inconsistent orientation") {
    Mesh mesh = tetrahedron();
    mesh.flip_face(2);
    REQUIRE_THROWS_WITH(mesh.build_corner_table(), Catch::Contains("inconsistent orientation"));
  }
  SECTION("two fans at one vertex") {
    // Two tetrahedra sharing only vertex 0.
    std::vector<double> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
    std::vector<Index> t = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 4, 5, 0, 6, 4, 0, 5, 6, 4, 6, 5};
    Mesh mesh(p, t);
    REQUIRE_THROWS_WITH(mesh.build_corner_table(), Catch::Contains("non-manifold"));
  }
  SECTION("index out of range and repeated vertex") {
    const std::vector<double> p = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    Mesh out_of_range(p, std::vector<Index>{0, 1, 7});
    REQUIRE_THROWS_AS(out_of_range.build_corner_table(), TopologyError);
    Mesh repeated(p, std::vector<Index>{0, 1, 1});
    REQUIRE_THROWS_WITH(repeated.build_corner_table(), Catch::Contains("repeats a vertex"));
  }
}

TEST_CASE("check_invariants detects broken arrays", "[mesh]") {
  const std::vector<double> p = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  Mesh dangling(p, std::vector<Index>{0, 1, 5});
  REQUIRE(!check_invariants(dangling).empty());
  Mesh repeated(p, std::vector<Index>{0, 1, 1});
  REQUIRE(!check_invariants(repeated).empty());
}

TEST_CASE("split_edge keeps the table consistent and the genus", "[mesh][edit]") {
  Mesh mesh = grid_torus(10, 6);
  mesh.build_corner_table();
  std::mt19937 rng(7);
  for (int step = 0; step < 300; ++step) {
    const Index v_before = mesh.num_vertices(), f_before = mesh.num_faces();
    const Index c = std::uniform_int_distribution<Index>(0, mesh.num_corners() - 1)(rng);
    const Index p = mesh.vertex(Mesh::next(c)), q = mesh.vertex(Mesh::prev(c));
    const Index m = mesh.split_edge(c, 0.25);
    REQUIRE(mesh.num_vertices() == v_before + 1);
    REQUIRE(mesh.num_faces() == f_before + 2);
    REQUIRE(mesh.find_half_edge(p, m) != kInvalid);
    REQUIRE(mesh.find_half_edge(m, q) != kInvalid);
    REQUIRE(mesh.find_half_edge(p, q) == kInvalid);
    REQUIRE((mesh.position(m) - (0.75 * mesh.position(p) + 0.25 * mesh.position(q))).norm() < 1e-12);
    require_consistent(mesh);
  }
  REQUIRE(genus_of(mesh) == 1);
}

TEST_CASE("split_edge on a boundary edge adds one face", "[mesh][edit]") {
  Mesh mesh = grid_disk(3);
  mesh.build_corner_table();
  Index boundary = kInvalid;
  for (Index c = 0; c < mesh.num_corners() && boundary == kInvalid; ++c)
    if (mesh.opposite(c) == kInvalid) boundary = c;
  const Index f_before = mesh.num_faces();
  const Index m = mesh.split_edge(boundary);
  REQUIRE(mesh.num_faces() == f_before + 1);
  REQUIRE(mesh.is_boundary_vertex(m));
  require_consistent(mesh);
  REQUIRE(mesh.boundary_loops().at(0).size() == 13);
}

TEST_CASE("split_face makes three faces around the new vertex", "[mesh][edit]") {
  Mesh mesh = octahedron();
  mesh.build_corner_table();
  for (Index f = 0; f < 8; ++f) {
    const Index m = mesh.split_face(f, 0.2, 0.3, 0.5);
    require_consistent(mesh);
    Index around = 0;
    for (Index c = mesh.vertex_corner(m);;) {
      ++around;
      c = mesh.swing_next(c);
      if (c == mesh.vertex_corner(m)) break;
    }
    REQUIRE(around == 3);
  }
  REQUIRE(mesh.num_faces() == 24);
  REQUIRE(genus_of(mesh) == 0);
}

TEST_CASE("cutting a torus meridian gives a cylinder, filling it a sphere", "[mesh][edit]") {
  Mesh mesh = grid_torus(12, 8);
  mesh.build_corner_table();
  std::vector<Index> meridian;
  for (Index j = 0; j < 8; ++j) meridian.push_back(3 * 8 + j);
  const auto cut = mesh.cut_along_loop(meridian);
  require_consistent(mesh);
  REQUIRE(cut.left == meridian);
  REQUIRE(cut.right.size() == 8);
  REQUIRE(mesh.num_vertices() == 12 * 8 + 8);
  TopologyReport r = validate_mesh(mesh);
  REQUIRE(r.components == 1);
  REQUIRE(r.boundary_loops == 2);
  REQUIRE(r.euler_characteristic == 0);
  REQUIRE(r.genus == 0);

  const auto loops = mesh.boundary_loops();
  REQUIRE(loops.size() == 2);
  for (const auto& loop : loops) {
    mesh.fill_boundary_loop(loop, Mesh::fan_patch(mesh, loop));
    require_consistent(mesh);
  }
  r = validate_mesh(mesh);
  REQUIRE(r.closed());
  REQUIRE(r.components == 1);
  REQUIRE(r.genus == 0);
  REQUIRE(mesh.num_faces() == 2 * 12 * 8 + 16);
}

TEST_CASE("cutting an octahedron's equator separates two halves", "[mesh][edit]") {
  Mesh mesh = octahedron();
  mesh.build_corner_table();
  const std::vector<Index> equator = {0, 1, 2, 3};
  const auto cut = mesh.cut_along_loop(equator);
  require_consistent(mesh);
  TopologyReport r = validate_mesh(mesh);
  REQUIRE(r.components == 2);
  REQUIRE(r.boundary_loops == 2);
  REQUIRE(r.genus == 0);
  // The faces left of 0 -> 1 -> 2 -> 3 (the top pyramid, seen from outside) keep the originals.
  for (Index f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k) REQUIRE((mesh.vertex(3 * f + k) < 4 || mesh.vertex(3 * f + k) == 4));
  for (Index f = 4; f < 8; ++f)
    for (int k = 0; k < 3; ++k) REQUIRE(mesh.vertex(3 * f + k) >= 5);
  for (const auto& loop : mesh.boundary_loops()) mesh.fill_boundary_loop(loop, Mesh::fan_patch(mesh, loop));
  require_consistent(mesh);
  r = validate_mesh(mesh);
  REQUIRE(r.closed());
  REQUIRE(r.components == 2);
  REQUIRE(r.genus == 0);
  (void)cut;
}

TEST_CASE("cut and fill refuse paths and patches that do not fit", "[mesh][edit]") {
  Mesh mesh = grid_torus(8, 6);
  mesh.build_corner_table();
  const Index faces = mesh.num_faces();
  REQUIRE_THROWS_WITH(mesh.cut_along_loop(std::vector<Index>{0, 1, 2, 1}), Catch::Contains("twice"));
  REQUIRE_THROWS_WITH(mesh.cut_along_loop(std::vector<Index>{0, 1, 20}), Catch::Contains("not an edge"));
  REQUIRE_THROWS_AS(mesh.cut_along_loop(std::vector<Index>{0, 1}), TopologyError);
  require_consistent(mesh);

  std::vector<Index> meridian;
  for (Index j = 0; j < 6; ++j) meridian.push_back(j);
  mesh.cut_along_loop(meridian);
  const auto loops = mesh.boundary_loops();
  // Patch with the loop's orientation instead of its reverse.
  Mesh::FillPatch wrong = Mesh::fan_patch(mesh, loops[0]);
  for (std::size_t t = 0; t < wrong.triangles.size(); t += 3)
    std::swap(wrong.triangles[t], wrong.triangles[t + 1]);
  REQUIRE_THROWS_AS(mesh.fill_boundary_loop(loops[0], wrong), TopologyError);
  // A loop that is not a boundary.
  REQUIRE_THROWS_WITH(mesh.fill_boundary_loop(std::vector<Index>{7, 8, 14}, Mesh::fan_patch(mesh, loops[0])),
                      Catch::Contains("not a boundary edge"));
  REQUIRE(mesh.num_faces() == faces);
  require_consistent(mesh);
}

TEST_CASE("core arrays stay within 100 bytes per face", "[mesh]") {
  Mesh mesh = grid_torus(200, 100);
  mesh.build_corner_table();
  const double per_face = double(mesh.memory_bytes()) / mesh.num_faces();
  INFO("bytes per face: " << per_face);
  REQUIRE(per_face <= 100.0);
}
