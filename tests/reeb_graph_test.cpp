// Reeb graph: nodes, arcs and face labels of PL functions on closed surfaces.
#include <catch2/catch.hpp>

#include "mesh_io.h"
#include "procedural.h"
#include "reeb_graph.h"
#include "test_helpers.h"
#include "topology_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

void require_consistent_graph(const Mesh& mesh, const ReebGraph& g, int genus) {
  REQUIRE(g.cycle_count() == genus);
  REQUIRE(g.num_nodes() >= 2);
  for (Index a = 0; a < g.num_arcs(); ++a) REQUIRE(g.arc_lower[a] < g.arc_upper[a]);
  // Node degrees: extrema 1, saddles at least 3; the global minimum and maximum are the ends.
  REQUIRE(g.down_degree(0) == 0);
  REQUIRE(g.up_degree(g.num_nodes() - 1) == 0);
  for (Index n = 0; n < g.num_nodes(); ++n) {
    const Index degree = g.down_degree(n) + g.up_degree(n);
    REQUIRE((degree == 1 || degree >= 3));
  }
  // Every face spans at least one arc, and every arc is spanned by some face.
  std::vector<char> seen(g.num_arcs(), 0);
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    REQUIRE(!g.arcs_of_face(f).empty());
    for (Index a : g.arcs_of_face(f)) seen[a] = 1;
  }
  REQUIRE(std::count(seen.begin(), seen.end(), 1) == g.num_arcs());
}

}  // namespace

TEST_CASE("Reeb graph of a standing torus has one loop", "[reeb]") {
  Mesh torus = grid_torus(16, 10);
  torus.build_corner_table();
  const ReebGraph g = build_reeb_graph(torus, height_ranks(torus));
  require_consistent_graph(torus, g, 1);
  REQUIRE(g.num_nodes() == 4);  // minimum, split, merge, maximum
  REQUIRE(g.num_arcs() == 4);
  REQUIRE(g.up_degree(1) == 2);
  REQUIRE(g.down_degree(2) == 2);
}

TEST_CASE("Reeb graph of a sphere is a tree", "[reeb]") {
  Mesh sphere = make_sphere(3);
  sphere.build_corner_table();
  // A wavy height creates extra extrema and saddles; the graph must stay a tree.
  const ReebGraph g =
      build_reeb_graph(sphere, height_ranks(sphere, Eigen::Vector3d(0.3, 1, 0.2).normalized()));
  require_consistent_graph(sphere, g, 0);
}

TEST_CASE("Reeb graphs of generated surfaces have g loops", "[reeb]") {
  for (int genus : {1, 2, 3, 5, 8, 13, 32}) {
    for (Index faces : {Index(250 * (genus + 1)), Index(4000 + 400 * genus)}) {
      INFO("genus " << genus << ", faces " << faces);
      Mesh mesh = make_genus_surface(genus, faces);
      mesh.build_corner_table();
      for (const Eigen::Vector3d& up : std::vector<Eigen::Vector3d>{
               Eigen::Vector3d::UnitY(), Eigen::Vector3d(1, 0.2, 0.1).normalized()}) {
        const ReebGraph g = build_reeb_graph(mesh, height_ranks(mesh, up));
        require_consistent_graph(mesh, g, genus);
      }
    }
  }
}

TEST_CASE("Reeb graphs of the shared meshes have g loops", "[reeb][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  for (const char* name : {"torus-25v.obj", "torus-100v.obj", "kitten-750v.obj", "skull-5k.obj", "3holes.off",
                           "fertility.off", "cow.off", "cube-26v.obj"}) {
    INFO(name);
    Mesh mesh = io::read_mesh(folder / name).mesh;
    mesh.build_corner_table();
    const int genus = *validate_mesh(mesh).genus;
    require_consistent_graph(mesh, build_reeb_graph(mesh, height_ranks(mesh)), genus);
  }
}
