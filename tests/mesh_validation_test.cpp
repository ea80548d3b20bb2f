// Validation and topology report, on hand-made defects and on the public mesh suite.
#include <catch2/catch.hpp>

#include <limits>

#include "mesh_io.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

TEST_CASE("closed surfaces report their genus", "[validation]") {
  TopologyReport r = validate_mesh(tetrahedron());
  REQUIRE(r.closed());
  REQUIRE(r.manifold());
  REQUIRE(r.genus == 0);
  REQUIRE(r.euler_characteristic == 2);
  REQUIRE(r.edges == 6);
  r = validate_mesh(grid_torus(10, 6));
  REQUIRE(r.genus == 1);
  REQUIRE(r.euler_characteristic == 0);
  REQUIRE(r.components == 1);
  REQUIRE(closed_surface_defect(r).empty());
}

TEST_CASE("open and multi-component meshes", "[validation]") {
  TopologyReport r = validate_mesh(grid_disk(3));
  REQUIRE(!r.closed());
  REQUIRE(r.boundary_loops == 1);
  REQUIRE(r.boundary_edges == 12);
  REQUIRE(r.genus == 0);
  REQUIRE_THAT(closed_surface_defect(r), Catch::Contains("12 boundary edges in 1 open boundary loop"));

  // Two tetrahedra side by side.
  const Mesh a = tetrahedron();
  std::vector<double> p;
  std::vector<Index> t;
  for (int copy = 0; copy < 2; ++copy) {
    for (Index v = 0; v < 4; ++v) p.insert(p.end(), {a.x()[v] + 5 * copy, a.y()[v], a.z()[v]});
    for (Index i : a.triangles()) t.push_back(i + 4 * copy);
  }
  r = validate_mesh(Mesh(p, t));
  REQUIRE(r.components == 2);
  REQUIRE(r.genus == 0);
  REQUIRE_THAT(closed_surface_defect(r), Catch::Contains("2 components"));
}

TEST_CASE("non-manifold edges and vertices", "[validation]") {
  const std::vector<double> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  TopologyReport r = validate_mesh(Mesh(p, std::vector<Index>{0, 1, 2, 1, 0, 3, 0, 1, 4}));
  REQUIRE(r.nonmanifold_edges == 1);
  REQUIRE(!r.manifold());
  REQUIRE(!r.genus);
  REQUIRE(r.duplicate_faces == 0);
  REQUIRE_THAT(closed_surface_defect(r), Catch::Contains("shared by more than two faces"));

  // A tetrahedron with one face repeated as is and one repeated the other way round.
  const Mesh tet = tetrahedron();
  std::vector<Index> twice(tet.triangles().begin(), tet.triangles().end());
  twice.insert(twice.end(), {twice[0], twice[1], twice[2], twice[5], twice[4], twice[3]});
  r = validate_mesh(Mesh(std::vector<double>{1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1}, twice));
  CHECK(r.duplicate_faces == 2);
  CHECK(r.nonmanifold_edges == 5);
  CHECK_THAT(closed_surface_defect(r),
             Catch::StartsWith("is not manifold: 2 faces repeat the three vertices"));

  std::vector<double> q = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
  std::vector<Index> t = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3, 0, 4, 5, 0, 6, 4, 0, 5, 6, 4, 6, 5};
  r = validate_mesh(Mesh(q, t));
  REQUIRE(r.nonmanifold_edges == 0);
  REQUIRE(r.nonmanifold_vertices == 1);
  REQUIRE(r.closed());
  REQUIRE(!r.genus);
}

TEST_CASE("orientation defects and their repair", "[validation]") {
  Mesh mesh = tetrahedron();
  mesh.flip_face(1);
  TopologyReport r = validate_mesh(mesh);
  REQUIRE(r.inconsistent_edges == 3);
  REQUIRE(r.orientable);
  REQUIRE(r.genus == 0);
  REQUIRE_THAT(closed_surface_defect(r), Catch::Contains("inconsistently oriented"));
  REQUIRE(orient_consistently(mesh) == 1);
  REQUIRE(validate_mesh(mesh).inconsistent_edges == 0);
  mesh.build_corner_table();
  REQUIRE(check_invariants(mesh).empty());

  // Inside-out torus: every face flipped, fixed by the volume sign.
  Mesh torus = grid_torus(8, 6);
  const Index faces = torus.num_faces();
  for (Index f = 0; f < faces; ++f) torus.flip_face(f);
  Mesh reference = grid_torus(8, 6);
  REQUIRE(orient_consistently(torus) + orient_consistently(reference) == faces);
  REQUIRE(std::equal(torus.triangles().begin(), torus.triangles().end(), reference.triangles().begin()));

  // Moebius strip: 3 quads around, the last joined with a half twist.
  std::vector<double> p;
  for (int i = 0; i < 6; ++i) {
    const double angle = 2 * 3.14159265 * (i % 3) / 3.0;
    p.insert(p.end(), {std::cos(angle), std::sin(angle), i < 3 ? -0.3 : 0.3});
  }
  // Bottom vertices 0..2, top 3..5; strip i joins (i, i+1) bottom/top; the last swaps them.
  std::vector<Index> t = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4, 2, 5, 0, 2, 0, 3};
  r = validate_mesh(Mesh(p, t));
  REQUIRE(!r.orientable);
  REQUIRE(!r.genus);
}

