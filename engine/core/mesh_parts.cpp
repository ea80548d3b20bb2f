#include "mesh_parts.h"

#include <algorithm>

#include "disjoint_sets.h"
#include "half_edge_buckets.h"

namespace genusmap {

namespace {

/// Per face: the lowest face of its part.
std::vector<Index> part_roots(const Mesh& mesh) {
  const auto tri = mesh.triangles();
  const Index nf = mesh.num_faces();
  const detail::HalfEdgeBuckets buckets =
      detail::bucket_half_edges(tri, mesh.num_vertices(), [](Index) { return false; });
  detail::DisjointSets faces(nf);
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index a = tri[Mesh::next(c)], b = tri[Mesh::prev(c)];
    // Every half-edge b -> a (the usual twin) and a -> b (a wrongly wound or non-manifold neighbour).
    for (const Index d : buckets.leaving(b))
      if (tri[Mesh::prev(d)] == a) faces.unite(c / 3, d / 3);
    for (const Index d : buckets.leaving(a))
      if (tri[Mesh::prev(d)] == b) faces.unite(c / 3, d / 3);
  }
  std::vector<Index> root(nf);
  for (Index f = 0; f < nf; ++f) root[f] = faces.find(f);
  return root;
}

}  // namespace

Index count_parts(const Mesh& mesh) {
  const std::vector<Index> root = part_roots(mesh);
  Index parts = 0;
  for (Index f = 0; f < root.size(); ++f) parts += root[f] == f;
  return parts;
}

std::vector<MeshPart> split_into_parts(const Mesh& mesh) {
  const std::vector<Index> root = part_roots(mesh);
  const Index nf = mesh.num_faces();
  std::vector<Index> part_of_root(nf, kInvalid);
  std::vector<MeshPart> parts;
  for (Index f = 0; f < nf; ++f) {
    if (part_of_root[root[f]] == kInvalid) {
      part_of_root[root[f]] = Index(parts.size());
      parts.emplace_back();
    }
    parts[part_of_root[root[f]]].face.push_back(f);
  }
  const auto tri = mesh.triangles();
  std::vector<Index> local(mesh.num_vertices(), kInvalid);
  for (MeshPart& part : parts) {
    // The part's vertices in the whole mesh's order.
    for (const Index f : part.face)
      for (int k = 0; k < 3; ++k) part.vertex.push_back(tri[3 * f + k]);
    std::sort(part.vertex.begin(), part.vertex.end());
    part.vertex.erase(std::unique(part.vertex.begin(), part.vertex.end()), part.vertex.end());
    for (Index i = 0; i < part.vertex.size(); ++i) local[part.vertex[i]] = i;
    std::vector<double> positions;
    positions.reserve(3 * part.vertex.size());
    for (const Index v : part.vertex)
      positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
    std::vector<Index> triangles;
    triangles.reserve(3 * part.face.size());
    for (const Index f : part.face)
      for (int k = 0; k < 3; ++k) triangles.push_back(local[tri[3 * f + k]]);
    part.mesh = Mesh(positions, triangles);
    for (const Index v : part.vertex) local[v] = kInvalid;
  }
  return parts;
}

}  // namespace genusmap
