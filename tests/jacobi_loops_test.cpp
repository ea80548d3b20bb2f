// Jacobi loops: g simple, disjoint, non-separating loops, also on very coarse meshes.
#include <catch2/catch.hpp>

#include <random>

#include "genus_reduction.h"
#include "jacobi_loops.h"
#include "mesh_io.h"
#include "procedural.h"
#include "test_helpers.h"
#include "topology_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

JacobiLoops loops_of(Mesh mesh, const Eigen::Vector3d& up = Eigen::Vector3d::UnitY()) {
  mesh.build_corner_table();
  const ReebGraph graph = build_reeb_graph(mesh, height_ranks(mesh, up));
  const auto pairs = pair_saddles(graph);
  return trace_jacobi_loops(mesh, graph, pairs);
}

void require_good_loops(const Mesh& input, const JacobiLoops& loops, int genus) {
  const std::string defect = loop_defect(loops.mesh, loop_vertices(loops), genus);
  INFO(defect);
  REQUIRE(defect.empty());
  REQUIRE(check_invariants(loops.mesh).empty());
  REQUIRE(validate_mesh(loops.mesh).genus == genus);
  // The input's vertices keep their positions.
  for (Index v = 0; v < input.num_vertices(); ++v) REQUIRE(loops.mesh.position(v) == input.position(v));
  REQUIRE(loops.origin_face.size() == loops.mesh.num_faces());
}

}  // namespace

TEST_CASE("a torus gets one non-separating loop", "[loops]") {
  const Mesh torus = grid_torus(16, 10);
  require_good_loops(torus, loops_of(torus), 1);
}

TEST_CASE("generated surfaces get g loops, coarse and dense", "[loops]") {
  for (int genus : {1, 2, 3, 5, 8, 13, 32}) {
    for (Index faces : {Index(250 * (genus + 1)), Index(3000 + 500 * genus)}) {
      INFO("genus " << genus << ", faces " << faces);
      const Mesh mesh = make_genus_surface(genus, faces);
      for (const Eigen::Vector3d& up :
           std::vector<Eigen::Vector3d>{Eigen::Vector3d::UnitY(), Eigen::Vector3d(1, 0.3, 0.2).normalized()})
        require_good_loops(mesh, loops_of(mesh, up), genus);
    }
  }
}

TEST_CASE("the coarsest tori still get their loop", "[loops]") {
  for (auto [nu, nv] : {std::pair<Index, Index>{3, 3}, {4, 3}, {5, 3}, {6, 4}}) {
    INFO(nu << " x " << nv);
    const Mesh torus = grid_torus(nu, nv);
    for (const Eigen::Vector3d& up :
         std::vector<Eigen::Vector3d>{Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
                                      Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0.3, 0.8, 0.5).normalized()})
      require_good_loops(torus, loops_of(torus, up), 1);
  }
}

TEST_CASE("shared meshes of genus > 0 get g loops", "[loops][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  for (const char* name : {"torus-25v.obj", "torus-100v.obj", "torus-1600v.obj", "torus-2304v.obj",
                           "kitten-750v.obj", "skull-5k.obj", "3holes.off", "fertility.off"}) {
    INFO(name);
    const Mesh mesh = io::read_mesh(folder / name).mesh;
    const int genus = *validate_mesh(mesh).genus;
    for (const Eigen::Vector3d& up : std::vector<Eigen::Vector3d>{
             Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()})
      require_good_loops(mesh, loops_of(mesh, up), genus);
  }
}

TEST_CASE("genus reduction along the Jacobi loops leaves a closed genus-0 surface",
          "[loops][genus_reduction]") {
  std::vector<std::pair<std::string, Mesh>> cases;
  for (int genus : {1, 2, 3, 8, 32})
    cases.emplace_back("plate " + std::to_string(genus), make_genus_surface(genus, 250 * (genus + 1)));
  cases.emplace_back("torus 3x3", grid_torus(3, 3));
  if (const auto folder = shared_meshes(); !folder.empty())
    for (const char* name : {"torus-25v.obj", "kitten-750v.obj", "3holes.off", "fertility.off"})
      cases.emplace_back(name, io::read_mesh(folder / name).mesh);
  for (auto& [name, input] : cases) {
    INFO(name);
    const JacobiLoops loops = loops_of(input);
    const GenusReduction reduced = reduce_genus(loops.mesh, loop_vertices(loops));
    const TopologyReport r = validate_mesh(reduced.mesh);
    REQUIRE(r.closed());
    REQUIRE(r.manifold());
    REQUIRE(r.components == 1);
    REQUIRE(r.genus == 0);
    REQUIRE(r.zero_area_faces == 0);
    REQUIRE(reduced.patches.size() == 2 * loops.loops.size());
    for (Index v = 0; v < input.num_vertices(); ++v) REQUIRE(reduced.mesh.position(v) == input.position(v));
  }
}

