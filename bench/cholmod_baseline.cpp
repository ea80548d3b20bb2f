// CHOLMOD peer baseline of the Laplace solves (see cholmod_baseline.h).
#include "cholmod_baseline.h"

#include <Eigen/CholmodSupport>

#include "bench_timing.h"

namespace genusmap::bench {

CholmodSolve cholmod_solve(const Eigen::SparseMatrix<double>& a, const Eigen::MatrixXd& b) {
  CholmodSolve result;
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> solver;
  auto start = Clock::now();
  solver.analyzePattern(a);
  result.analyze_seconds = seconds_since(start);
  start = Clock::now();
  solver.factorize(a);
  result.factorize_seconds = seconds_since(start);
  if (solver.info() != Eigen::Success) return result;
  start = Clock::now();
  result.x = solver.solve(b);
  result.solve_seconds = seconds_since(start);
  result.ok = solver.info() == Eigen::Success && result.x.allFinite();
  return result;
}

}  // namespace genusmap::bench
