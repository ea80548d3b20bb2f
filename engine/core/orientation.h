#pragma once
/// Screen orientation of a mesh (seed s.5, "Genus Reduction": the user's coarse alignment of the two
/// inputs). It gives every vertex screen x, screen y (height) and depth toward the viewer.
#include <vector>

#include "mesh.h"

namespace genusmap {

struct Orientation {
  /// Rows: screen x (right), screen y (up), depth (toward the viewer). Orthonormal, det +1.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();

  /// Default: up +Y, view along -Z (screen x = +X).
  static Orientation standard() { return {}; }
  /// up need not be orthogonal to view: its component along view is removed.
  /// \throw InvalidInput when a vector is zero, not finite, or up is parallel to view.
  static Orientation from_up_view(const Eigen::Vector3d& up, const Eigen::Vector3d& view);
  /// \throw InvalidInput unless the matrix is a rotation (orthonormal rows, det +1, tolerance 1e-6).
  static Orientation from_rotation(const Eigen::Matrix3d& rotation);
};

/// Per vertex screen coordinates: x (right), y (height), depth (toward the viewer). #V each.
struct ScreenCoordinates {
  std::vector<double> x, y, depth;
};

ScreenCoordinates screen_coordinates(const Mesh& mesh, const Orientation& orientation);

}  // namespace genusmap
