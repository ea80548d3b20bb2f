#pragma once
/// The engine's two symmetric positive-definite Laplace systems, rebuilt in the benchmarks from
/// public data so that a peer solver (Eigen's SimplicialLDLT, CHOLMOD) can be timed on exactly the
/// matrix and right-hand sides genusmap solves:
/// - the fair Morse function's Dirichlet problem (engine/morse_function.cpp, solved there by
///   multigrid-preconditioned conjugate gradients): clamped cotangent weights, f = 0 at the minimum
///   and 1 at the maximum, those two rows and columns eliminated, unknowns in vertex order;
/// - a base patch's Tutte system (engine/patch_embedding.cpp, solved there by a multifrontal
///   Cholesky factorisation): floored cotangent weights, boundary fixed on the unit circle, two
///   right-hand sides (u and v).
/// Same weights, same floors, the same sums in the same order; only the numbering of the Tutte
/// unknowns differs (first appearance here, nested dissection in the engine), a symmetric
/// permutation every sparse factorisation chooses for itself anyway. The benchmarks check the peer's
/// solution against the engine's.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <vector>

#include "base_partition.h"
#include "mesh.h"

namespace genusmap::bench {

struct LaplaceSystem {
  Eigen::SparseMatrix<double> matrix;  ///< n x n, symmetric, both triangles stored
  Eigen::MatrixXd rhs;                 ///< n x (1 or 2)
  std::vector<Index> vertex;           ///< n: the mesh vertex of each unknown
};

/// \pre corner table built, closed mesh; minimum != maximum (MorseFunction::minimum / maximum).
LaplaceSystem morse_dirichlet_system(const Mesh& mesh, Index minimum, Index maximum);

/// The cotangent Tutte system of patch `patch` (embed_patches' first solve).
/// \pre base_partition_defect(mesh, partition) is empty; corner table built.
LaplaceSystem tutte_system(const Mesh& mesh, const BasePartition& partition, std::size_t patch);

}  // namespace genusmap::bench
