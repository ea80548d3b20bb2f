#pragma once
/// Constrained silhouette (seed s.5, "Constrained Silhouette"): a simple closed edge path through
/// the four screen-extremal original vertices x_min, y_max, x_max, y_min that follows the Jacobi set
/// of the screen coordinates (the silhouette for the view) where it can and never crosses a Jacobi
/// loop. On a genus-0 reduced mesh it cuts the surface into two disks, front and back. Among the
/// paths near the Jacobi set it takes the one along the outline of the view, within its own screen
/// sector between its two corners: the shortest one cuts across the body through inner contours
/// and makes a front patch that is a strip a few faces wide (see trace_constrained_silhouette).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "errors.h"
#include "genus_reduction.h"
#include "mesh.h"
#include "orientation.h"

namespace genusmap {

/// The Jacobi set of screen x and y (Edelsbrunner-Harer): per corner c (the edge opposite c,
/// vertex(next(c)) -> vertex(prev(c))), 1 when the vertices opposite that edge in its two faces lie
/// on the same side of the projected edge, i.e. the edge is on the silhouette. Both corners of an
/// edge carry the same flag. Every vertex has an even number of Jacobi edges. \pre corner table
/// built, closed.
std::vector<char> jacobi_set_corners(const Mesh& mesh, const ScreenCoordinates& screen);

/// Corner labels in screen order around the silhouette.
enum ScreenCorner : int { kXMin = 0, kYMax = 1, kXMax = 2, kYMin = 3 };

struct ConstrainedSilhouette {
  /// Mesh vertices x_min, y_max, x_max, y_min (indexed by ScreenCorner): extremal among original
  /// vertices (scaffold_vertex 0 and original_vertex set) that lie on no cut loop (no patch
  /// boundary); four distinct vertices (ties by the lower index; when one vertex is extremal twice,
  /// the next best vertex is taken for the later label, in the order x_min, y_max, x_max, y_min).
  std::array<Index, 4> corners{kInvalid, kInvalid, kInvalid, kInvalid};
  /// paths[k]: corners[k] -> ... -> corners[(k + 1) % 4], an edge path of the refined mesh. The four
  /// together form one simple closed loop; it shares no vertex with any cut loop or scaffold patch.
  std::array<std::vector<Index>, 4> paths;
  /// true when paths[k] was found among faces near the Jacobi set (crossing only edges of E_J \ E_T,
  /// E_J: the Jacobi edges and every edge sharing a vertex with one; a vertex made by refining an
  /// E_J edge counts as on it); false when it had to fall back to crossing any edge but a cut-loop
  /// edge (E_T: edges with exactly one scaffold face). Neither phase crosses an earlier path.
  std::array<bool, 4> restricted{};
  /// Silhouette landmarks: vertices the silhouette is made to pass through, in the order given.
  /// waypoint_segment[i] is the path holding waypoints[i]; segment_waypoints[k] lists the waypoints
  /// of path k (indices into `waypoints`) in the order the path meets them.
  std::vector<Index> waypoints;
  std::vector<int> waypoint_segment;
  std::array<std::vector<std::size_t>, 4> segment_waypoints;
  std::size_t jacobi_edges = 0;     ///< edges in the Jacobi set of the (unrefined) input
  std::vector<char> front_face;     ///< #F of the refined mesh: 1 for faces of the front disk
  double front_projected_area = 0;  ///< total screen-projected signed area of the front faces (> 0
                                    ///< when the front faces the viewer; informative)
};

/// Traces the constrained silhouette on `reduction` (a genus-0 reduced mesh) and refines it in
/// place: the four face paths are turned into edge paths by splitting the edges they cross (or the
/// face, for a one-face path), exactly as the Jacobi loops are; new vertices and faces are appended
/// and reduction.scaffold_face / scaffold_vertex / original_vertex are extended (new faces and
/// vertices are not scaffold; original_vertex is kInvalid for them). Paths avoid scaffold faces and
/// never cross a cut-loop edge, so the scaffold patches' face ranges and boundaries stay valid.
/// The front disk is the one on the right of the paths' direction: x_min -> y_max -> x_max -> y_min
/// runs clockwise on screen around the faces that face the viewer, so on any ordinary mesh the
/// front faces the viewer, and the layout is the same on every mesh by construction.
///
/// Path costs: each step of a path's dual Dijkstra costs its centroid distance times
/// 1 + 24 (1 - o)^2 + 48 min(1, e / (pi / 8)), o the crossed edge's outerness (its screen distance
/// from the centre of the screen bounding box over the outline's in that direction, 1 on the
/// outline) and e how far outside the clockwise screen sector from the piece's start to its end
/// (angles about that centre) the edge lies. Patches that are strips make the embedding stretch by
/// their aspect ratio: spot seen from the front (its horns x_min and x_max, an ear y_max, a hoof
/// y_min) had a front of 1138 of 6928 faces and a composite distortion of 8e3 against a torus.
///
/// Waypoints (silhouette landmarks): vertices the silhouette must pass through. Each goes into the
/// path between the corners around it on screen (clockwise angle about the corners' centroid,
/// from x_min) and a path meets its waypoints in that angular order; a path then runs corner ->
/// waypoint -> ... -> corner, each piece traced as a path is. Waypoints are never chosen as
/// corners.
/// \throw TopologyError when the reduced mesh is not genus 0, has fewer than four admissible
/// vertices, or a path cannot be found. \throw WaypointError ("silhouette landmark i: ...") for a
/// waypoint out of range, on a cut loop or scaffold, or given twice.
ConstrainedSilhouette trace_constrained_silhouette(GenusReduction& reduction, const Orientation& orientation,
                                                   std::span<const Index> waypoints = {});

/// A silhouette waypoint that cannot be used.
class WaypointError : public InvalidInput {
public:
  using InvalidInput::InvalidInput;
};

}  // namespace genusmap
