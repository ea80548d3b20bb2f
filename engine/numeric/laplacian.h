#pragma once
/// Laplacian assembly, one for every system genusmap solves: weighted graph Laplacians with fixed
/// vertices eliminated (Dirichlet problems L u = 0 at the free vertices, u given at the fixed ones).
/// The fair Morse function's system (clamped cotangent weights, two fixed vertices), a patch's Tutte
/// system (floored cotangent or mean-value weights, the boundary fixed) and a scaffold disk's
/// positions (weights of a reference layout, the loop fixed) are all built here, by the engine and
/// by the benchmarks that time peer solvers on the same matrices.
///
/// The unknowns are a Numbering: vertex_of(i) is the vertex of row i, is_free(v) whether vertex v is
/// an unknown and column(v) its column (TwoFixedVertices, VertexTable). Row i walks the fan of its
/// vertex: every edge to a neighbour j of weight w adds w to the diagonal (in fan order) and -w to
/// column(j) for a free j, or w u_j to the right-hand side for a fixed j (in fan order). Both ends of
/// an edge compute its weight from the same two numbers, so the matrix is symmetric bit for bit.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <tuple>
#include <utility>
#include <vector>

#include "cotangent.h"
#include "csr.h"
#include "mesh.h"
#include "reductions.h"

namespace genusmap::numeric {

// ---- Weights --------------------------------------------------------------------------------

/// cot[c] = corner_cotangent(mesh, c, degenerate) for every corner, in parallel.
/// \pre cot.size() == mesh.num_corners().
inline void corner_cotangents(const Mesh& mesh, DegenerateCorner degenerate, std::span<double> cot) {
  tbb::parallel_for(tbb::blocked_range<Index>(0, mesh.num_corners(), 4096),
                    [&](const tbb::blocked_range<Index>& r) {
                      for (Index c = r.begin(); c != r.end(); ++c)
                        cot[c] = corner_cotangent(mesh, c, degenerate);
                    });
}

/// cot[c] for the three corners of each of `faces` (other entries untouched); returns their sum,
/// taken in face order.
inline double face_cotangents(const Mesh& mesh, std::span<const Index> faces, DegenerateCorner degenerate,
                              std::span<double> cot) {
  double sum = 0;
  for (const Index f : faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) sum += cot[c] = corner_cotangent(mesh, c, degenerate);
  return sum;
}

/// The cotangent weight of the edge vertex(c) -> vertex(next(c)): half the cotangents at the two
/// corners opposite it, prev(c) in c's face and opposite(prev(c)) across the edge. The other end
/// of the edge adds the same two numbers (a sum of two doubles commutes exactly).
/// \pre the edge is not on a boundary.
inline double cotangent_edge_weight(const Mesh& mesh, std::span<const double> cot, Index c) {
  const Index e = Mesh::prev(c);
  return 0.5 * (cot[e] + cot[mesh.opposite(e)]);
}

/// The mean cotangent edge weight of faces whose corner cotangents sum to `cotangent_sum`, with
/// `edges` edges among them: a boundary edge counts with its one half, as its one face gives it.
inline double mean_cotangent_edge_weight(double cotangent_sum, std::size_t edges) {
  return 0.5 * cotangent_sum / double(edges);
}

// ---- Unknowns -------------------------------------------------------------------------------

/// Every vertex but two fixed ones lo < hi, in vertex order (the fair Morse function's unknowns).
struct TwoFixedVertices {
  Index lo = 0, hi = 0;

  Index vertex_of(Index i) const {
    Index v = i;
    if (v >= lo) ++v;
    if (v >= hi) ++v;
    return v;
  }
  bool is_free(Index v) const { return v != lo && v != hi; }
  Index column(Index v) const { return v - (v > lo) - (v > hi); }
};

/// Unknowns listed in a table: vertex[i] is row i, column[v] the row of vertex v, kInvalid for a
/// fixed vertex.
struct VertexTable {
  std::span<const Index> vertex;
  std::span<const Index> columns;

