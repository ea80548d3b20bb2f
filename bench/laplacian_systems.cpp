#include "laplacian_systems.h"

#include <cassert>

#include "cotangent.h"
#include "csr.h"
#include "laplacian.h"
#include "morse_function.h"

namespace genusmap::bench {

LaplaceSystem morse_dirichlet_system(const Mesh& mesh, Index minimum, Index maximum) {
  const MorseDirichletSystem engine = genusmap::morse_dirichlet_system(mesh, minimum, maximum);
  const Index n = Index(engine.matrix.rows);
  LaplaceSystem system;
  system.matrix = engine.matrix.eigen();
  system.rhs = Eigen::Map<const Eigen::VectorXd>(engine.rhs.data(), Eigen::Index(n));
  system.vertex.resize(n);
  for (Index i = 0; i < n; ++i) system.vertex[i] = engine.unknowns.vertex_of(i);
  return system;
}

LaplaceSystem tutte_system(const Mesh& mesh, const BasePartition& partition, const MeshEmbedding& embedding,
                           std::size_t p) {
  assert(mesh.has_corner_table() && p < partition.patches.size());
  const BasePatch& patch = partition.patches[p];
  LaplaceSystem system;
  std::vector<Index> column(mesh.num_vertices(), kInvalid);
  std::size_t boundary_edges = 0;
  for (const Index f : patch.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index o = mesh.opposite(c);
      if (o == kInvalid || partition.face_patch[Mesh::face(o)] != p) ++boundary_edges;
      const Index v = mesh.vertex(c);
      if (partition.vertex_corner[v] == kInvalid && partition.vertex_side[v] == kInvalid &&
          column[v] == kInvalid) {
        column[v] = Index(system.vertex.size());
        system.vertex.push_back(v);
      }
    }
  const Index n = Index(system.vertex.size());
  std::vector<double> cot(mesh.num_corners());
  numeric::SparseRows rows;
  Eigen::MatrixX2d rhs = Eigen::MatrixX2d::Zero(n, 2);
  // embed_patches' weights: the degenerate-corner policy and floor of its first solve.
  numeric::floored_cotangent_rows(
      mesh, patch.faces, (3 * patch.faces.size() + boundary_edges) / 2, numeric::DegenerateCorner::kZero,
      kCotangentWeightFloor, numeric::VertexTable{system.vertex, column},
      [&](Index v) { return domain_uv(partition, embedding, v, Index(p)); }, cot, rows, rhs);
  system.matrix = rows.eigen();
  system.rhs = rhs;
  return system;
}

}  // namespace genusmap::bench
