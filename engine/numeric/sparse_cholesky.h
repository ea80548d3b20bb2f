#pragma once
/// Sparse Cholesky factorisation of small and medium symmetric positive-definite systems whose
/// graph is planar (a patch's Tutte system): multifrontal, in a nested-dissection order.
///
/// Eigen's SimplicialLDLT takes about 90 ms to factorise one 20k-vertex patch (its up-looking
/// algorithm works entry by entry); the multifrontal method does the same elimination in dense
/// blocks (Eigen's dense LLT, triangular solves and rank updates) in about a fifth of that. The
/// ordering is nested dissection by breadth-first level structures (George 1973): on a planar graph
/// the middle level of a BFS from a pseudo-peripheral vertex is a short separator, about the square
/// root of the part's size on a well-shaped mesh. Its separator tree is the assembly tree.
/// Everything is sequential and deterministic: callers run one factorisation per task.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "csr.h"
#include "mesh.h"

namespace genusmap::numeric {

/// An elimination order and its assembly tree.
struct DissectionTree {
  std::vector<Index> order;  ///< order[k]: the vertex eliminated k-th
  struct Node {
    int begin = 0, end = 0;  ///< the positions the node eliminates (its separator or leaf part)
    int parent = -1;
  };
  std::vector<Node> nodes;  ///< in postorder: children before their parent
};

/// Nested dissection of a graph given as CSR without self loops (start: #vertices + 1 offsets
/// into neighbour). Parts of at most 32 vertices are not split: one dense front each, numbered in
/// BFS order (a band); a disconnected part is split into its components at once.
DissectionTree nested_dissection(std::span<const int> start, std::span<const int> neighbour);

/// A = L L^T by fronts along the dissection tree. Node N eliminates its positions S (contiguous)
/// from the front S + B, B the later positions coupled to N's subtree; its children's Schur
/// complements are added into the front (extend-add) before the dense partial factorisation.
class MultifrontalCholesky {
public:
  /// False when a front is not positive definite. Reads the entries on and right of the diagonal.
  /// \pre `a` symmetric, numbered in `tree`'s order (row k is vertex tree.order[k] of the graph
  /// the tree dissects); `tree` outlives this object.
  bool factorize(const SparseRows& a, const DissectionTree& tree);

  /// x = A^-1 b for both columns, in place. \pre factorize() returned true.
  void solve(Eigen::MatrixX2d& x) const;

private:
  const DissectionTree* tree_ = nullptr;
  std::vector<std::vector<int>> coupled_;  // B of each node, ascending
  std::vector<Eigen::MatrixXd> panel_;     // (s + b) x s: L's columns of the node
};

}  // namespace genusmap::numeric