  Index vertex_of(Index i) const { return vertex[i]; }
  bool is_free(Index v) const { return columns[v] != kInvalid; }
  Index column(Index v) const { return columns[v]; }
};

// ---- Rows -----------------------------------------------------------------------------------
//
// A row walks its vertex's fan itself, in one loop with its accumulators: a fan walk behind a
// callback that captures them measured 10% slower on the Morse system.

/// f(c) for every corner c at `vertex` in swing order from vertex_corner(vertex) (up to the end of
/// a boundary vertex's fan); c's edge is vertex -> vertex(next(c)).
template <class F>
void for_each_fan_corner(const Mesh& mesh, Index vertex, const F& f) {
  const Index start = mesh.vertex_corner(vertex);
  Index c = start;
  do {
    f(c);
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
}

/// How a row lists two edges between the same two vertices (a double edge).
enum class ParallelEdges : std::uint8_t {
  kSeparate,  ///< one entry per edge: a column may repeat (Csr's kernels sum such entries)
  kMerged,    ///< one entry per column, the weights summed in sorted order
};

/// The end of a row: appends the diagonal (row, diagonal), sorts the entries by column and, under
/// ParallelEdges::kMerged, sums the entries of one column (left to right).
inline void finish_dirichlet_row(Index row, double diagonal, ParallelEdges parallel,
                                 std::vector<std::pair<int, double>>& entries) {
  entries.emplace_back(int(row), diagonal);
  std::sort(entries.begin(), entries.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  if (parallel == ParallelEdges::kSeparate) return;
  std::size_t kept = 0;
  for (std::size_t e = 0; e < entries.size(); ++e) {
    if (kept > 0 && entries[e].first == entries[kept - 1].first)
      entries[kept - 1].second += entries[e].second;
    else
      entries[kept++] = entries[e];
  }
  entries.resize(kept);
}

/// Row `row` of a Dirichlet Laplacian: each corner c at its vertex (fan order) is the edge to
/// j = vertex(next(c)) of weight w = weight(c), which adds w to the diagonal and -w to column(j),
/// or, for a fixed j, calls fixed(j, w). entries = (column, value) sorted by column, the diagonal
/// included (finish_dirichlet_row).
template <class Numbering, class Weight, class Fixed>
void dirichlet_row(const Mesh& mesh, const Numbering& unknowns, Index row, const Weight& weight,
                   const Fixed& fixed, ParallelEdges parallel, std::vector<std::pair<int, double>>& entries) {
  entries.clear();
  double diagonal = 0;
  const Index start = mesh.vertex_corner(unknowns.vertex_of(row));
  Index c = start;
  do {
    const Index j = mesh.vertex(Mesh::next(c));
    const double w = weight(c);
    diagonal += w;
    if (unknowns.is_free(j))
      entries.emplace_back(int(unknowns.column(j)), -w);
    else
      fixed(j, w);
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
  finish_dirichlet_row(row, diagonal, parallel, entries);
}

// ---- Systems --------------------------------------------------------------------------------

/// The Dirichlet Laplacian of `rows` unknowns as Csr, rows in parallel, every edge its own entry
/// (ParallelEdges::kSeparate): weight(c) is the weight of the edge vertex(c) -> vertex(next(c)), and
/// rhs[i] the sum over the fixed neighbours j of w fixed_value(j). The same bits for any number of
/// threads. \pre every row's vertex has a fan; rhs.size() == rows.
template <class Numbering, class Weight, class FixedValue>
Csr dirichlet_laplacian(const Mesh& mesh, Index rows, const Numbering& unknowns, const Weight& weight,
                        const FixedValue& fixed_value, std::span<double> rhs) {
  Csr a;
  a.rows = a.cols = int(rows);
  a.offset.resize(std::size_t(rows) + 1);
  a.offset[0] = 0;
  for_rows(rows, [&](std::size_t i) {
    const Index start = mesh.vertex_corner(unknowns.vertex_of(Index(i)));
    int count = 1;
    Index c = start;
    do {
      count += unknowns.is_free(mesh.vertex(Mesh::next(c)));
      c = mesh.swing_next(c);
    } while (c != start && c != kInvalid);
    a.offset[i + 1] = count;
  });
  prefix_sum(a.offset);
  a.column.resize(a.nonzeros());
  a.value.resize(a.nonzeros());
  tbb::parallel_for(tbb::blocked_range<Index>(0, rows, 1024), [&](const tbb::blocked_range<Index>& r) {
    std::vector<std::pair<int, double>> entries;
    for (Index i = r.begin(); i != r.end(); ++i) {
      double b = 0;
      dirichlet_row(
          mesh, unknowns, i, weight, [&](Index j, double w) { b += w * fixed_value(j); },
          ParallelEdges::kSeparate, entries);
      const int o = a.offset[i];
      for (std::size_t k = 0; k < entries.size(); ++k) {
        a.column[o + k] = entries[k].first;
        a.value[o + k] = entries[k].second;
      }
      rhs[i] = b;
    }
  });
  return a;
}

/// The Dirichlet Laplacian of the unknowns appended row by row to `a` (one task's system), double
/// edges merged: weight(c) is the weight of the edge vertex(c) -> vertex(next(c)), and rhs row i the
/// sum over the fixed neighbours j of w fixed_value(j)^T. \pre `a` empty; rhs zero, one row per
/// unknown.
template <class Numbering, class Weight, class FixedValue>
void dirichlet_rows(const Mesh& mesh, const Numbering& unknowns, const Weight& weight,
                    const FixedValue& fixed_value, SparseRows& a, Eigen::MatrixX2d& rhs) {
  const std::size_t m = std::size_t(rhs.rows());
  a.row_start.reserve(m + 1);
  a.column.reserve(7 * m);
  a.value.reserve(7 * m);
  std::vector<std::pair<int, double>> entries;
  for (Index i = 0; i < Index(m); ++i) {
    dirichlet_row(
        mesh, unknowns, i, weight, [&](Index j, double w) { rhs.row(i) += w * fixed_value(j).transpose(); },
        ParallelEdges::kMerged, entries);
    for (const auto& [k, value] : entries) {
      a.column.push_back(k);
      a.value.push_back(value);
    }
    a.row_start.push_back(int(a.column.size()));
  }
}

/// A disk's Tutte system with cotangent weights floored at `floor_fraction` times the faces' mean
/// cotangent edge weight (1 where that mean is not positive): every weight positive, so Tutte's
/// and Floater's theorems hold. `faces` are the disk's faces with `edges` edges among them, `cot`
/// receives their corners' cotangents (under `degenerate`); the rest as in dirichlet_rows().
/// \pre every unknown's fan is inside `faces`.
template <class Numbering, class FixedValue>
void floored_cotangent_rows(const Mesh& mesh, std::span<const Index> faces, std::size_t edges,
                            DegenerateCorner degenerate, double floor_fraction, const Numbering& unknowns,
                            const FixedValue& fixed_value, std::span<double> cot, SparseRows& a,
                            Eigen::MatrixX2d& rhs) {
  const double mean = mean_cotangent_edge_weight(face_cotangents(mesh, faces, degenerate, cot), edges);
  const double floor = floor_fraction * (std::isfinite(mean) && mean > 0 ? mean : 1.0);
  const auto weight = [&](Index c) { return std::max(cotangent_edge_weight(mesh, cot, c), floor); };
  dirichlet_rows(mesh, unknowns, weight, fixed_value, a, rhs);
}

/// The Dirichlet Laplacian of a graph given by its weighted edges (a, b, w), a != b: the vertices
/// from `first_free` on are free (vertex v is row v - first_free of `size` rows), those below are
/// fixed and fixed(row, v, w) takes the share of an edge from a free row to fixed vertex v. Entries
/// in edge order, a's row before b's, duplicates summed in that order by Eigen's setFromTriplets.
template <class Fixed>
Eigen::SparseMatrix<double> graph_dirichlet_laplacian(Index size, Index first_free,
                                                      std::span<const std::tuple<Index, Index, double>> edges,
                                                      const Fixed& fixed) {
  std::vector<Eigen::Triplet<double>> entries;
  const auto add = [&](Index row, Index col, double w) {
    if (row < first_free) return;
    entries.emplace_back(row - first_free, row - first_free, w);
    if (col < first_free)
      fixed(row - first_free, col, w);
    else
      entries.emplace_back(row - first_free, col - first_free, -w);
  };
  for (const auto& [a, b, w] : edges) {
    add(a, b, w);
    add(b, a, w);
  }
  Eigen::SparseMatrix<double> laplacian(size, size);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  return laplacian;
}

}  // namespace genusmap::numeric
