// Validation and topology report, on hand-made defects and on the public mesh suite.
#include <catch2/catch.hpp>

#include <limits>
#include <map>

#include "mesh_io.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// The mesh with the faces `flip` wound the other way round.
Mesh with_flipped_faces(const Mesh& mesh, const std::vector<Index>& flip) {
  std::vector<Index> t(mesh.triangles().begin(), mesh.triangles().end());
  for (const Index f : flip) std::swap(t[3 * f + 1], t[3 * f + 2]);
  std::vector<double> p;
  for (Index v = 0; v < mesh.num_vertices(); ++v) p.insert(p.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
  return Mesh(p, t);
}

/// The faces with an edge on the boundary.
std::vector<Index> boundary_faces(const Mesh& mesh) {
  std::map<std::pair<Index, Index>, int> uses;
  const auto t = mesh.triangles();
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index a = t[c], b = t[Mesh::next(c)];
    ++uses[{std::min(a, b), std::max(a, b)}];
  }
  std::vector<Index> faces;
  for (Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Index a = t[3 * f + k], b = t[3 * f + (k + 1) % 3];
      if (uses[{std::min(a, b), std::max(a, b)}] == 1) {
        faces.push_back(f);
        break;
      }
    }
  return faces;
}

}  // namespace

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
  // Faces along its rim wound the wrong way: the same one hole and the same genus.
  const Mesh hand_mesh = io::read_mesh(folder / "bad/hand-open-boundary.obj").mesh;
  std::vector<Index> rim = boundary_faces(hand_mesh);
  rim.resize(std::min<std::size_t>(rim.size(), 2));
  const TopologyReport hand_wound = validate_mesh(with_flipped_faces(hand_mesh, rim));
  CHECK(hand_wound.inconsistent_edges > 0);
  CHECK(hand_wound.boundary_loops == 1);
  CHECK(hand_wound.genus == hand.genus);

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
  CHECK(teapot.boundary_loops == 6);
  Index rim_edges = 0;
  for (const BoundaryLoop& loop : teapot.loops) rim_edges += loop.edges;
  CHECK(rim_edges == teapot.boundary_edges);
  // The weld leaves one pinched vertex on the body: that part has no genus, the other two do.
  REQUIRE(teapot.component_reports.size() == 3);
  CHECK(!teapot.component_reports[0].genus);
  CHECK(teapot.component_reports[1].genus == 0);
  CHECK(teapot.component_reports[2].genus == 0);
  CHECK(!teapot.closed());
  CHECK(!closed_surface_defect(teapot).empty());
}

TEST_CASE("boundary loops and genus do not depend on how the faces are wound", "[validation]") {
  // A disk: one rim, every other face on it flipped (each flip reverses that face's rim edge).
  const Mesh disk = grid_disk(6);
  const TopologyReport straight = validate_mesh(disk);
  std::vector<Index> flip;
  const std::vector<Index> rim = boundary_faces(disk);
  for (std::size_t i = 0; i < rim.size(); i += 2) flip.push_back(rim[i]);
  const TopologyReport wound = validate_mesh(with_flipped_faces(disk, flip));
  CHECK(wound.inconsistent_edges > 0);
  CHECK(wound.orientable);
  CHECK(wound.boundary_edges == straight.boundary_edges);
  CHECK(wound.boundary_loops == 1);
  REQUIRE(wound.loops.size() == 1);
  CHECK(wound.loops[0].edges == wound.boundary_edges);
  CHECK(wound.loops[0].vertices == wound.boundary_edges);  // a simple cycle
  CHECK(wound.loops[0].length == Approx(straight.loops.at(0).length));
  CHECK(wound.genus == 0);

  // A torus with one face cut out: genus 1 and one hole, flipped or not.
  const Mesh torus = grid_torus(12, 8);
  std::vector<double> p;
  for (Index v = 0; v < torus.num_vertices(); ++v)
    p.insert(p.end(), {torus.x()[v], torus.y()[v], torus.z()[v]});
  const std::vector<Index> t(torus.triangles().begin() + 3, torus.triangles().end());
  const Mesh holed(p, t);
  const TopologyReport h = validate_mesh(holed);
  CHECK(h.boundary_loops == 1);
  CHECK(h.genus == 1);
  const TopologyReport hw = validate_mesh(with_flipped_faces(holed, boundary_faces(holed)));
  CHECK(hw.inconsistent_edges > 0);
  CHECK(hw.boundary_loops == 1);
  CHECK(hw.genus == 1);
  REQUIRE(hw.component_reports.size() == 1);
  CHECK(hw.component_reports[0].genus == 1);
  CHECK(hw.component_reports[0].boundary_loops == 1);
}

TEST_CASE("each part and each hole is listed with its own figures", "[validation]") {
  // A disk beside a torus with two faces cut apart (two holes).
  const Mesh disk = grid_disk(3), torus = grid_torus(12, 8);
  std::vector<double> p;
  std::vector<Index> t;
  for (Index v = 0; v < disk.num_vertices(); ++v) p.insert(p.end(), {disk.x()[v], disk.y()[v], disk.z()[v]});
  t.assign(disk.triangles().begin(), disk.triangles().end());
  const Index offset = disk.num_vertices();
  for (Index v = 0; v < torus.num_vertices(); ++v)
    p.insert(p.end(), {torus.x()[v] + 10, torus.y()[v], torus.z()[v]});
  const auto tt = torus.triangles();
  for (std::size_t c = 0; c < tt.size(); ++c) {
    const std::size_t f = c / 3;
    if (f == 0 || f == 40) continue;  // two faces far apart: two holes
    t.push_back(tt[c] + offset);
  }
  const TopologyReport r = validate_mesh(Mesh(p, t));
  REQUIRE(r.component_reports.size() == 2);
  CHECK(r.component_reports[0].vertices == disk.num_vertices());
  CHECK(r.component_reports[0].faces == disk.num_faces());
  CHECK(r.component_reports[0].boundary_loops == 1);
  CHECK(r.component_reports[0].genus == 0);
  CHECK(r.component_reports[1].vertices == torus.num_vertices());
  CHECK(r.component_reports[1].faces == torus.num_faces() - 2);
  CHECK(r.component_reports[1].boundary_loops == 2);
  CHECK(r.component_reports[1].genus == 1);
  CHECK(r.genus == 1);
  REQUIRE(r.loops.size() == 3);
  CHECK(r.loops[0].component == 0);
  CHECK(r.loops[1].component == 1);
  CHECK(r.loops[2].component == 1);
  for (std::size_t i = 1; i < 3; ++i) {
    CHECK(r.loops[i].edges == 3);
    CHECK(r.loops[i].vertices == 3);
    CHECK(r.loops[i].point[0] > 5);  // on the torus
  }
}
