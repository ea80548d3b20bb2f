#include "part_pairing.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "geometry.h"
#include "portable_math.h"

namespace genusmap {

Eigen::Vector3d area_centroid(const Mesh& mesh) {
  const SurfaceMoments m = surface_moments(mesh);
  if (m.area > 0) return m.centroid;
  Eigen::Vector3d mean(0, 0, 0);
  for (Index v = 0; v < mesh.num_vertices(); ++v) mean += mesh.position(v);
  return mesh.num_vertices() > 0 ? Eigen::Vector3d(mean / double(mesh.num_vertices())) : mean;
}

std::vector<PartShape> part_shapes(const std::vector<const Mesh*>& parts) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  std::vector<double> areas;
  std::vector<Eigen::Vector3d> centroids;
  double total = 0;
  for (const Mesh* part : parts) {
    for (Index v = 0; v < part->num_vertices(); ++v) {
      lo = lo.cwiseMin(part->position(v));
      hi = hi.cwiseMax(part->position(v));
    }
    const SurfaceMoments m = surface_moments(*part);
    areas.push_back(m.area);
    centroids.push_back(m.area > 0 ? m.centroid : area_centroid(*part));
    total += m.area;
  }
  const Eigen::Vector3d center = (lo + hi) / 2;
  const double diagonal = parts.empty() ? 1 : (hi - lo).norm();
  std::vector<PartShape> shapes(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    shapes[i].centroid = (centroids[i] - center) / (diagonal > 0 ? diagonal : 1);
    shapes[i].area_share = total > 0 ? areas[i] / total : 1.0 / double(parts.size());
  }
  return shapes;
}

double part_pairing_cost(const PartShape& a, const PartShape& b) {
  // Shares are floored so that a part of no area still has a finite cost.
  const double ratio = std::max(a.area_share, 1e-12) / std::max(b.area_share, 1e-12);
  return (a.centroid - b.centroid).norm() + 0.5 * std::abs(portable::log(ratio));
}

PartPairing pair_parts(const std::vector<PartShape>& source, const std::vector<PartShape>& target,
                       const std::optional<std::vector<std::pair<Index, Index>>>& explicit_pairs) {
  PartPairing out;
  std::vector<char> source_used(source.size(), 0), target_used(target.size(), 0);
  if (explicit_pairs) {
    for (const auto& [s, t] : *explicit_pairs) {
      out.pairs.push_back({s, t, false, 0});
      source_used[s] = target_used[t] = 1;
    }
  } else {
    std::vector<std::tuple<double, Index, Index>> candidates;
    for (Index s = 0; s < source.size(); ++s)
      for (Index t = 0; t < target.size(); ++t)
        candidates.emplace_back(part_pairing_cost(source[s], target[t]), s, t);
    std::sort(candidates.begin(), candidates.end());
    for (const auto& [cost, s, t] : candidates) {
      if (source_used[s] || target_used[t]) continue;
      out.pairs.push_back({s, t, true, cost});
      source_used[s] = target_used[t] = 1;
    }
  }
  std::sort(out.pairs.begin(), out.pairs.end(),
            [](const PartPair& a, const PartPair& b) { return a.source < b.source; });
  for (Index s = 0; s < source.size(); ++s)
    if (!source_used[s]) out.unpaired_source.push_back(s);
  for (Index t = 0; t < target.size(); ++t)
    if (!target_used[t]) out.unpaired_target.push_back(t);
  return out;
}

}  // namespace genusmap
