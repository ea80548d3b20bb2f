#pragma once
/// Validation and topology report of a triangle soup: what `genusmap info` prints and what every
/// pipeline command checks before it trusts a mesh. Works on any input, manifold or not; it never
/// needs (and never builds) the corner table.
#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mesh.h"

namespace genusmap {

/// A cycle of boundary edges (an open hole's rim), as validate_mesh() finds it.
struct BoundaryLoop {
  Index edges = 0;                       ///< boundary edges on it
  Index vertices = 0;                    ///< distinct vertices on it
  double length = 0;                     ///< sum of its edges' lengths
  std::array<double, 3> point{0, 0, 0};  ///< a vertex on it
  Index component = 0;                   ///< the component it bounds (TopologyReport::component_reports)
  Index face = 0;                        ///< the face of its first boundary edge (loops are numbered
                                         ///< in the order of these faces)
};

/// One edge-connected component of faces.
struct ComponentReport {
  Index vertices = 0, faces = 0;
  Index boundary_loops = 0;
  /// (2 - chi - b) / 2; set when the component is manifold, orientable and has finite coordinates
  std::optional<int> genus;
};

struct TopologyReport {
  Index vertices = 0;  ///< all vertices, referenced or not
  Index faces = 0;
  Index edges = 0;                  ///< undirected edges
  Index unreferenced_vertices = 0;  ///< vertices no face uses
  Index components = 0;             ///< edge-connected components of faces
  Index boundary_edges = 0;
  Index boundary_loops = 0;  ///< cycles of boundary edges, however the faces are wound (= loops.size())
  std::vector<BoundaryLoop> loops;  ///< numbered in the order of their first boundary edge in face order
  std::vector<ComponentReport> component_reports;  ///< in the order of their lowest vertex
  Index nonmanifold_edges = 0;                     ///< edges with more than two faces
  Index duplicate_faces = 0;       ///< faces on the same three vertices as an earlier face (either way round)
  Index nonmanifold_vertices = 0;  ///< vertices whose faces form more than one fan
  Index inconsistent_edges = 0;    ///< two-face edges whose faces disagree on orientation
  Index degenerate_faces = 0;      ///< faces that repeat a vertex or index out of range
  Index zero_area_faces = 0;
  Index nonfinite_vertices = 0;  ///< NaN or infinite coordinates
  bool orientable = true;
  long long euler_characteristic = 0;  ///< V - E + F over referenced vertices
  /// Sum of the component genera, g_i = (2 - chi_i - b_i) / 2; set only for a manifold,
  /// orientable mesh with finite coordinates.
  std::optional<int> genus;
  std::array<double, 3> bbox_min{0, 0, 0}, bbox_max{0, 0, 0};

  bool closed() const { return boundary_edges == 0; }
  bool manifold() const { return nonmanifold_edges == 0 && nonmanifold_vertices == 0; }
};

/// O(#F) report over the raw arrays; TBB-parallel where it pays.
TopologyReport validate_mesh(const Mesh& mesh);

/// The edge counts of validate_mesh() and nothing else of its report, with the same definitions
/// (faces that repeat a vertex or index one out of range left out): what a check of many frames of
/// one animated surface needs, at a fraction of the cost. triangles: 3 per face into num_vertices.
struct EdgeKinds {
  Index edges = 0;              ///< undirected edges (TopologyReport::edges)
  Index boundary_edges = 0;     ///< edges with one face
  Index nonmanifold_edges = 0;  ///< edges with more than two faces
};
EdgeKinds count_edge_kinds(std::span<const Index> triangles, Index num_vertices);

/// What a closed-surface stage demands: finite coordinates, at least one face, closed, manifold,
/// orientable, consistently oriented, one component. Returns an empty string when acceptable,
/// otherwise one sentence naming the defect ("has 16 boundary edges in 1 open boundary loop").
/// allow_holes: boundary loops are no defect (open surfaces, whose holes the pipeline closes).
std::string closed_surface_defect(const TopologyReport& report, bool allow_holes = false);

/// Flips faces so that every component is consistently oriented (breadth-first over two-face
/// edges) and, for closed components, so that the enclosed volume is positive (normals outward).
/// Returns the number of faces flipped. \pre the mesh is edge-manifold and orientable.
Index orient_consistently(Mesh& mesh);

}  // namespace genusmap
