#pragma once
/// Pairing of the Reeb graph's loops by extended persistence (seed s.3, Figure 2): every merge
/// saddle (down-fork) a is paired with the split saddle (up-fork) that is the highest lowest point
/// among the cycles whose highest point is a (Agarwal, Edelsbrunner, Harer, Wang 2006), i.e. the
/// bottleneck of the best path below a between a's two lower neighbours. Unlike walking up both
/// branches from a split saddle, this stays correct for interleaved tunnels. Multi-saddles are
/// nodes of higher degree and take part in several pairs.
#include <array>
#include <vector>

#include "reeb_graph.h"

namespace genusmap {

struct LoopPair {
  Index split_node = kInvalid;  ///< the cycle's lowest node (parent critical point)
  Index merge_node = kInvalid;  ///< its highest node (child critical point)
  /// The two branches of the cycle, each a list of arcs from the split node up to the merge node
  /// (consecutive arcs share a node; the branches share only the two end nodes).
  std::array<std::vector<Index>, 2> branch;
};

/// One pair per independent cycle (graph.cycle_count()), ordered by merge node, then split node.
std::vector<LoopPair> pair_saddles(const ReebGraph& graph);

/// The same pairs by Z2 reduction of the graph's extended-persistence boundary matrix, without
/// branches: the test oracle for pair_saddles(). Returns (split node, merge node) sorted.
std::vector<std::pair<Index, Index>> pair_saddles_by_matrix_reduction(const ReebGraph& graph);

}  // namespace genusmap
