#include "geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace genusmap {

std::vector<double> vertex_normals(const Mesh& mesh) {
  std::vector<double> normals(3 * std::size_t(mesh.num_vertices()), 0.0);
  const auto tri = mesh.triangles();
  // Sequential accumulation keeps the sum order, and so the bytes of every output, fixed.
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Index a = tri[3 * f], b = tri[3 * f + 1], c = tri[3 * f + 2];
    const Eigen::Vector3d n =
        (mesh.position(b) - mesh.position(a)).cross(mesh.position(c) - mesh.position(a));
    for (Index v : {a, b, c})
      for (int k = 0; k < 3; ++k) normals[3 * v + k] += n[k];
  }
  tbb::parallel_for(tbb::blocked_range<Index>(0, mesh.num_vertices()),
                    [&](const tbb::blocked_range<Index>& r) {
                      for (Index v = r.begin(); v != r.end(); ++v) {
                        Eigen::Map<Eigen::Vector3d> n(&normals[3 * v]);
                        const double length = n.norm();
                        if (length > 0 && std::isfinite(length))
                          n /= length;
                        else
                          n = Eigen::Vector3d::UnitZ();
                      }
                    });
  return normals;
}

double bounding_box_diagonal(const Mesh& mesh) {
  if (mesh.num_vertices() == 0) return 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    lo = lo.cwiseMin(mesh.position(v));
    hi = hi.cwiseMax(mesh.position(v));
  }
  return (hi - lo).norm();
}

SurfaceMoments surface_moments(const Mesh& mesh) {
  SurfaceMoments m;
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  const auto tri = mesh.triangles();
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.position(tri[3 * f]), b = mesh.position(tri[3 * f + 1]),
                          c = mesh.position(tri[3 * f + 2]);
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d sum = a + b + c;
    m.area += area;
    m.centroid += area / 3 * sum;
    // Integral of x x^T over the triangle: A / 12 (a a^T + b b^T + c c^T + s s^T), s = a + b + c.
    second += area / 12 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  if (m.area > 0) {
    m.centroid /= m.area;
    m.covariance = second / m.area - m.centroid * m.centroid.transpose();
  }
  return m;
}

}  // namespace genusmap
