#pragma once
/// Base partition B (seed s.5, "Base Partitioning"): a layout of patches, each a topological disk
/// bounded by sides (edge paths between base corners). Patches, sides and corners carry the same
/// indices on both meshes of a pair; that is the correspondence the map is built on. Landmarks and
/// landmark tunnels only add corners, sides and patches.
#include <string>
#include <vector>

#include "mesh.h"
#include "silhouette.h"

namespace genusmap {

struct BaseSide {
  Index from = kInvalid, to = kInvalid;  ///< base corners at the two ends
  std::vector<Index> vertices;           ///< edge path from corner_vertex[from] to corner_vertex[to]
  /// One per entry of `vertices`: arc length along the path from its start divided by the path's
  /// length; 0 at the first vertex, 1 at the last, strictly increasing. Stored (not recomputed) so
  /// that sides aligned between two meshes get bit-identical parameters.
  std::vector<double> param;
};

struct BasePatch {
  /// Base corners in boundary order (the patch on the left, i.e. the direction of the patch's own
  /// half-edges along its boundary); side k runs from corners[k] to corners[(k + 1) % n].
  std::vector<Index> corners;
  std::vector<Index> sides;        ///< n side indices
  std::vector<char> side_forward;  ///< 1 when sides[k] is traversed from its `from` to its `to`
  std::vector<Index> faces;        ///< the patch's faces, ascending
};

struct BasePartition {
  std::vector<Index> corner_vertex;  ///< mesh vertex of each base corner
  std::vector<BaseSide> sides;
  std::vector<BasePatch> patches;
  std::vector<Index> face_patch;  ///< #F: patch of each face
  // Per vertex (#V): where a vertex sits on the layout.
  std::vector<Index> vertex_corner;  ///< base corner, or kInvalid
  std::vector<Index> vertex_side;    ///< side holding the vertex strictly inside it, or kInvalid
  std::vector<double> vertex_param;  ///< its parameter on that side (0 elsewhere)
  // Landmark tunnels (empty when there are none). A landmark loop's two copies each bound a patch of
  // their own (the loop's scaffold disk, never shown) with two corners and two sides; the sides of
  // one copy are the twins of the other's: the same vertex positions, the same parameters, so the
  // map is the same on both and the seam closes when the copies are welded.
  std::vector<Index>
      twin_side;  ///< per side: the side at the same place of the loop's other copy, or kInvalid
  std::vector<char> tunnel_patch;  ///< per patch: 1 for a landmark tunnel's disk
  bool is_tunnel_patch(Index p) const { return p < tunnel_patch.size() && tunnel_patch[p]; }
  Index twin_of_side(Index s) const { return s < twin_side.size() ? twin_side[s] : kInvalid; }
};

/// The two-patch partition of a constrained silhouette: corners 0..3 are x_min, y_max, x_max,
/// y_min, then the silhouette's waypoints (4 + i for waypoint i); the sides are the silhouette paths
/// in order (path k alone, or cut at its waypoints); patch 0 is the front disk, patch 1 the back. Each
/// patch's corner list starts at corner 0 (x_min). Side parameters by arc length on this mesh. \pre
/// silhouette traced on `mesh` (same refinement), corner table built.
BasePartition silhouette_partition(const Mesh& mesh, const ConstrainedSilhouette& silhouette);

/// Arc-length parameters of an edge path: 0 at the start, 1 at the end, strictly increasing (an
/// edge of zero length still advances by a tiny fraction).
std::vector<double> arc_length_params(const Mesh& mesh, const std::vector<Index>& path);

/// Rebuilds every patch's face list (ascending) from face_patch, and its corner and side lists by
/// chaining the sides around it from its lowest-numbered corner. Used after a patch is split.
/// \pre every patch a disk bounded by distinct corners; corner table built.
void rebuild_patch_boundaries(const Mesh& mesh, BasePartition& partition);

/// Empty when the partition is consistent with the mesh: every face in exactly one patch, every
/// patch a topological disk (connected, Euler characteristic 1) whose boundary is exactly its sides
/// in order (the patch's own half-edges: v[i] -> v[i+1] on a forward side, the reverse on a
/// backward one; a side with the same patch on both sides is a defect), sides simple and pairwise
/// disjoint except at shared corners, parameters 0 .. 1 strictly increasing, patch faces ascending,
/// per-vertex tables right; otherwise the first defect found.
std::string base_partition_defect(const Mesh& mesh, const BasePartition& partition);

/// Empty when two partitions have the same layout: same numbers of corners, sides and patches, and
/// each patch the same corner and side lists with the same directions; otherwise the difference.
std::string layout_mismatch(const BasePartition& a, const BasePartition& b);

/// Splits edge (opposite corner c, at parameter t from vertex(next(c))) keeping `partition`'s
/// per-face and per-vertex tables and side lists in sync (the new vertex joins the side when the
/// edge is a side edge, with the parameter interpolated linearly, or `param` when given).
/// Returns the new vertex. \pre corner table built.
Index split_edge_in_partition(Mesh& mesh, BasePartition& partition, Index c, double t, double param = -1);

}  // namespace genusmap
