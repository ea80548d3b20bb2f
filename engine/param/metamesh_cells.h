#pragma once
/// One cell of the metamesh refinement (metamesh.h): the part of the metamesh inside one source
/// face, triangulated anew in the patch domain. Every point of a cell lies in the source face's
/// plane at t = 0, so any triangulation of the cell without a fold in the domain keeps t = 0
/// exactly the source. The cell's boundary (pieces of source edges) is kept; points can be added on
/// it (the same ones in both cells along an edge, chosen by the caller). Inside, the cell is
/// refined until the target lies within the tolerance of it at t = 1 wherever the target's
/// piecewise-linear surface can be farthest from it: at the target vertices inside (candidates,
/// inserted when needed) and where the cell's inner edges cross target edges (checked with the
/// caller's `worst_crossing`; the crossed edge's nearer end goes in, else its other end or the
/// third corner of a target face beside it, or the crossing itself when none is a candidate). Edge flips keep
/// the cell from folding at t = 1, away from crossings that miss the target, and raise the smallest angle at
/// both ends.
///
/// Local to the metamesh builder (namespace detail); pure geometry, one cell at a time, so cells
/// can be triangulated in parallel with results that do not depend on the thread count.
#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "mesh.h"
#include "parameterized_mesh.h"

namespace genusmap::detail {

/// A point of a cell: its domain point, positions at both ends, the target's unit normal at its
/// t = 1 position (for the fold test) and where it lies on the target.
struct CellPoint {
  Eigen::Vector2d uv{0, 0};
  Eigen::Vector3d p0{0, 0, 0}, p1{0, 0, 0}, n1{0, 0, 0};
  SurfacePoint on_target;  ///< a target face holding it (a start for walks in the target's domain)
  /// On a seam (a cut loop of either input): no flip joins two such points by an edge off the
  /// seams (the morph's zero sets run along the seams; a face with three seam points would fold
  /// into nothing).
  bool seam = false;
};

/// Where a cell's segment between two points crosses the target's edges farthest from its chord
/// at t = 1: `error` that distance (0 when it crosses none), `s` its parameter on the segment, the
/// target edge crossed there and the crossing point on the target.
struct CellCrossing {
  double error = 0, s = 0;
  Index u = kInvalid, w = kInvalid;    ///< the crossed target edge's ends
  Index z0 = kInvalid, z1 = kInvalid;  ///< the third corners of the target faces on either side
  double lambda = 0;                   ///< the crossing's parameter from u to w
  SurfacePoint on_target;              ///< the crossing on the target
  Eigen::Vector3d p1{0, 0, 0}, n1{0, 0, 0};
};

struct CellInput {
  /// Points 0 .. existing - 1 are the corners of `triangles`; then the boundary points (see
  /// `boundary`), then the candidates: target vertices inside the cell, inserted when needed.
  std::vector<CellPoint> points;
  std::size_t existing = 0, boundary_points = 0;
  /// The unit normal of the cell's plane at t = 0. The cell's faces are valid in the domain and at
  /// t = 0, and stay so (the two are the same up to a piecewise-linear map, not one affine map,
  /// when the cell holds several faces of the prepared source mesh).
  Eigen::Vector3d normal0{0, 0, 1};
  /// The cell's faces as they are, counter-clockwise in the domain, over points 0 .. existing - 1.
  std::vector<std::array<Index, 3>> triangles;
  /// Per triangle: inside the target's scaffold (never shown at t = 1: only its t = 0 shape counts).
  std::vector<char> scaffold;
  /// Per triangle and edge (edge k opposite corner k): an edge that must stay (a target seam
  /// inside the cell). Edges on the cell's boundary stay anyway.
  std::vector<std::array<char, 3>> fixed;
  /// Per boundary point (in point order): the boundary edge from point `from` to point `to`
  /// (existing points, in the cell's counter-clockwise order) it lies on. Points on one edge are
  /// given in order from `from`.
  struct OnEdge {
    Index from = 0, to = 0;
  };
  std::vector<OnEdge> boundary;
  /// Per candidate: the triangle of `triangles` holding it (any one when it is on an edge), and
  /// the target's shortest edge at it, in the domain and at t = 1 (its local resolution).
  std::vector<Index> candidate_triangle;
  std::vector<double> candidate_spacing0, candidate_spacing1;
  std::vector<Index> candidate_target;  ///< per candidate: its target vertex
  /// Per candidate: a vertex inside the target's scaffold (only inserted into a scaffold face that
  /// is a sliver at t = 0).
  std::vector<char> candidate_scaffold;
};

struct CellOptions {
  double tolerance = 0;  ///< target points farther than this from the cell at t = 1 are inserted
  /// A point is not inserted when it is this close to a vertex of its triangle or to an edge that
  /// must stay, relative to the target's own spacing there (in the domain or at t = 1): it would
  /// only make a sliver, and the cell is within that much of it already.
  double drop_radius = 0.2;
  /// The worst crossing of the segment between two cell points with the target's edges (see
  /// CellCrossing); none when empty. Called concurrently from several cells.
  std::function<CellCrossing(const CellPoint&, const CellPoint&)> worst_crossing;
  /// Split an inner edge at its worst crossing when no candidate can fix it.
  bool insert_crossings = false;
};

struct CellOutput {
  std::vector<std::array<Index, 3>> triangles;  ///< over the cell's points
  std::vector<char> scaffold;                   ///< per triangle
  std::vector<Index> inserted;                  ///< candidates inserted, ascending point index
  /// Their points at t = 0, in the triangle each went into (in the cell's plane; not always the
  /// candidate's given p0: see CellInput::normal0).
  std::vector<Eigen::Vector3d> inserted_p0;
  /// Crossing points inserted on inner edges (where no candidate could go): point index
  /// points.size() + i, in that order, with their points on the target.
  std::vector<CellPoint> crossing_points;
  std::vector<SurfacePoint> crossing_targets;
  double max_error = 0;    ///< largest distance at t = 1 left at a target point checked
  std::size_t flips = 0;   ///< edge flips made
  std::size_t folded = 0;  ///< triangles whose t = 1 normal opposes the target's at the end
  bool changed = false;    ///< triangles differ from the input
};

CellOutput triangulate_cell(const CellInput& cell, const CellOptions& options);

/// Smallest angle of a 3-D triangle (radians); 0 for a degenerate one.
double min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Sine of the smallest angle (twice the area over the two longer edges): monotone in the angle,
/// which is at most 60 degrees, and cheaper to compute.
double sin_min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Distance from p to the triangle abc in 3-D.
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c);

/// Distance from p to the segment ab.
template <class Vector>
double point_segment_distance(const Vector& p, const Vector& a, const Vector& b) {
  const Vector d = b - a;
  const double l2 = d.squaredNorm();
  double t = l2 > 0 ? (p - a).dot(d) / l2 : 0.0;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  return (p - (a + t * d)).norm();
}

}  // namespace genusmap::detail
