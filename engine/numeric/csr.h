#pragma once
/// Compressed sparse rows and their kernels. `Csr` is the parallel kernels' format (scratch arrays,
/// rows in parallel, every reduction deterministic); `SparseRows` is a small system grown row by
/// row inside one task (a patch's Tutte system).
#include <Eigen/SparseCore>
#include <cstddef>
#include <span>
#include <vector>

#include "scratch_allocator.h"

namespace genusmap::numeric {

/// Row-major sparse matrix, columns sorted within each row: Eigen's compressed format, so that
/// eigen() hands the same arrays to Eigen's solvers. A column may repeat within a row (two
/// entries of one edge); every kernel sums them.
struct Csr {
  int rows = 0, cols = 0;
  ScratchArray<int> offset = ScratchArray<int>(1, 0);  ///< rows + 1
  ScratchArray<int> column;
  ScratchArray<double> value;

  int nonzeros() const { return offset.back(); }
  Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> eigen() const {
    return {rows, cols, nonzeros(), offset.data(), column.data(), value.data()};
  }
  /// Row i of A times x.
  double row_dot(std::size_t i, std::span<const double> x) const {
    double s = 0;
    for (int k = offset[i]; k < offset[i + 1]; ++k) s += value[k] * x[column[k]];
    return s;
  }
};

/// Row counts (offset[i + 1]) to row offsets, in place.
inline void prefix_sum(ScratchArray<int>& offset) {
  for (std::size_t i = 1; i < offset.size(); ++i) offset[i] += offset[i - 1];
}

/// y = A x.
void multiply(const Csr& a, std::span<const double> x, std::span<double> y);
/// y += A x.
void multiply_add(const Csr& a, std::span<const double> x, std::span<double> y);
/// r = b - A x.
void residual(const Csr& a, std::span<const double> x, std::span<const double> b, std::span<double> r);
/// A^T, columns sorted.
Csr transpose(const Csr& a);
/// C = A B, row by row, each row summed in a fixed order (A's row, then B's rows). Columns are
/// sorted within rows only when `sorted` (an intermediate product needs no order).
Csr multiply(const Csr& a, const Csr& b, bool sorted);
/// The diagonal of A (0 where a row has none).
ScratchArray<double> diagonal_of(const Csr& a);

/// Square compressed sparse rows in ordinary vectors, appended row by row; columns sorted and
/// distinct within each row.
struct SparseRows {
  std::vector<int> row_start{0};  ///< rows + 1
  std::vector<int> column;
  std::vector<double> value;

  int rows() const { return int(row_start.size()) - 1; }
  Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor, int>> eigen() const {
    return {rows(), rows(), int(column.size()), row_start.data(), column.data(), value.data()};
  }
};

}  // namespace genusmap::numeric
