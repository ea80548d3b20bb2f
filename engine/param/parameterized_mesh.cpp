#include "parameterized_mesh.h"

#include "domain_view.h"

namespace genusmap {

Eigen::Vector3d surface_position(const Mesh& mesh, const SurfacePoint& point) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) p += point.bary[k] * mesh.position(mesh.vertex(3 * point.face + k));
  return p;
}

void build_locators(ParameterizedMesh& m) {
  m.locators.clear();
  m.locators.reserve(m.embedding.patches.size());
  for (const auto& patch : m.embedding.patches) m.locators.emplace_back(patch.corner_uv);
}

DomainPoint domain_point(const ParameterizedMesh& m, Index v) { return detail::view_of(m).vertex_domain(v); }
DomainPoint domain_point(const ParameterizedMesh& m, const SurfacePoint& p) {
  return detail::view_of(m).surface_domain(p);
}
SurfacePoint locate(const ParameterizedMesh& m, const DomainPoint& d) { return detail::view_of(m).locate(d); }

}  // namespace genusmap
