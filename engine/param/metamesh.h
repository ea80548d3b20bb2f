#pragma once
/// Metamesh (seed s.5, "Metamesh"): one connectivity that carries both inputs. It starts as the
/// source mesh (reduced to genus 0, cut by the silhouette, aligned with the target along the patch
/// sides); the target's cut loops are inserted as edge chains (walking each loop edge through the
/// domain triangulation and splitting what it crosses); then it is refined with the target's own
/// points until the target is resolved.
///
/// Refinement (a selective overlay of the target onto the source, in the patch domains). The unit
/// of work is a cell: one input face of the source, i.e. the faces of the prepared source mesh
/// inside one face of the mesh the user gave (coplanar: the loops, silhouette and side alignment
/// only split it). Every point of a cell lies in that face's plane, so any triangulation of a cell
/// without a fold, in the domain and at t = 0, keeps t = 0 exactly the source, with the source's
/// vertices and edges; inside a cell the refinement is free. Against the target, the metamesh at
/// t = 1 is piecewise linear with vertices on the target, and the target is piecewise linear too:
/// the two are farthest apart at the target's vertices and where the target's edges cross the
/// metamesh's, so these are what is checked, by their distance at t = 1 (to the face or edge over
/// them: the map may slide along the surface; what shows is how far each surface is from the other).
///  - Source edges (cell boundaries, shared by two cells): each is walked through the target's
///    domain triangulation; the crossings with target edges are its target polyline at t = 1, and
///    the crossings the chord needs to stay within the tolerance of it go in (Douglas-Peucker),
///    kept apart by a fraction of the local span. A source seam's two copies get the same points.
///  - Inside a cell: the target vertices farther than the tolerance from it go in, worst first; an
///    inner edge whose crossing with a target edge is too far takes a target vertex beside that
///    edge, else the crossing itself (once per target edge). Faces folded at t = 1 against the
///    target's normals, or slivers at either end, take their worst target vertex whatever its
///    error. After every insertion, flips: first Delaunay in the domain (a cell that is a thin strip
///    in the domain gets edges across, not fans along), then by quality (the smallest angle at
///    both ends, below it any crossing beyond the tolerance, below that any fold), never making a
///    sliver at t = 0 worse. A target vertex nearly on a vertex or on an edge that stays is left
///    out when the tolerance does not need it (it would only make a sliver).
/// Cells are independent and run in parallel; the result does not depend on the thread count.
/// A pass refines every cell; a later one only the cells left beyond the tolerance or holding a
/// face folded at t = 1 (a single face without candidates too). From the second pass on, a source
/// edge beside a folded face that the tolerance leaves alone gets the one crossing with a target
/// edge that leaves the fewest of the faces it makes folded (spaced from its ends, no face under
/// 2 degrees at either end), when that is fewer. At most three passes. The work is bounded: every
/// inserted point is a target vertex, a crossing of a source edge with a target edge, or one crossing per
/// target edge and cell.
///
/// Why not the seed's refinement (edge bisection where the error is large, up to 48 passes): on a
/// distorted map it chases the stretch with slivers (spot -> cow: 10.7 x the vertices, 38% slivers
/// at t = 1, 10% of the end frame folded, 1.25% / 1.55% of the diagonal uncovered); the points here
/// are the target's own and the crossings of its edges, so the end frame follows the target's
/// faces (spot -> cow: 2.4 x, 0.66% folded, 3.8% slivers at t = 1, coverage 0.25% / 0.31%), and
/// where the map is good the metamesh stays near the larger input's size (kitten-750v -> bunny-3k:
/// 1.04 x, 0.10% folded, 0.9% / 0.8% slivers; bunny-30k -> kitten-750v: 1.07 x, 0.03%, 0.1%).
/// Tried and left: moving target vertices near a source edge onto it (the vertex union's snap):
/// two moved vertices can swap their order along the edge at t = 1 and fold the faces between
/// (kitten-750v -> its twice Loop-subdivided copy: 0.79% folded with it, 0.02% without); and
/// inserting every target vertex (the full union) exceeds twice the larger input on pairs of
/// similar size (spot -> cow).
///
/// Every metamesh vertex is located in both inputs' patch domains (the same domain on both meshes,
/// bijective patch embeddings), which gives its face and barycentric coordinates on each input.
/// Points on a patch side are located by their side parameter, so both patches along a side agree.
/// How far the result lies from the inputs: metamesh_quality.h.
#include <vector>

