#include "multigrid_cg.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "reductions.h"

namespace genusmap::numeric {

namespace {

// ---- Smoother ----------------------------------------------------------------------------------
//
// Gauss-Seidel within the fixed blocks of rows, Jacobi between them (values of other blocks are
// read as they were before the sweep, with the l1 diagonal below): parallel over blocks, and the
// same bits for any number of threads. A forward sweep before the coarse correction and a backward one after
// keep the V-cycle symmetric, as conjugate gradients want of a preconditioner.

/// 1 / (a_ii + sum of |a_ij| over the columns j outside row i's block): the l1 variant of hybrid
/// Gauss-Seidel (Baker, Falgout, Kolev, Yang, "Multigrid smoothers for ultraparallel computing",
/// SISC 2011), which makes the smoother convergent, and so the V-cycle positive definite, for any
/// symmetric positive-definite matrix; rows without couplings across blocks are plain Gauss-Seidel.
ScratchArray<double> l1_inverse_diagonal(const Csr& a) {
  ScratchArray<double> d(a.rows);
  for_blocks(std::size_t(a.rows), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      double diagonal = 0, across = 0;
      for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
        const std::size_t j = std::size_t(a.column[k]);
        if (j == i)
          diagonal = a.value[k];
        else if (j < begin || j >= end)
          across += std::abs(a.value[k]);
      }
      d[i] = 1.0 / (diagonal + across);
    }
  });
  return d;
}

/// x = one forward sweep from x = 0.
void forward_sweep_from_zero(const Csr& a, std::span<const double> inverse_diagonal,
                             std::span<const double> b, std::span<double> x) {
  const int* column = a.column.data();
  const double* value = a.value.data();
  for_blocks(std::size_t(a.rows), [&](std::size_t begin, std::size_t end) {
    const int lo = int(begin);
    for (int i = lo; i < int(end); ++i) {
      // Columns are sorted, and only this block's rows before i are non-zero yet.
      int k = a.offset[i];
      const int stop = a.offset[i + 1];
      while (k < stop && column[k] < lo) ++k;
      double s = b[i];
      for (; k < stop && column[k] < i; ++k) s -= value[k] * x[column[k]];
      x[i] = s * inverse_diagonal[i];
    }
  });
}

/// x += one backward sweep; `before` receives a copy of x.
void backward_sweep(const Csr& a, std::span<const double> inverse_diagonal, std::span<const double> b,
                    std::span<double> x, std::span<double> before) {
  for_rows(x.size(), [&](std::size_t i) { before[i] = x[i]; });
  const int* column = a.column.data();
  const double* value = a.value.data();
  for_blocks(std::size_t(a.rows), [&](std::size_t begin, std::size_t end) {
    const int lo = int(begin), hi = int(end);
    for (int i = hi; i-- > lo;) {
      // Sorted columns: other blocks', this block's, other blocks' again.
      int k = a.offset[i];
      const int stop = a.offset[i + 1];
      double s = b[i];
      for (; k < stop && column[k] < lo; ++k) s -= value[k] * before[column[k]];
      for (; k < stop && column[k] < hi; ++k) s -= value[k] * x[column[k]];
      for (; k < stop; ++k) s -= value[k] * before[column[k]];
      x[i] += s * inverse_diagonal[i];
    }
  });
}

// ---- Smoothed aggregation multigrid ------------------------------------------------------------
//
// Vanek, Mandel and Brezina's method (multigrid_cg.h). All kernels are row by row or over fixed
// blocks; the aggregation is one sequential greedy pass in row order: the hierarchy does not depend
// on the thread count.

constexpr double kStrongCoupling = 0.08;  // |a_ij| > eps sqrt(a_ii a_jj), halved on every level
constexpr int kCoarsestRows = 1000;       // factorised by a sparse Cholesky decomposition
constexpr int kMaxLevels = 16;

