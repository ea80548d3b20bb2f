// Saddle pairing by extended persistence, checked against Z2 matrix reduction.
#include <catch2/catch.hpp>

#include "procedural.h"
#include "saddle_pairing.h"
#include "test_helpers.h"
#include "topology_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

ReebGraph graph_from_arcs(Index nodes, const std::vector<std::pair<Index, Index>>& arcs) {
  ReebGraph g;
  for (Index n = 0; n < nodes; ++n) {
    g.node_vertex.push_back(n);
    g.node_rank.push_back(n);
  }
  for (auto [lo, hi] : arcs) {
    g.arc_lower.push_back(lo);
    g.arc_upper.push_back(hi);
  }
  return g;
}

void require_valid_pairs(const ReebGraph& g, const std::vector<LoopPair>& pairs) {
  REQUIRE(pairs.size() == std::size_t(g.cycle_count()));
  std::vector<std::pair<Index, Index>> simple;
  for (const LoopPair& p : pairs) {
    simple.emplace_back(p.split_node, p.merge_node);
    REQUIRE(p.split_node < p.merge_node);
    // Each branch is a path of arcs from the split node up to the merge node; the two branches
    // share no arc and no node other than their ends.
    std::vector<Index> inner_nodes;
    for (const auto& branch : p.branch) {
      REQUIRE(!branch.empty());
      Index at = p.split_node;
      for (Index arc : branch) {
        REQUIRE((g.arc_lower[arc] == at || g.arc_upper[arc] == at));
        at = g.arc_lower[arc] == at ? g.arc_upper[arc] : g.arc_lower[arc];
        if (at != p.merge_node) inner_nodes.push_back(at);
      }
      REQUIRE(at == p.merge_node);
    }
    REQUIRE(p.branch[0] != p.branch[1]);
    std::sort(inner_nodes.begin(), inner_nodes.end());
    REQUIRE(std::adjacent_find(inner_nodes.begin(), inner_nodes.end()) == inner_nodes.end());
  }
  std::sort(simple.begin(), simple.end());
  REQUIRE(simple == pair_saddles_by_matrix_reduction(g));
}

}  // namespace

TEST_CASE("interleaved tunnels (seed Figure 2) get distinct split saddles", "[pairing]") {
  // 0 minimum, 1 and 2 split saddles, 3 and 4 merge saddles, 5 maximum. Walking down both
  // branches from 4 can end at 1, which also closes the loop of 3: the pairing must not reuse it.
  const ReebGraph g = graph_from_arcs(6, {{0, 1}, {1, 2}, {1, 3}, {2, 3}, {2, 4}, {3, 4}, {4, 5}});
  REQUIRE(g.cycle_count() == 2);
  const auto pairs = pair_saddles(g);
  require_valid_pairs(g, pairs);
  REQUIRE(pairs[0].split_node == 1);
  REQUIRE(pairs[0].merge_node == 3);
  REQUIRE(pairs[1].split_node == 2);
  REQUIRE(pairs[1].merge_node == 4);
}

TEST_CASE("nested and parallel loops", "[pairing]") {
  // A double arc (a thin tunnel between a split and a merge) inside a larger loop.
  const ReebGraph nested = graph_from_arcs(6, {{0, 1}, {1, 2}, {1, 4}, {2, 3}, {2, 3}, {3, 4}, {4, 5}});
  require_valid_pairs(nested, pair_saddles(nested));
  // Two tunnels one after the other.
  const ReebGraph chain = graph_from_arcs(6, {{0, 1}, {1, 2}, {1, 2}, {2, 3}, {3, 4}, {3, 4}, {4, 5}});
  require_valid_pairs(chain, pair_saddles(chain));
  // A merge saddle of multiplicity 2 (three arcs come together).
  const ReebGraph multi = graph_from_arcs(5, {{0, 1}, {1, 2}, {1, 3}, {2, 3}, {2, 3}, {3, 4}});
  require_valid_pairs(multi, pair_saddles(multi));
}

TEST_CASE("pairings of generated surfaces agree with the matrix reduction", "[pairing]") {
  for (int genus : {1, 2, 3, 5, 8, 13, 32}) {
    INFO("genus " << genus);
    Mesh mesh = make_genus_surface(genus, 300 * (genus + 1));
    mesh.build_corner_table();
    for (const Eigen::Vector3d& up :
         std::vector<Eigen::Vector3d>{Eigen::Vector3d::UnitY(), Eigen::Vector3d(1, 0.3, 0.2).normalized(),
                                      Eigen::Vector3d(-0.4, 1, 0.5).normalized()}) {
      const ReebGraph g = build_reeb_graph(mesh, height_ranks(mesh, up));
      require_valid_pairs(g, pair_saddles(g));
    }
  }
}
