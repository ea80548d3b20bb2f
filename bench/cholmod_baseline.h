#pragma once
/// Peer baseline for the Laplace solves: CHOLMOD's supernodal Cholesky factorisation (SuiteSparse,
/// Debian libsuitesparse-dev, through Eigen's CholmodSupport), what a user would reach for to solve
/// the engine's sparse symmetric positive-definite systems. CHOLMOD stays inside
/// cholmod_baseline.cpp; this header needs only Eigen. Benchmarks link the static library
/// cholmod_baseline when `if(TARGET cholmod_baseline)`; it defines GENUSMAP_HAVE_CHOLMOD for them.
#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace genusmap::bench {

struct CholmodSolve {
  double analyze_seconds = 0;    ///< fill-reducing ordering and symbolic factorisation (CHOLMOD's choice)
  double factorize_seconds = 0;  ///< numeric supernodal LL^T
  double solve_seconds = 0;      ///< forward and back substitution, all right-hand sides
  double seconds() const { return analyze_seconds + factorize_seconds + solve_seconds; }
  Eigen::MatrixXd x;  ///< n x rhs.cols(); empty when the factorisation failed
  bool ok = false;
};

/// Solves a x = b for every column of b. Safe to call from several threads at once (each call has
/// its own CHOLMOD workspace).
/// \pre a symmetric positive definite (its lower triangle is read), b.rows() == a.rows().
CholmodSolve cholmod_solve(const Eigen::SparseMatrix<double>& a, const Eigen::MatrixXd& b);

}  // namespace genusmap::bench
