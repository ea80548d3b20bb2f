#pragma once
/// Reeb graph of a PL function on a closed surface (seed s.3, s.5): nodes are the critical
/// vertices, arcs the components of the level sets between them, and every face knows the arcs it
/// spans (what the Jacobi loop tracing restricts its paths to).
///
/// Construction, near-linear: cut the value range at the critical values into open bands. In each
/// band the preimage is a disjoint union of cylinders; a face contributes one "piece" per band it
/// spans and pieces of faces sharing an edge in that band are united (union-find). At each critical
/// level, the level set is split into components (union-find over the edges crossing it); pieces
/// above and below a crossing edge whose component does not contain the critical vertex are the
/// same arc continuing through the level, the others end at the node. Cost: O(F + crossings).
#include <span>
#include <vector>

#include "mesh.h"

namespace genusmap {

struct ReebGraph {
  std::vector<Index> node_vertex;  ///< per node, in increasing rank: the critical mesh vertex
  std::vector<Index> node_rank;
  std::vector<Index> arc_lower;        ///< per arc: its lower node
  std::vector<Index> arc_upper;        ///< per arc: its upper node
  std::vector<Index> face_arc_offset;  ///< #F + 1, CSR into face_arcs
  std::vector<Index> face_arcs;        ///< arcs each face spans, in increasing band order

  Index num_nodes() const { return static_cast<Index>(node_vertex.size()); }
  Index num_arcs() const { return static_cast<Index>(arc_lower.size()); }
  std::span<const Index> arcs_of_face(Index f) const {
    return {face_arcs.data() + face_arc_offset[f], face_arcs.data() + face_arc_offset[f + 1]};
  }
  /// Independent cycles: arcs - nodes + 1 (the graph of a connected surface is connected).
  long long cycle_count() const { return (long long)num_arcs() - num_nodes() + 1; }
  /// Down and up degree of a node.
  Index down_degree(Index node) const;
  Index up_degree(Index node) const;
};

/// Vertices whose lower link is not one non-empty proper segment: minima, maxima, saddles of any
/// multiplicity, in increasing rank. \pre corner table built, closed manifold mesh.
std::vector<Index> critical_vertices(const Mesh& mesh, std::span<const Index> rank);

/// rank: #V, a permutation giving the Simulation-of-Simplicity order of the function.
/// \pre corner table built, closed manifold connected mesh.
ReebGraph build_reeb_graph(const Mesh& mesh, std::span<const Index> rank);

}  // namespace genusmap
