#include "metamesh_quality.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

#include <Eigen/Geometry>

#include "geometry.h"
#include "patch_embedding.h"
#include "spatial_index.h"

namespace genusmap {

namespace {

Mesh with_positions(const Mesh& mesh, std::span<const double> positions) {
  Mesh out = mesh;
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    out.set_position(v, {positions[3 * std::size_t(v)], positions[3 * std::size_t(v) + 1],
                         positions[3 * std::size_t(v) + 2]});
  return out;
}

std::vector<Index> faces_where(Index count, auto&& keep) {
  std::vector<Index> faces;
  for (Index f = 0; f < count; ++f)
    if (keep(f)) faces.push_back(f);
  return faces;
}

}  // namespace

MetameshQuality measure_metamesh(const Metamesh& metamesh, const ParameterizedMesh& source,
                                 const ParameterizedMesh& target) {
  MetameshQuality q;
  const Mesh& meta0 = metamesh.mesh;
  const Mesh meta1 = with_positions(meta0, metamesh.target);
  const Mesh& sm = source.mesh();
  const Mesh& tm = target.mesh();
  const auto source_surface =
      faces_where(sm.num_faces(), [&](Index f) { return !source.reduction.scaffold_face[f]; });
  const auto target_surface =
      faces_where(tm.num_faces(), [&](Index f) { return !target.reduction.scaffold_face[f]; });
  const auto meta_source_surface =
      faces_where(meta0.num_faces(), [&](Index f) { return !metamesh.source_scaffold_face[f]; });
  auto off_target_scaffold = [&](Index f) { return !metamesh.target_scaffold_face[f]; };
  const auto meta_target_surface = faces_where(meta0.num_faces(), off_target_scaffold);

  const double source_diagonal = bounding_box_diagonal(sm), target_diagonal = bounding_box_diagonal(tm);
  {
    const TriangleTree3 source_tree(sm, source_surface), meta_tree(meta0, meta_source_surface);
    q.source_distance = std::max(max_distance(surface_samples(meta0, meta_source_surface), source_tree),
                                 max_distance(surface_samples(sm, source_surface), meta_tree)) /
                        source_diagonal;
  }
  {
    const TriangleTree3 target_tree(tm, target_surface), meta_tree(meta1);
    q.target_to_metamesh = max_distance(surface_samples(tm, target_surface), meta_tree) / target_diagonal;
    q.metamesh_to_target =
        max_distance(surface_samples(meta1, meta_target_surface), target_tree) / target_diagonal;
  }

  // Symmetric Dirichlet energy per patch, on faces off both scaffolds, target scaled to the
  // source's area so that the energy measures shape, not size.
  auto area = [](const Mesh& mesh, Index f) {
    const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                          c = mesh.position(mesh.vertex(3 * f + 2));
    return 0.5 * (b - a).cross(c - a).norm();
  };
  std::vector<Index> measured;
  double area0 = 0, area1 = 0;
  for (Index f : meta_target_surface)
    if (!metamesh.source_scaffold_face[f]) {
      measured.push_back(f);
      area0 += area(meta0, f);
      area1 += area(meta1, f);
    }
  const double scale = area1 > 0 ? std::sqrt(area0 / area1) : 1.0;
  q.patches.resize(metamesh.partition.patches.size());
  std::vector<double> weight(q.patches.size(), 0);
  // A face whose area is below 1e-10 of its longest edge squared (a needle, angle ~1e-10 rad) has an
  // energy that only says it collapsed; it is counted apart so the mean stays readable.
  auto collapsed = [](const std::array<Eigen::Vector3d, 3>& p) {
    const double l2 =
        std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm(), (p[0] - p[2]).squaredNorm()});
    return (p[1] - p[0]).cross(p[2] - p[0]).norm() <= 1e-10 * l2;
  };
  for (Index f : measured) {
    auto& patch = q.patches[metamesh.partition.face_patch[f]];
    std::array<Eigen::Vector3d, 3> p0, p1;
    for (int k = 0; k < 3; ++k) {
      p0[k] = meta0.position(meta0.vertex(3 * f + k));
      p1[k] = scale * meta1.position(meta0.vertex(3 * f + k));
    }
    const double e = symmetric_dirichlet(p0[0], p0[1], p0[2], p1[0], p1[1], p1[2]);
    if (!std::isfinite(e) || collapsed(p0) || collapsed(p1)) {
      ++patch.degenerate;
      continue;
    }
    const double w = area(meta0, f);
    patch.dirichlet_mean += w * e;
    weight[metamesh.partition.face_patch[f]] += w;
    patch.dirichlet_max = std::max(patch.dirichlet_max, e);
  }
  for (std::size_t p = 0; p < q.patches.size(); ++p)
    if (weight[p] > 0) q.patches[p].dirichlet_mean /= weight[p];
  return q;
}

}  // namespace genusmap
