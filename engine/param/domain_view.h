#pragma once
/// Point location between a mesh with a base partition and its patch domains, for the meshes that
/// carry a layout: a prepared input (ParameterizedMesh) and the metamesh while it is built. A vertex
/// inside a patch has its embedding uv; one on a side or at a corner has a point in each patch
/// around it, on the patch's boundary circle by its side parameter (patch_boundary_point), so the
/// patches along a side agree.
#include <algorithm>
#include <cassert>
#include <span>

#include <Eigen/Core>

#include "base_partition.h"
#include "mesh.h"
#include "parameterized_mesh.h"
#include "patch_embedding.h"
#include "spatial_index.h"

namespace genusmap::detail {

/// A face around v, preferably one in `patch`; the point with weight 1 at v's corner.
inline SurfacePoint vertex_point(const Mesh& mesh, const BasePartition& partition, Index v, Index patch) {
  const Index start = mesh.vertex_corner(v);
  Index c = start, chosen = start;
  do {
    if (partition.face_patch[Mesh::face(c)] == patch) {
      chosen = c;
      break;
    }
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
  SurfacePoint point;
  point.face = Mesh::face(chosen);
  point.bary = {0, 0, 0};
  point.bary[chosen % 3] = 1;
  return point;
}

/// The face holding edge a-b, preferably in `patch`, with the corner positions of a and b in it.
inline SurfacePoint edge_point(const Mesh& mesh, const BasePartition& partition, Index a, Index b, double t,
                               Index patch) {
  Index c = mesh.find_half_edge(a, b);
  bool reversed = false;
  if (c == kInvalid || partition.face_patch[Mesh::face(c)] != patch) {
    const Index other = mesh.find_half_edge(b, a);
    if (other != kInvalid && (c == kInvalid || partition.face_patch[Mesh::face(other)] == patch)) {
      c = other;
      reversed = true;
    }
  }
  assert(c != kInvalid);
  SurfacePoint point;
  point.face = Mesh::face(c);
  point.bary = {0, 0, 0};
  // The half-edge runs vertex(next(c)) -> vertex(prev(c)).
  point.bary[Mesh::next(c) % 3] = reversed ? t : 1 - t;
  point.bary[Mesh::prev(c) % 3] = reversed ? 1 - t : t;
  return point;
}

/// The side holding the edge a-b of a side, from the per-vertex tables.
inline Index side_of_edge(const BasePartition& partition, Index a, Index b) {
  if (partition.vertex_side[a] != kInvalid) return partition.vertex_side[a];
  if (partition.vertex_side[b] != kInvalid) return partition.vertex_side[b];
  // Both ends are corners: a side of a single edge.
  for (Index s = 0; s < partition.sides.size(); ++s) {
    const auto& side = partition.sides[s];
    if (side.vertices.size() == 2 && ((side.vertices[0] == a && side.vertices[1] == b) ||
                                      (side.vertices[0] == b && side.vertices[1] == a)))
      return s;
  }
  return kInvalid;
}

inline double side_param(const BasePartition& partition, Index side, Index v) {
  if (partition.vertex_side[v] == side) return partition.vertex_param[v];
  return partition.corner_vertex[partition.sides[side].from] == v ? 0.0 : 1.0;
}

inline bool is_side_edge(const Mesh& mesh, const BasePartition& partition, Index c) {
  const Index o = mesh.opposite(c);
  return o != kInvalid && partition.face_patch[Mesh::face(c)] != partition.face_patch[Mesh::face(o)];
}

/// Point location on a mesh with a layout: the shared part of ParameterizedMesh and Metamesh.
struct DomainView {
  const Mesh& mesh;
  const BasePartition& partition;
  std::span<const Index> vertex_patch;
  std::span<const Eigen::Vector2d> vertex_uv;
  std::span<const TriangleLocator2> locators;

  Eigen::Vector2d uv(Index v, Index patch) const {
    if (partition.vertex_corner[v] == kInvalid && partition.vertex_side[v] == kInvalid) {
      assert(vertex_patch[v] == patch);
      return vertex_uv[v];
    }
    return boundary_uv(v, patch);
  }

  Eigen::Vector2d boundary_uv(Index v, Index patch) const {
    const BasePatch& p = partition.patches[patch];
    const std::size_t n = p.corners.size();
    if (partition.vertex_corner[v] != kInvalid) {
      for (std::size_t k = 0; k < n; ++k)
        if (p.corners[k] == partition.vertex_corner[v]) return patch_boundary_point(n, k, 0);
    } else {
      for (std::size_t k = 0; k < n; ++k)
        if (p.sides[k] == partition.vertex_side[v]) {
          const double t = partition.vertex_param[v];
          return patch_boundary_point(n, k, p.side_forward[k] ? t : 1 - t);
        }
    }
    assert(false && "vertex not on the patch");
    return vertex_uv[v];
  }

  DomainPoint vertex_domain(Index v) const {
    DomainPoint d;
    d.patch = vertex_patch[v];
    d.uv = vertex_uv[v];
    d.corner = partition.vertex_corner[v];
    d.side = partition.vertex_side[v];
    if (d.side != kInvalid) d.param = partition.vertex_param[v];
    return d;
  }

  DomainPoint surface_domain(const SurfacePoint& point) const {
    const Index f = point.face;
    const Index patch = partition.face_patch[f];
    int nonzero = 0;
    for (double b : point.bary) nonzero += b != 0;
    if (nonzero == 1) {
      const int k = point.bary[0] != 0 ? 0 : point.bary[1] != 0 ? 1 : 2;
      DomainPoint d = vertex_domain(mesh.vertex(3 * f + k));
      if (d.patch != patch) {
        d.patch = patch;
        d.uv = uv(mesh.vertex(3 * f + k), patch);
      }
      return d;
    }
    DomainPoint d;
    d.patch = patch;
    for (int k = 0; k < 3; ++k)
      if (point.bary[k] != 0) d.uv += point.bary[k] * uv(mesh.vertex(3 * f + k), patch);
    if (nonzero == 2) {
      const int zero = point.bary[0] == 0 ? 0 : point.bary[1] == 0 ? 1 : 2;
      const Index c = 3 * f + zero;  // the edge opposite the zero corner
      if (is_side_edge(mesh, partition, c)) {
        const Index a = mesh.vertex(Mesh::next(c)), b = mesh.vertex(Mesh::prev(c));
        const Index s = side_of_edge(partition, a, b);
        if (s != kInvalid) {
          d.side = s;
          d.param = point.bary[Mesh::next(c) % 3] * side_param(partition, s, a) +
                    point.bary[Mesh::prev(c) % 3] * side_param(partition, s, b);
        }
      }
    }
    return d;
  }

  SurfacePoint locate(const DomainPoint& d) const {
    if (d.corner != kInvalid)
      return vertex_point(mesh, partition, partition.corner_vertex[d.corner], d.patch);
    if (d.side != kInvalid) {
      const BaseSide& side = partition.sides[d.side];
      const auto& param = side.param;
      std::size_t i = std::upper_bound(param.begin(), param.end(), d.param) - param.begin();
      i = std::clamp<std::size_t>(i, 1, param.size() - 1) - 1;
      const double t = (d.param - param[i]) / (param[i + 1] - param[i]);
      if (t <= 0) return vertex_point(mesh, partition, side.vertices[i], d.patch);
      if (t >= 1) return vertex_point(mesh, partition, side.vertices[i + 1], d.patch);
      return edge_point(mesh, partition, side.vertices[i], side.vertices[i + 1], t, d.patch);
    }
    const TriangleLocator2::Hit hit = locators[d.patch].locate(d.uv);
    SurfacePoint point;
    point.face = partition.patches[d.patch].faces[hit.triangle];
    point.bary = {hit.bary[0], hit.bary[1], hit.bary[2]};
    return point;
  }
};

inline DomainView view_of(const ParameterizedMesh& m) {
  return {m.mesh(), m.partition, m.embedding.vertex_patch, m.embedding.vertex_uv, m.locators};
}

}  // namespace genusmap::detail