TEST_CASE("degenerate, zero-area, unreferenced and non-finite data", "[validation]") {
  std::vector<double> p = {0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 9, 9, 9};
  TopologyReport r = validate_mesh(Mesh(p, std::vector<Index>{0, 1, 2, 0, 1, 3, 1, 1, 2}));
  REQUIRE(r.degenerate_faces == 1);
  REQUIRE(r.zero_area_faces == 1);  // 0, 1, 3 are collinear
  REQUIRE(r.unreferenced_vertices == 1);
  REQUIRE(r.bbox_max[0] == 2.0);  // the unreferenced vertex is not in the box
  p[0] = std::numeric_limits<double>::quiet_NaN();
  r = validate_mesh(Mesh(p, std::vector<Index>{0, 1, 2}));
  REQUIRE(r.nonfinite_vertices == 1);
  REQUIRE(!r.genus);
  REQUIRE_THAT(closed_surface_defect(r), Catch::Contains("NaN"));
}

namespace {

struct SuiteEntry {
  std::string file;
  Index vertices, faces;
  int genus;
};

/// The rows of ../shared/meshes/README.md's table: | file | vertices | faces | genus | ...
std::vector<SuiteEntry> suite_entries(const std::filesystem::path& folder) {
  std::vector<SuiteEntry> entries;
  std::istringstream readme(read_text(folder / "README.md"));
  for (std::string line; std::getline(readme, line);) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, '|');) {
      cell.erase(0, cell.find_first_not_of(' '));
      cell.erase(cell.find_last_not_of(' ') + 1);
      cells.push_back(cell);
    }
    // cells[0] is the text before the first '|'.
    if (cells.size() < 5 || cells[1].find('/') != std::string::npos) continue;
    const std::string& file = cells[1];
    const bool mesh_file = file.ends_with(".obj") || file.ends_with(".off");
    const auto is_number = [](const std::string& s) {
      return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
    };
    if (mesh_file && is_number(cells[2]) && is_number(cells[3]) && is_number(cells[4]))
      entries.push_back(
          {file, Index(std::stoul(cells[2])), Index(std::stoul(cells[3])), std::stoi(cells[4])});
  }
  return entries;
}

}  // namespace

TEST_CASE("every shared mesh reports the genus and counts of its README", "[validation][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto entries = suite_entries(folder);
  REQUIRE(entries.size() >= 20);
  for (const auto& entry : entries) {
    INFO(entry.file);
    const io::ImportedMesh in = io::read_mesh(folder / entry.file);
    const TopologyReport r = validate_mesh(in.mesh);
    CHECK(r.vertices == entry.vertices);
    CHECK(r.faces == entry.faces);
    CHECK(r.genus == entry.genus);
    CHECK(r.closed());
    CHECK(r.manifold());
    CHECK(r.components == 1);
  }
}

TEST_CASE("the shared bad meshes report their defects", "[validation][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  TopologyReport hand = validate_mesh(io::read_mesh(folder / "bad/hand-open-boundary.obj").mesh);
  CHECK(hand.boundary_edges == 16);
  CHECK(hand.boundary_loops == 1);
  CHECK(hand.components == 1);
  CHECK(!hand.closed());
  CHECK_THAT(closed_surface_defect(hand), Catch::Contains("not closed"));

  TopologyReport beetle = validate_mesh(io::read_mesh(folder / "bad/beetle-nonmanifold.obj").mesh);
  CHECK(beetle.nonmanifold_edges == 47);
  CHECK(beetle.components == 2);
  CHECK(beetle.boundary_edges > 0);
  CHECK(!beetle.manifold());
  CHECK(!beetle.genus);

  TopologyReport teapot = validate_mesh(io::read_mesh(folder / "bad/teapot-open-multicomponent.obj").mesh);
  // The README counts the file's own vertex indices (4 parts). Two parts share 42 rim positions,
  // and OBJ, as Assimp reads it, keeps no vertex identity apart from position, so the weld joins them.
  CHECK(teapot.components == 3);
  CHECK(teapot.boundary_loops >= 4);
  CHECK(!teapot.closed());
  CHECK(!closed_surface_defect(teapot).empty());
}