/// Aggregate of every row (Vanek et al.'s three greedy passes); `count` receives their number.
ScratchArray<int> aggregate(const Csr& a, const ScratchArray<char>& strong, int& count) {
  const int n = a.rows;
  ScratchArray<int> agg(n, -1);
  count = 0;
  // 1: a row whose strong neighbours are all free starts an aggregate with them.
  for (int i = 0; i < n; ++i) {
    if (agg[i] != -1) continue;
    bool free = true, any = false;
    for (int k = a.offset[i]; k < a.offset[i + 1] && free; ++k)
      if (strong[k]) {
        any = true;
        free = agg[a.column[k]] == -1;
      }
    if (!free || !any) continue;
    agg[i] = count;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k]) agg[a.column[k]] = count;
    ++count;
  }
  // 2: the others join the aggregate of their strongest neighbour from pass 1 (read from `agg`,
  // written to `joined`: no chains).
  ScratchArray<int> joined(n, -1);
  for (int i = 0; i < n; ++i) {
    if (agg[i] != -1) continue;
    double best = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k] && agg[a.column[k]] != -1 && std::abs(a.value[k]) > best) {
        best = std::abs(a.value[k]);
        joined[i] = agg[a.column[k]];
      }
  }
  for (int i = 0; i < n; ++i)
    if (joined[i] != -1) agg[i] = joined[i];
  // 3: rows still alone form aggregates with their free strong neighbours, or on their own.
  for (int i = 0; i < n; ++i) {
    if (agg[i] != -1) continue;
    agg[i] = count;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k] && agg[a.column[k]] == -1) agg[a.column[k]] = count;
    ++count;
  }
  return agg;
}

/// P = (I - omega D_F^-1 A_F) T: T the aggregates' indicator columns, A_F the matrix with its weak
/// couplings lumped onto the diagonal (row sums kept), omega = 4 / (3 rho(D_F^-1 A_F)).
Csr smoothed_prolongation(const Csr& a, double theta) {
  const std::size_t n = std::size_t(a.rows);
  const ScratchArray<double> d = diagonal_of(a);
  ScratchArray<char> strong(a.nonzeros());
  ScratchArray<double> filtered(n);
  for_rows(n, [&](std::size_t i) {
    double df = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) {
      const int j = a.column[k];
      const double v = a.value[k];
      strong[k] = j != int(i) && v * v > theta * theta * d[i] * d[j];
      if (!strong[k]) df += v;
    }
    // Lumping can leave a tiny diagonal on Galerkin levels with positive couplings.
    filtered[i] = df > 0.1 * d[i] ? df : d[i];
  });
  int count = 0;
  const ScratchArray<int> agg = aggregate(a, strong, count);

  // Gershgorin: a safe bound, 2 on a Laplacian with non-negative row sums.
  const double rho = parallel_max(n, [&](std::size_t i) {
    double s = filtered[i];
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k]) s += std::abs(a.value[k]);
    return s / filtered[i];
  });
  const double omega = 4.0 / (3.0 * rho);

  // Row i has an entry for its own aggregate and those of its strong neighbours.
  auto row_entries = [&](std::size_t i, int* cols, double* vals) {
    int m = 0;
    auto add = [&](int col, double v) {
      for (int q = 0; q < m; ++q)
        if (cols[q] == col) {
          if (vals) vals[q] += v;
          return;
        }
      // Insertion keeps the row sorted.
      int q = m++;
      for (; q > 0 && cols[q - 1] > col; --q) {
        cols[q] = cols[q - 1];
        if (vals) vals[q] = vals[q - 1];
      }
      cols[q] = col;
      if (vals) vals[q] = v;
    };
    const double scale = omega / filtered[i];
    add(agg[i], 1.0 - omega);
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k)
      if (strong[k]) add(agg[a.column[k]], -scale * a.value[k]);
    return m;
  };
  Csr p;
  p.rows = int(n);
  p.cols = count;
  p.offset.resize(n + 1);
  p.offset[0] = 0;
  for_rows(n, [&](std::size_t i) {
    // At most one entry per coupling of row i (its diagonal included).
    const int degree = a.offset[i + 1] - a.offset[i];
    int small[32];
    std::vector<int> large(degree > 32 ? degree : 0);
    p.offset[i + 1] = row_entries(i, degree > 32 ? large.data() : small, nullptr);
  });
  prefix_sum(p.offset);
  p.column.resize(p.nonzeros());
  p.value.resize(p.nonzeros());
  for_rows(n, [&](std::size_t i) { row_entries(i, &p.column[p.offset[i]], &p.value[p.offset[i]]); });
  return p;
}

}  // namespace