TEST_CASE("fair-function loops hold under arbitrary orientations", "[loops]") {
  // Fixed seed: the same orientations every run.
  std::mt19937 rng(20261214);
  std::normal_distribution<double> normal(0, 1);
  std::vector<std::pair<std::string, Mesh>> cases;
  for (int genus : {1, 3, 9, 32})
    cases.emplace_back("plate " + std::to_string(genus), make_genus_surface(genus, 250 * (genus + 1)));
  cases.emplace_back("torus 3x3", grid_torus(3, 3));
  if (const auto folder = shared_meshes(); !folder.empty())
    for (const char* name : {"torus-25v.obj", "kitten-750v.obj", "skull-5k.obj", "fertility.off"})
      cases.emplace_back(name, io::read_mesh(folder / name).mesh);
  for (auto& [name, mesh] : cases) {
    mesh.build_corner_table();
    const int genus = *validate_mesh(mesh).genus;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d up(normal(rng), normal(rng), normal(rng)),
          view(normal(rng), normal(rng), normal(rng));
      INFO(name << ", up " << up.transpose() << ", view " << view.transpose());
      const TunnelLoops found = find_tunnel_loops(mesh, Orientation::from_up_view(up, view));
      REQUIRE(found.critical.minima == 1);
      REQUIRE(found.critical.maxima == 1);
      REQUIRE(found.critical.saddles == Index(2 * genus));
      const std::string defect = loop_defect(found.loops.mesh, loop_vertices(found.loops), genus);
      INFO(defect);
      REQUIRE(defect.empty());
    }
  }
}

TEST_CASE("a homotopy choice retraces one loop under another orientation and keeps the others",
          "[loops][homotopy]") {
  Mesh mesh = make_genus_surface(3, 4000);
  mesh.build_corner_table();
  const TunnelLoops found = find_tunnel_loops(mesh);
  const HomotopyChoice choice{1, Orientation::from_up_view({0, 0, 1}, {1, 0, 0})};
  const std::optional<JacobiLoops> chosen = choose_loop_homotopy(mesh, found.loops, choice);
  REQUIRE(chosen);
  REQUIRE(chosen->loops.size() == 3);
  // The other loops are kept vertex for vertex: the refinement only appends vertices.
  REQUIRE(chosen->loops[0].vertices == found.loops.loops[0].vertices);
  REQUIRE(chosen->loops[2].vertices == found.loops.loops[2].vertices);
  REQUIRE(chosen->loops[1].vertices != found.loops.loops[1].vertices);
  REQUIRE(independent_loops_defect(chosen->mesh, chosen->loops).empty());
  require_good_loops(mesh, *chosen, 3);
  REQUIRE(chosen->input_vertices == mesh.num_vertices());

  // The same as the stages one by one: that orientation's function, Reeb graph and pairs.
  const MorseFunction function = fair_morse_function(mesh, choice.orientation);
  const ReebGraph graph = build_reeb_graph(mesh, function.rank);
  const JacobiLoops by_hand = retrace_loop(found.loops, 1, graph, pair_saddles(graph)[1]);
  REQUIRE(by_hand.loops[1].vertices == chosen->loops[1].vertices);
  REQUIRE(by_hand.mesh.num_faces() == chosen->mesh.num_faces());
}

TEST_CASE("a homotopy choice of a loop that does not exist changes nothing", "[loops][homotopy]") {
  Mesh mesh = make_genus_surface(2, 1500);
  mesh.build_corner_table();
  const TunnelLoops found = find_tunnel_loops(mesh);
  REQUIRE(!choose_loop_homotopy(mesh, found.loops, {2, Orientation::standard()}));
  REQUIRE(!choose_loop_homotopy(mesh, found.loops, {std::size_t(-1), Orientation::standard()}));
}

TEST_CASE("the caller checks a chosen set: one choice can make it dependent", "[loops][homotopy]") {
  Mesh mesh = make_genus_surface(2, 6000);
  mesh.build_corner_table();
  const TunnelLoops found = find_tunnel_loops(mesh);
  const std::optional<JacobiLoops> chosen =
      choose_loop_homotopy(mesh, found.loops, {1, Orientation::from_up_view({1, 0, 0}, {0, 0, -1})});
  REQUIRE(chosen);
  REQUIRE(independent_loops_defect(chosen->mesh, chosen->loops) == "the loops separate the surface");
}
