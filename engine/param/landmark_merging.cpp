#include "landmarks.h"

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace genusmap {

namespace {

/// Removes side s (and the patch on its right, merged into the one on its left) from a partition,
/// renumbering the later sides and patches.
void remove_side(const Mesh& mesh, BasePartition& partition, Index s, Index keep, Index gone) {
  const BaseSide& side = partition.sides[s];
  for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i) {
    partition.vertex_side[side.vertices[i]] = kInvalid;
    partition.vertex_param[side.vertices[i]] = 0;
  }
  for (Index& p : partition.face_patch) {
    if (p == gone) p = keep;
    if (p > gone) --p;
  }
  partition.patches.erase(partition.patches.begin() + gone);
  if (!partition.tunnel_patch.empty()) partition.tunnel_patch.erase(partition.tunnel_patch.begin() + gone);
  partition.sides.erase(partition.sides.begin() + s);
  for (Index& v : partition.vertex_side)
    if (v != kInvalid && v > s) --v;
  if (!partition.twin_side.empty()) {
    partition.twin_side.erase(partition.twin_side.begin() + s);
    for (Index& t : partition.twin_side)
      if (t != kInvalid && t > s) --t;
  }
  rebuild_patch_boundaries(mesh, partition);
}

double path_length(const Mesh& mesh, const std::vector<Index>& path) {
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i)
    length += (mesh.position(path[i]) - mesh.position(path[i - 1])).norm();
  return length;
}

}  // namespace

std::size_t merge_landmark_patches(ParameterizedMesh& source, ParameterizedMesh& target,
                                   std::size_t fixed_sides) {
  std::size_t removed = 0;
  for (;;) {
    const BasePartition& layout = source.partition;  // the same on both meshes
    const Mesh& mesh = source.mesh();
    std::vector<std::size_t> degree(layout.corner_vertex.size(), 0);
    for (const BaseSide& side : layout.sides) ++degree[side.from], ++degree[side.to];
    // The patches left and right of each side.
    auto patches_of = [&](Index s) {
      const auto& v = layout.sides[s].vertices;
      return std::pair{layout.face_patch[Mesh::face(mesh.find_half_edge(v[0], v[1]))],
                       layout.face_patch[Mesh::face(mesh.find_half_edge(v[1], v[0]))]};
    };
    Index best = kInvalid;
    double best_length = -1;
    for (Index s = Index(fixed_sides); s < layout.sides.size(); ++s) {
      const BaseSide& side = layout.sides[s];
      if (layout.twin_of_side(s) != kInvalid || degree[side.from] < 3 || degree[side.to] < 3) continue;
      const auto [left, right] = patches_of(s);
      if (left == right || layout.is_tunnel_patch(left) || layout.is_tunnel_patch(right)) continue;
      const BasePatch &a = layout.patches[left], &b = layout.patches[right];
      std::size_t shared_sides = 0, shared_corners = 0;
      for (Index t : a.sides) shared_sides += std::count(b.sides.begin(), b.sides.end(), t) > 0;
      for (Index c : a.corners) shared_corners += std::count(b.corners.begin(), b.corners.end(), c) > 0;
      if (shared_sides != 1 || shared_corners != 2) continue;
      const double length =
          path_length(mesh, side.vertices) + path_length(target.mesh(), target.partition.sides[s].vertices);
      if (length > best_length) best_length = length, best = s;
    }
    if (best == kInvalid) return removed;
    const auto [left, right] = patches_of(best);
    const Index keep = std::min(left, right), gone = std::max(left, right);
    for (ParameterizedMesh* m : {&source, &target}) remove_side(m->mesh(), m->partition, best, keep, gone);
    ++removed;
  }
}

}  // namespace genusmap
