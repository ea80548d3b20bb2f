#pragma once
/// The cotangent weight of a corner, one formula for every Laplacian genusmap assembles
/// (laplacian.h: the fair Morse function, the Tutte embeddings, the benchmarks' systems). What a
/// degenerate triangle gives is the caller's choice, named by `DegenerateCorner`.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "mesh.h"

namespace genusmap::numeric {

enum class DegenerateCorner {
  /// The sine is floored at kCotangentSineFloor |e1| |e2|: a needle corner gets a large finite
  /// cotangent of its cosine's sign (the Morse function then clamps the edge weight).
  kFloorSine,
  /// A corner of a triangle with no area (or a non-finite cotangent) gives 0, so the caller's own
  /// floor decides its edges' weights (the embeddings' patch-relative floor).
  kZero,
};

/// Relative floor of the sine under DegenerateCorner::kFloorSine.
inline constexpr double kCotangentSineFloor = 1e-10;

/// cot of the angle at corner c of `mesh`: (e1 . e2) / |e1 x e2| with e1, e2 the edges from the
/// corner's vertex to the next and previous vertices of its face.
inline double corner_cotangent(const Mesh& mesh, Index c, DegenerateCorner degenerate) {
  const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
  const Eigen::Vector3d e1 = mesh.position(mesh.vertex(Mesh::next(c))) - p;
  const Eigen::Vector3d e2 = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
  const double sine = e1.cross(e2).norm();  // |e1| |e2| sin
  if (degenerate == DegenerateCorner::kFloorSine) {
    const double floor =
        std::max(kCotangentSineFloor * e1.norm() * e2.norm(), std::numeric_limits<double>::min());
    return e1.dot(e2) / std::max(sine, floor);
  }
  if (!(sine > 0)) return 0;
  const double cot = e1.dot(e2) / sine;
  return std::isfinite(cot) ? cot : 0;
}

/// cot of the angle at `apex` of the planar triangle (apex, a, b), of either orientation:
/// (u . v) / |u x v| with u, v the edges to a and b. No degenerate policy: for layouts built
/// without degenerate triangles (a scaffold disk's rings).
inline double planar_cotangent(const Eigen::Vector2d& apex, const Eigen::Vector2d& a,
                               const Eigen::Vector2d& b) {
  const Eigen::Vector2d u = a - apex, v = b - apex;
  return u.dot(v) / std::abs(u.x() * v.y() - u.y() * v.x());
}

/// tan of half the angle at corner c (>= 0; the mean-value weight): sin / (1 + cos) for acute
/// angles, (1 - cos) / sin for obtuse ones, so that neither form cancels; 0 where not finite.
inline double corner_half_tangent(const Mesh& mesh, Index c) {
  const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
  const Eigen::Vector3d u = mesh.position(mesh.vertex(Mesh::next(c))) - p;
  const Eigen::Vector3d v = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
  const double sine = u.cross(v).norm(), lengths = u.norm() * v.norm(), cosine = u.dot(v);
  const double t = cosine >= 0 ? sine / (lengths + cosine) : (lengths - cosine) / sine;
  return std::isfinite(t) ? t : 0;
}

}  // namespace genusmap::numeric