SmoothedAggregation::SmoothedAggregation(const Csr& fine) : fine_(fine) {
  levels_.emplace_back();
  double theta = kStrongCoupling;
  while (matrix(levels_.size() - 1).rows > kCoarsestRows && int(levels_.size()) < kMaxLevels) {
    const Csr& a = matrix(levels_.size() - 1);
    Csr p = smoothed_prolongation(a, theta);
    if (p.cols > 0.8 * p.rows) break;  // coarsening stalls: factorise this level
    Csr r = transpose(p);
    Csr coarse = multiply(r, multiply(a, p, false), true);
    levels_.back().p = std::move(p);
    levels_.back().r = std::move(r);
    levels_.emplace_back();
    levels_.back().a = std::move(coarse);
    theta *= 0.5;
  }
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    Level& level = levels_[l];
    const std::size_t n = std::size_t(matrix(l).rows);
    level.inverse_diagonal = l1_inverse_diagonal(matrix(l));
    if (l > 0) {
      level.x.resize(n);
      level.b.resize(n);
    }
    level.scratch.resize(n);
  }
  const Eigen::SparseMatrix<double> coarsest = matrix(levels_.size() - 1).eigen();
  coarsest_.compute(coarsest);
}

void SmoothedAggregation::cycle(std::size_t l, std::span<const double> b, std::span<double> x) {
  if (l + 1 == levels_.size()) {
    const Eigen::Index n = Eigen::Index(b.size());
    Eigen::Map<Eigen::VectorXd>(x.data(), n) =
        coarsest_.solve(Eigen::Map<const Eigen::VectorXd>(b.data(), n));
    return;
  }
  Level& level = levels_[l];
  Level& coarse = levels_[l + 1];
  const Csr& a = matrix(l);
  forward_sweep_from_zero(a, level.inverse_diagonal, b, x);
  residual(a, x, b, level.scratch);
  multiply(level.r, level.scratch, coarse.b);
  cycle(l + 1, coarse.b, coarse.x);
  multiply_add(level.p, coarse.x, x);
  backward_sweep(a, level.inverse_diagonal, b, x, level.scratch);
}

IterationResult conjugate_gradients(SmoothedAggregation& mg, std::span<const double> b, std::span<double> x,
                                    double tol, int max_iterations) {
  const Csr& a = mg.matrix();
  const std::size_t n = b.size();
  ScratchArray<double> r(n), r_old(n), z(n), p(n), q(n);
  IterationResult result;
  const double b_norm = std::sqrt(dot(b, b));
  if (b_norm == 0) {
    std::fill(x.begin(), x.end(), 0.0);
    return result;
  }
  residual(a, x, b, r);
  double r_norm = std::sqrt(dot(r, r));
  if (r_norm > tol * b_norm) {
    mg.apply(r, z);
    for_rows(n, [&](std::size_t i) { p[i] = z[i]; });
    double rz = dot(r, z);
    double best = r_norm;
    int since_best = 0;
    while (result.iterations < max_iterations && rz > 0) {
      // q = A p with p.q in the same pass; then x, r and r.r in one pass.
      const double pq = deterministic_sum(n, [&](std::size_t i) {
        q[i] = a.row_dot(i, p);
        return p[i] * q[i];
      });
      if (!(pq > 0)) break;
      const double alpha = rz / pq;
      r_norm = std::sqrt(deterministic_sum(n, [&](std::size_t i) {
        x[i] += alpha * p[i];
        r_old[i] = r[i];
        r[i] -= alpha * q[i];
        return r[i] * r[i];
      }));
      ++result.iterations;
      if (r_norm <= tol * b_norm) break;
      if (r_norm < 0.5 * best) {
        best = r_norm;
        since_best = 0;
      } else if (++since_best >= 25) {
        break;
      }
      mg.apply(r, z);
      double rz_new = 0, r_old_z = 0;
      deterministic_sums(
          n,
          [&](std::size_t i) {
            return std::pair{r[i] * z[i], r_old[i] * z[i]};
          },
          rz_new, r_old_z);
      const double beta = (rz_new - r_old_z) / rz;
      rz = rz_new;
      for_rows(n, [&](std::size_t i) { p[i] = z[i] + beta * p[i]; });
    }
  }
  residual(a, x, b, r);  // the recurrence drifts from the true residual at tight tolerances
  result.residual = std::sqrt(dot(r, r)) / b_norm;
  return result;
}

}  // namespace genusmap::numeric
