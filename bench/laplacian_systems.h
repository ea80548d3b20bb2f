#pragma once
/// The engine's two symmetric positive-definite Laplace systems as Eigen matrices, so that a peer
/// solver (Eigen's SimplicialLDLT, CHOLMOD) can be timed on exactly the matrix and right-hand sides
/// genusmap solves:
/// - the fair Morse function's Dirichlet problem (morse_dirichlet_system, solved in the engine by
///   multigrid-preconditioned conjugate gradients): clamped cotangent weights, f = 0 at the minimum
///   and 1 at the maximum, those two rows and columns eliminated, unknowns in vertex order;
/// - a base patch's Tutte system (engine/numeric/laplacian.h's floored_cotangent_rows, solved in
///   embed_patches by a multifrontal Cholesky factorisation): floored cotangent weights, boundary
///   fixed on the unit circle, two right-hand sides (u and v).
/// Both come from the engine's own assembly; only the numbering of the Tutte unknowns differs (first
/// appearance here, nested dissection in the engine), a symmetric permutation every sparse
/// factorisation chooses for itself anyway. The benchmarks check the peer's solution against the
/// engine's.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <vector>

#include "base_partition.h"
#include "mesh.h"
#include "patch_embedding.h"

namespace genusmap::bench {

struct LaplaceSystem {
  Eigen::SparseMatrix<double> matrix;  ///< n x n, symmetric, both triangles stored
  Eigen::MatrixXd rhs;                 ///< n x (1 or 2)
  std::vector<Index> vertex;           ///< n: the mesh vertex of each unknown
};

/// \pre corner table built, closed mesh; minimum != maximum (MorseFunction::minimum / maximum).
LaplaceSystem morse_dirichlet_system(const Mesh& mesh, Index minimum, Index maximum);

/// The cotangent Tutte system of patch `patch` (embed_patches' first solve), its boundary where
/// `embedding` puts it. \pre embedding = embed_patches(mesh, partition).
LaplaceSystem tutte_system(const Mesh& mesh, const BasePartition& partition, const MeshEmbedding& embedding,
                           std::size_t patch);

}  // namespace genusmap::bench
