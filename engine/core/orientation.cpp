#include "orientation.h"

#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "errors.h"

namespace genusmap {

namespace {

// Relative tolerance of the rotation checks, as promised in orientation.h.
constexpr double kRotationTolerance = 1e-6;

std::string vector_text(const Eigen::Vector3d& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) + ")";
}

// The unit vector along v; scaling by the largest component first keeps tiny and huge finite
// vectors from underflowing or overflowing the norm.
Eigen::Vector3d checked_direction(const Eigen::Vector3d& v, const char* name) {
  if (!v.allFinite())
    throw InvalidInput(std::string(name) + " direction " + vector_text(v) + " is not finite");
  const double scale = v.cwiseAbs().maxCoeff();
  if (scale == 0) throw InvalidInput(std::string(name) + " direction is the zero vector");
  return (v / scale).normalized();
}

}  // namespace

Orientation Orientation::from_up_view(const Eigen::Vector3d& up, const Eigen::Vector3d& view) {
  const Eigen::Vector3d v = checked_direction(view, "view");
  const Eigen::Vector3d u = checked_direction(up, "up");
  const Eigen::Vector3d up_across = u - u.dot(v) * v;
  if (up_across.norm() <= kRotationTolerance)
    throw InvalidInput("up direction " + vector_text(up) + " is parallel to the view direction " +
                       vector_text(view));
  const Eigen::Vector3d screen_y = up_across.normalized();
  const Eigen::Vector3d depth = -v;  // toward the viewer
  Orientation o;
  o.rotation.row(0) = screen_y.cross(depth);
  o.rotation.row(1) = screen_y;
  o.rotation.row(2) = depth;
  return o;
}

Orientation Orientation::from_rotation(const Eigen::Matrix3d& rotation) {
  if (!rotation.allFinite()) throw InvalidInput("the rotation matrix has a non-finite entry");
  const double orthogonality =
      (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > kRotationTolerance)
    throw InvalidInput("the rotation matrix's rows are not orthonormal (R R^T differs from I by " +
                       std::to_string(orthogonality) + ")");
  const double det = rotation.determinant();
  if (std::abs(det - 1) > kRotationTolerance)
    throw InvalidInput("the rotation matrix has determinant " + std::to_string(det) +
                       ", not +1 (a reflection is not an orientation)");
  Orientation o;
  o.rotation = rotation;
  return o;
}

ScreenCoordinates screen_coordinates(const Mesh& mesh, const Orientation& orientation) {
  const Index n = mesh.num_vertices();
  ScreenCoordinates s;
  s.x.resize(n);
  s.y.resize(n);
  s.depth.resize(n);
  const Eigen::Matrix3d& r = orientation.rotation;
  const auto px = mesh.x(), py = mesh.y(), pz = mesh.z();
  tbb::parallel_for(tbb::blocked_range<Index>(0, n, 4096), [&](const tbb::blocked_range<Index>& range) {
    for (Index v = range.begin(); v != range.end(); ++v) {
      const double x = px[v], y = py[v], z = pz[v];
      s.x[v] = r(0, 0) * x + r(0, 1) * y + r(0, 2) * z;
      s.y[v] = r(1, 0) * x + r(1, 1) * y + r(1, 2) * z;
      s.depth[v] = r(2, 0) * x + r(2, 1) * y + r(2, 2) * z;
    }
  });
  return s;
}

}  // namespace genusmap
