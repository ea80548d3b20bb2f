#include "morph_refine.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include <tbb/parallel_for.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "parallel_tasks.h"

namespace genusmap::io {

namespace {

MorphPart refine_part(const MorphPart& part, const SubdivisionOptions& options) {
  MorphPart out;
  out.first = part.first;
  out.last = part.last;
  if (part.triangles.empty()) return out;
  const Subdivision s = build_subdivision(part.triangles, Index(part.base.size() / 3), options);
  // Both shapes in one pass, as 6 values per vertex.
  const std::size_t n = part.base.size() / 3;
  std::vector<double> shapes(6 * n);
  for (std::size_t v = 0; v < n; ++v)
    for (int k = 0; k < 3; ++k) {
      shapes[6 * v + k] = part.base[3 * v + k];
      shapes[6 * v + 3 + k] = part.target[3 * v + k];
    }
  const std::vector<double> refined = s.apply(shapes, 6);
  const std::size_t m = refined.size() / 6;
  out.base.resize(3 * m);
  out.target.resize(3 * m);
  for (std::size_t v = 0; v < m; ++v)
    for (int k = 0; k < 3; ++k) {
      out.base[3 * v + k] = refined[6 * v + k];
      out.target[3 * v + k] = refined[6 * v + 3 + k];
    }
  out.triangles.assign(s.triangles().begin(), s.triangles().end());
  return out;
}

/// Area-weighted unit normals at both ends for every part, summed over all the parts' vertices that
/// share both end positions exactly. A vertex without area around it gets (0, 0, 1).
void shared_normals(std::vector<MorphPart*>& parts) {
  struct Corner {
    std::array<double, 6> key;  // base xyz, target xyz
    std::uint32_t part;
    Index vertex;
  };
  std::vector<Corner> vertices;
  for (std::uint32_t p = 0; p < parts.size(); ++p)
    for (Index v = 0; v < parts[p]->base.size() / 3; ++v) {
      const double* b = &parts[p]->base[3 * std::size_t(v)];
      const double* t = &parts[p]->target[3 * std::size_t(v)];
      vertices.push_back({{b[0], b[1], b[2], t[0], t[1], t[2]}, p, v});
    }
  // Sorted by position, ties by (part, vertex): the sums run in the same order on every run.
  std::sort(vertices.begin(), vertices.end(), [](const Corner& a, const Corner& b) {
    return std::tie(a.key, a.part, a.vertex) < std::tie(b.key, b.part, b.vertex);
  });
  std::vector<std::vector<Index>> group(parts.size());
  for (std::uint32_t p = 0; p < parts.size(); ++p) group[p].assign(parts[p]->base.size() / 3, 0);
  Index groups = 0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (i > 0 && vertices[i].key != vertices[i - 1].key) ++groups;
    group[vertices[i].part][vertices[i].vertex] = groups;
  }
  if (!vertices.empty()) ++groups;

  for (int end = 0; end < 2; ++end) {
    std::vector<Eigen::Vector3d> sum(groups, Eigen::Vector3d::Zero());
    for (std::uint32_t p = 0; p < parts.size(); ++p) {
      const std::vector<double>& x = end ? parts[p]->target : parts[p]->base;
      const std::vector<Index>& t = parts[p]->triangles;
      auto at = [&](Index v) {
        return Eigen::Vector3d(x[3 * std::size_t(v)], x[3 * std::size_t(v) + 1], x[3 * std::size_t(v) + 2]);
      };
      for (std::size_t f = 0; f + 2 < t.size(); f += 3) {
        const Eigen::Vector3d n = (at(t[f + 1]) - at(t[f])).cross(at(t[f + 2]) - at(t[f]));  // twice the area
        for (int k = 0; k < 3; ++k) sum[group[p][t[f + k]]] += n;
      }
    }
    for (std::uint32_t p = 0; p < parts.size(); ++p) {
      std::vector<double>& normals = end ? parts[p]->target_normals : parts[p]->base_normals;
      normals.resize(parts[p]->base.size());
      for (Index v = 0; v < group[p].size(); ++v) {
        const Eigen::Vector3d& s = sum[group[p][v]];
        const double length = s.norm();
        const Eigen::Vector3d n =
            length > 0 && std::isfinite(length) ? Eigen::Vector3d(s / length) : Eigen::Vector3d::UnitZ();
        for (int k = 0; k < 3; ++k) normals[3 * std::size_t(v) + k] = n[k];
      }
    }
  }
}

}  // namespace

MorphAnimation refine_morph_animation(const MorphAnimation& animation, const SubdivisionOptions& options) {
  MorphAnimation out;
  out.name = animation.name;
  out.times = animation.times;
  out.weights = animation.weights;
  out.parts.resize(animation.parts.size());
  SubdivisionOptions pinned = options;
  pinned.pin_boundary = true;
  detail::run_tasks(animation.parts.size() + 1, [&](std::size_t i) {
    if (i == 0)
      out.fixed = refine_part(animation.fixed, pinned);
    else
      out.parts[i - 1] = refine_part(animation.parts[i - 1], pinned);
  });
  std::vector<MorphPart*> parts{&out.fixed};
  for (MorphPart& part : out.parts) parts.push_back(&part);
  shared_normals(parts);
  return out;
}

}  // namespace genusmap::io
