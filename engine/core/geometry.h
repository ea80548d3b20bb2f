#pragma once
/// Small geometric quantities of a mesh shared by stages and writers.
#include <vector>

#include <Eigen/Core>

#include "mesh.h"

namespace genusmap {

/// Area-weighted unit vertex normals, 3 per vertex; (0, 0, 1) where a vertex has no area around it.
std::vector<double> vertex_normals(const Mesh& mesh);

/// Length of the diagonal of the axis-aligned bounding box of all vertices (0 for an empty mesh).
double bounding_box_diagonal(const Mesh& mesh);

/// Area, area-weighted centroid and covariance of a surface (exact triangle integrals, faces in
/// order); centroid and covariance are 0 for a surface without area.
struct SurfaceMoments {
  double area = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};
SurfaceMoments surface_moments(const Mesh& mesh);

}  // namespace genusmap
