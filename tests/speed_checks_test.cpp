// The cheaper paths the morph command takes for speed give the same answers as the full ones:
// the keyframes' edge counts (count_edge_kinds against validate_mesh), and the import helper's
// environment (huge pages for Assimp's stream buffer, whatever else the user tuned kept).
#include <catch2/catch.hpp>

#include <cstdlib>

#include "mesh_validation.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

void require_same_edge_counts(const Mesh& mesh) {
  const TopologyReport full = validate_mesh(mesh);
  const EdgeKinds kinds = count_edge_kinds(mesh.triangles(), mesh.num_vertices());
  CHECK(kinds.edges == full.edges);
  CHECK(kinds.boundary_edges == full.boundary_edges);
  CHECK(kinds.nonmanifold_edges == full.nonmanifold_edges);
}

Mesh with_triangles(const Mesh& mesh, std::vector<Index> triangles) {
  std::vector<double> positions;
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = mesh.position(v);
    positions.insert(positions.end(), {p.x(), p.y(), p.z()});
  }
  return Mesh(positions, triangles);
}

}  // namespace

TEST_CASE("count_edge_kinds gives validate_mesh's edge counts on closed, open and non-manifold meshes",
          "[speed][validation]") {
  const Mesh torus = make_torus(2, 0.5, 24, 12);
  const auto tri = torus.triangles();
  const std::vector<Index> closed(tri.begin(), tri.end());
  require_same_edge_counts(torus);
  CHECK(count_edge_kinds(closed, torus.num_vertices()).boundary_edges == 0);

  // Two faces removed: a hole of 4 boundary edges (adjacent faces) and one of 3.
  std::vector<Index> open(closed.begin() + 6, closed.end());
  open.erase(open.begin() + 300, open.begin() + 303);
  require_same_edge_counts(with_triangles(torus, open));
  CHECK(count_edge_kinds(open, torus.num_vertices()).boundary_edges == 7);

  // A repeated face (three edges with three faces each) and a face that repeats a vertex (left out).
  std::vector<Index> bad = closed;
  bad.insert(bad.end(), {closed[0], closed[1], closed[2], closed[3], closed[3], closed[4]});
  require_same_edge_counts(with_triangles(torus, bad));
  CHECK(count_edge_kinds(bad, torus.num_vertices()).nonmanifold_edges == 3);

  const Mesh g3 = make_genus_surface(3, 5000);
  require_same_edge_counts(g3);
}

TEST_CASE("the import helper runs with glibc's huge-page tunable, after the user's own tunables",
          "[speed][io]") {
  const std::filesystem::path helper =
      std::filesystem::path(GENUSMAP_TOOL).parent_path().parent_path() / "io" / "genusmap-import";
  if (!std::filesystem::exists(helper)) {
    WARN("skipped: no import helper at " << helper);
    return;
  }
  const auto folder = scratch_folder("speed-import-env");
  const auto seen = folder / "tunables.txt";
  // A helper that records the tunables it was started with, then imports as the real one does.
  const auto wrapper = folder / "import.sh";
  write_text(wrapper, "#!/bin/sh\nprintf '%s' \"$GLIBC_TUNABLES\" > '" + seen.string() + "'\nexec '" +
                          helper.string() + "' \"$@\"\n");
  std::filesystem::permissions(wrapper, std::filesystem::perms::owner_all);
  const Mesh torus = make_torus(2, 0.5, 16, 8);
  const auto mesh = folder / "torus.obj";
  std::string obj;
  for (Index v = 0; v < torus.num_vertices(); ++v) {
    const Eigen::Vector3d p = torus.position(v);
    obj += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  }
  for (Index f = 0; f < torus.num_faces(); ++f)
    obj += "f " + std::to_string(torus.vertex(3 * f) + 1) + " " +
           std::to_string(torus.vertex(3 * f + 1) + 1) + " " + std::to_string(torus.vertex(3 * f + 2) + 1) +
           "\n";
  write_text(mesh, obj);

  const auto info = [&](const std::string& tunables) {
    std::filesystem::remove(seen);
    const ToolRun run = run_command(tunables + " GENUSMAP_IMPORT_HELPER='" + wrapper.string() + "' " +
                                    GENUSMAP_TOOL + " info '" + mesh.string() + "'");
    REQUIRE(run.exit_code == 0);
    CHECK(run.out.find("genus              1") != std::string::npos);
    return read_text(seen);
  };
  CHECK(info("env -u GLIBC_TUNABLES") == "glibc.malloc.hugetlb=1");
  CHECK(info("GLIBC_TUNABLES=glibc.malloc.arena_max=2") == "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
  // A user who chose the tunable keeps the choice.
  CHECK(info("GLIBC_TUNABLES=glibc.malloc.hugetlb=0") == "glibc.malloc.hugetlb=0");
}
