#pragma once
/// Conjugate gradients preconditioned by smoothed-aggregation algebraic multigrid, for large sparse
/// symmetric positive-definite systems (the fair Morse function's Dirichlet problem). Every kernel
/// runs row by row or over the fixed blocks of reductions.h, and the aggregation is one sequential
/// pass: the hierarchy and every iterate have the same bits whatever the number of threads.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cstddef>
#include <span>
#include <vector>

#include "csr.h"
#include "scratch_allocator.h"

namespace genusmap::numeric {

/// Vanek, Mandel, Brezina, "Algebraic multigrid by smoothed aggregation for second and fourth order
/// elliptic problems" (Computing 1996): aggregates of strongly coupled unknowns, their indicator
/// vectors smoothed by one damped Jacobi step of the filtered matrix as the prolongation, Galerkin
/// coarse operators R A P with R = P^T, the coarsest level factorised by a sparse Cholesky
/// decomposition. apply() is one V(1,1)-cycle with l1 hybrid Gauss-Seidel smoothing: symmetric and
/// positive definite, as conjugate gradients want of a preconditioner.
class SmoothedAggregation {
public:
  /// \pre fine is symmetric positive definite, columns sorted within rows, and outlives this object.
  explicit SmoothedAggregation(const Csr& fine);
  SmoothedAggregation(const SmoothedAggregation&) = delete;
  SmoothedAggregation& operator=(const SmoothedAggregation&) = delete;

  /// False when the coarsest level cannot be factorised (a singular system: a disconnected mesh).
  bool usable() const { return coarsest_.info() == Eigen::Success; }
  const Csr& matrix(std::size_t level = 0) const { return level == 0 ? fine_ : levels_[level].a; }
  std::size_t levels() const { return levels_.size(); }

  /// z = M^-1 r: one V-cycle from a zero guess.
  void apply(std::span<const double> r, std::span<double> z) { cycle(0, r, z); }

private:
  struct Level {
    Csr a;  // empty on the finest level, whose matrix belongs to the caller
    ScratchArray<double> inverse_diagonal;
    Csr p, r;                            // prolongation from and restriction to the next coarser level
    ScratchArray<double> x, b, scratch;  // cycle storage
  };

  void cycle(std::size_t l, std::span<const double> b, std::span<double> x);

  const Csr& fine_;
  std::vector<Level> levels_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> coarsest_;
};

struct IterationResult {
  int iterations = 0;
  double residual = 0;  ///< true relative residual |b - A x| / |b|
};

/// Preconditioned conjugate gradients from x until |r| <= tol |b|, with the Polak-Ribiere beta
/// (flexible CG), so that the last bits of asymmetry of the Galerkin operators cannot stall it.
/// Stops early at the rounding floor (the residual not halved in 25 iterations) or on a breakdown.
/// x = 0 when b = 0. \pre b.size() == x.size() == mg.matrix().rows.
IterationResult conjugate_gradients(SmoothedAggregation& mg, std::span<const double> b, std::span<double> x,
                                    double tol, int max_iterations);

}  // namespace genusmap::numeric
