#pragma once
/// Internal: half-edges grouped by origin vertex (CSR), the linear-time substitute for sorting
/// edge keys that both the corner table and the validation report are built on.
/// The half-edge of corner c runs vertex(next(c)) -> vertex(prev(c)); every face at v contributes
/// exactly one half-edge leaving v, so a bucket's size is the vertex's face degree.
#include <span>
#include <vector>

#include "mesh.h"

namespace genusmap::detail {

struct HalfEdgeBuckets {
  std::vector<Index> offset;   ///< #V + 1
  std::vector<Index> corners;  ///< corners whose half-edge leaves each vertex, bucket by bucket

  std::span<const Index> leaving(Index v) const {
    return {corners.data() + offset[v], corners.data() + offset[v + 1]};
  }
};

/// Faces for which skip_face(f) is true are left out. \pre every other face indexes < num_vertices.
template <class SkipFace>
HalfEdgeBuckets bucket_half_edges(std::span<const Index> triangles, Index num_vertices, SkipFace skip_face) {
  HalfEdgeBuckets b;
  b.offset.assign(std::size_t(num_vertices) + 1, 0);
  const Index nc = static_cast<Index>(triangles.size());
  for (Index c = 0; c < nc; ++c)
    if (!skip_face(c / 3)) ++b.offset[triangles[Mesh::next(c)] + 1];
  for (Index v = 0; v < num_vertices; ++v) b.offset[v + 1] += b.offset[v];
  b.corners.resize(b.offset.back());
  std::vector<Index> fill(b.offset.begin(), b.offset.end() - 1);
  for (Index c = 0; c < nc; ++c)
    if (!skip_face(c / 3)) b.corners[fill[triangles[Mesh::next(c)]]++] = c;
  return b;
}

}  // namespace genusmap::detail