#include <Eigen/Core>

#include "base_partition.h"
#include "mesh.h"
#include "parameterized_mesh.h"

namespace genusmap {

struct MetameshOptions {
  /// Refinement passes at most (0: the source connectivity with the target's loops, unrefined).
  /// The first pass does nearly all the work; at most three are run, whatever this says.
  int max_passes = 48;
  double tolerance = 0.0025;  ///< of the target's bounding-box diagonal
};

struct Metamesh {
  Mesh mesh;                   ///< connectivity and positions at t = 0 (on the source)
  Index source_vertices = 0;   ///< vertices 0 .. source_vertices - 1 are the source's, same positions
  std::vector<double> target;  ///< 3 per vertex: positions at t = 1 (on the target)
  /// Per vertex: its point on each input. A target vertex the refinement inserted is at that vertex
  /// on the target; its point at t = 0 lies in the source face its domain point lies in.
  std::vector<SurfacePoint> on_source, on_target;
  BasePartition partition;          ///< the layout on the metamesh
  std::vector<Index> vertex_patch;  ///< per vertex: home patch of its domain point
  std::vector<Eigen::Vector2d> vertex_uv;
  std::vector<char> source_scaffold_face;  ///< per face: inside a source scaffold patch
  std::vector<char> target_scaffold_face;  ///< per face: inside a target scaffold patch (the target's cut
                                           ///< loops are edge chains of the metamesh, so every face is
                                           ///< wholly inside or outside)
  /// Seams. An edge between a scaffold face and a surface face of the same input is a seam: a piece of
  /// one of that input's cut loops. Each cut loop has two copies, and the metamesh keeps the same
  /// points on both: source_twin[v] is the vertex at the same point of the other copy of v's source
  /// loop (same position at t = 0, bit for bit), target_twin[v] likewise for the target loops at
  /// t = 1; kInvalid off the seams. Welding by position at t = 0 (t = 1) closes the source's
  /// (target's) tunnels again.
  std::vector<Index> source_twin, target_twin;
  int refinement_passes = 0;  ///< passes that changed something
  double max_error = 0;       ///< largest distance at t = 1 between the metamesh and the target at
                              ///< the checked points (target vertices, crossings of target edges
                              ///< with metamesh edges) after the last pass, of the target's diagonal
  bool converged = false;     ///< no checked point above the tolerance
};

/// Domain point of metamesh vertex v in patch `patch` (one of the patches around it: a vertex on a
/// side or at a corner has a point in each).
Eigen::Vector2d metamesh_uv(const Metamesh& metamesh, Index v, Index patch);

/// The domain point, in `patch`, of the point at parameter `param` along side `side` of the
/// source's layout: on the straight chord between the side's two vertices around it, where the
/// source's domain triangulation has the edge holding that point (side parameters are linear along
/// each side edge, as its 3-D points are), not on the boundary circle, which only the side's own
/// vertices lie on. Where a metamesh vertex made by splitting a side edge is placed.
/// \pre `side` bounds `patch`; 0 <= param <= 1.
Eigen::Vector2d side_chord_uv(const ParameterizedMesh& source, Index side, double param, Index patch);

/// \pre both inputs share one layout (layout_mismatch empty) and aligned sides.
Metamesh build_metamesh(const ParameterizedMesh& source, const ParameterizedMesh& target,
                        const MetameshOptions& options);

}  // namespace genusmap
