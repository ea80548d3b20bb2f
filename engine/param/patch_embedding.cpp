#include "patch_embedding.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "cotangent.h"
#include "csr.h"
#include "errors.h"
#include "laplacian.h"
#include "portable_math.h"
#include "sparse_cholesky.h"

namespace genusmap {

namespace {

/// Floor of a mean-value weight as a fraction of the mean weight of its row. Mean-value weights
/// are positive on every non-degenerate triangle; the floor only catches zero-area triangles
/// (and a zero-length edge), whose weights would be 0 or not finite.
constexpr double kMeanValueWeightFloor = 1e-6;

/// Largest accepted residual |A x - b| of a solve, relative to max(|b|, |diag(A)| |x|).
constexpr double kMaxRelativeResidual = 1e-9;

std::string patch_name(std::size_t p) { return "patch " + std::to_string(p); }

bool is_interior(const BasePartition& partition, Index v) {
  return partition.vertex_corner[v] == kInvalid && partition.vertex_side[v] == kInvalid;
}

/// The domain point of corner or side vertex v on the boundary of `patch`, or nothing when v is
/// not on it. A linear search over the patch's n corners or sides: n is small, and a vertex of a
/// side the patch traverses twice could not be placed anyway (such a patch is not a disk).
std::optional<Eigen::Vector2d> boundary_uv(const BasePartition& partition, const BasePatch& patch, Index v) {
  const std::size_t n = patch.corners.size();
  if (const Index corner = partition.vertex_corner[v]; corner != kInvalid) {
    for (std::size_t k = 0; k < n; ++k)
      if (patch.corners[k] == corner) return patch_boundary_point(n, k, 0.0);
    return std::nullopt;
  }
  if (const Index side = partition.vertex_side[v]; side != kInvalid) {
    for (std::size_t k = 0; k < n; ++k)
      if (patch.sides[k] == side) {
        const double param = partition.vertex_param[v];
        return patch_boundary_point(n, k, patch.side_forward[k] ? param : 1 - param);
      }
  }
  return std::nullopt;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// One Tutte system: rows of the interior vertices (columns sorted) and the fixed boundary's
/// contribution to the right-hand side.
struct TutteSystem {
  numeric::SparseRows matrix;
  Eigen::MatrixX2d rhs;
};

/// Everything one patch needs while it is embedded; one per task, so patches never share state
/// except the per-vertex and per-corner arrays, where each writes only its own entries.
class PatchEmbedder {
public:
  PatchEmbedder(const Mesh& mesh, const BasePartition& partition, std::size_t p, std::span<Index> local,
                std::span<double> corner_value)
      : mesh_(mesh),
        partition_(partition),
        p_(p),
        patch_(partition.patches[p]),
        local_(local),
        corner_value_(corner_value) {}

  /// Checks the patch and numbers its interior vertices (local_, interior_).
  /// \throw TopologyError when the patch is not a disk bounded by its sides.
  void gather();
  PatchEmbedding embed(PatchWeights first);

private:
  [[noreturn]] void fail(const std::string& why) const { throw TopologyError(patch_name(p_) + " " + why); }
  Eigen::Vector2d fixed_uv(Index v) const { return *boundary_uv(partition_, patch_, v); }
  /// Renumbers the interior vertices in nested-dissection order (the factorisation's tree_).
  void number_interior();
  TutteSystem assemble(PatchWeights weights);
  /// Solves the system; false when the factorisation fails or the residual is not small.
  bool solve(PatchWeights weights, Eigen::MatrixX2d& uv);
  PatchEmbedding measure(PatchWeights weights, const Eigen::MatrixX2d& uv) const;

  const Mesh& mesh_;
  const BasePartition& partition_;
  std::size_t p_;
  const BasePatch& patch_;
  std::span<Index> local_;          // #V: local index of an interior vertex
  std::span<double> corner_value_;  // 3 #F: per-corner cot or tan(angle / 2) of this patch's faces
  std::vector<Index> interior_;     // local index -> mesh vertex
  numeric::DissectionTree tree_;
  std::size_t boundary_count_ = 0;
  std::size_t edge_count_ = 0;
};

void PatchEmbedder::gather() {
  const std::size_t n = patch_.corners.size();
  if (n == 0) fail("has no corners");
  if (patch_.sides.size() != n || patch_.side_forward.size() != n)
    fail("has " + std::to_string(n) + " corners but " + std::to_string(patch_.sides.size()) + " sides");
  std::size_t expected = n;
  for (const Index side : patch_.sides) {
    assert(side < partition_.sides.size() && partition_.sides[side].vertices.size() >= 2);
    expected += partition_.sides[side].vertices.size() - 2;
  }

  // Read-only pass first: once it passes, every interior vertex of the patch has all its faces in
  // the patch, so the writes to local_ below touch entries no other patch writes.
  std::vector<Index> boundary;
  std::size_t boundary_edges = 0;
  for (const Index f : patch_.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index v = mesh_.vertex(c);
      if (!is_interior(partition_, v)) {
        if (!boundary_uv(partition_, patch_, v))
          fail("is not bounded by its sides: its face " + std::to_string(f) + " touches vertex " +
               std::to_string(v) + ", a corner or side vertex of another patch");
        boundary.push_back(v);
      }
      const Index o = mesh_.opposite(c);
      if (o == kInvalid || partition_.face_patch[Mesh::face(o)] != p_) {
        ++boundary_edges;
        for (const Index end : {mesh_.vertex(Mesh::next(c)), mesh_.vertex(Mesh::prev(c))})
          if (is_interior(partition_, end))
            fail("is not bounded by its sides: vertex " + std::to_string(end) +
                 " is on its boundary but on none of its sides");
      }
    }
  std::sort(boundary.begin(), boundary.end());
  boundary_count_ = std::size_t(std::unique(boundary.begin(), boundary.end()) - boundary.begin());

  for (const Index f : patch_.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index v = mesh_.vertex(c);
      if (is_interior(partition_, v) && local_[v] == kInvalid) {
        local_[v] = Index(interior_.size());
        interior_.push_back(v);
      }
    }

  // 3 F = 2 E - B for the patch's faces, B its boundary edges.
  const std::size_t faces = patch_.faces.size();
  edge_count_ = (3 * faces + boundary_edges) / 2;
  const long long euler =
      (long long)(interior_.size() + boundary_count_) - (long long)edge_count_ + (long long)faces;
  if (euler != 1)
    fail("is not a disk: its faces have Euler characteristic " + std::to_string(euler) + " (a disk has 1)");
  if (boundary_count_ != expected || boundary_edges != expected)
    fail("is not bounded by its sides: " + std::to_string(expected) + " corner and side vertices, " +
         std::to_string(boundary_count_) + " of them on its faces, " + std::to_string(boundary_edges) +
         " boundary edges");
  number_interior();
}

void PatchEmbedder::number_interior() {
  std::vector<int> start{0}, neighbour;
  start.reserve(interior_.size() + 1);
  neighbour.reserve(6 * interior_.size());
  for (const Index v : interior_) {
    const Index first = mesh_.vertex_corner(v);
    Index c = first;
    do {
      if (const Index j = mesh_.vertex(Mesh::next(c)); local_[j] != kInvalid)
        neighbour.push_back(int(local_[j]));
      c = mesh_.swing_next(c);
    } while (c != first && c != kInvalid);
    start.push_back(int(neighbour.size()));
  }
  tree_ = numeric::nested_dissection(start, neighbour);
  std::vector<Index> renumbered(interior_.size());
  for (std::size_t k = 0; k < renumbered.size(); ++k) {
    renumbered[k] = interior_[tree_.order[k]];
    local_[renumbered[k]] = Index(k);
  }
  interior_ = std::move(renumbered);
}

TutteSystem PatchEmbedder::assemble(PatchWeights weights) {
  const Index m = Index(interior_.size());
  TutteSystem system;
  system.rhs = Eigen::MatrixX2d::Zero(m, 2);
  const numeric::VertexTable unknowns{interior_, local_};
  const auto fixed = [&](Index v) { return fixed_uv(v); };
  if (weights == PatchWeights::kCotangent) {
    numeric::floored_cotangent_rows(mesh_, patch_.faces, edge_count_, numeric::DegenerateCorner::kZero,
                                    kCotangentWeightFloor, unknowns, fixed, corner_value_, system.matrix,
                                    system.rhs);
    return system;
  }
  for (const Index f : patch_.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) corner_value_[c] = numeric::corner_half_tangent(mesh_, c);
  // Floater's weight of the edge v -> j: the half tangents of the two angles at v beside it over
  // its length, floored at a fraction of the mean of v's row.
  const auto mean_value = [&](Index c) {
    const Index v = mesh_.vertex(c), j = mesh_.vertex(Mesh::next(c));
    const double length = (mesh_.position(j) - mesh_.position(v)).norm();
    const double w = (corner_value_[c] + corner_value_[mesh_.swing_next(c)]) / length;
    return std::isfinite(w) ? w : 0.0;
  };
  std::vector<double> row_floor(m);
  for (Index i = 0; i < m; ++i) {
    double mean = 0;
    std::size_t count = 0;
    numeric::for_each_fan_corner(mesh_, interior_[i], [&](Index c) {
      mean += mean_value(c);
      ++count;
    });
    mean /= double(count);
    row_floor[i] = kMeanValueWeightFloor * (std::isfinite(mean) && mean > 0 ? mean : 1.0);
  }
  const auto weight = [&](Index c) { return std::max(mean_value(c), row_floor[local_[mesh_.vertex(c)]]); };
  numeric::dirichlet_rows(mesh_, unknowns, weight, fixed, system.matrix, system.rhs);
  return system;
}

bool PatchEmbedder::solve(PatchWeights weights, Eigen::MatrixX2d& uv) {
  if (interior_.empty()) {
    uv.resize(0, 2);
    return true;
  }
  const TutteSystem system = assemble(weights);
  if (weights == PatchWeights::kCotangent) {
    // Symmetric, and positive definite: every interior vertex reaches the fixed boundary through
    // positive weights (the patch is connected).
    numeric::MultifrontalCholesky solver;
    if (!solver.factorize(system.matrix, tree_)) return false;
    uv = system.rhs;
    solver.solve(uv);
  } else {
    const Eigen::SparseMatrix<double> matrix = system.matrix.eigen();
    Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> solver;
    solver.analyzePattern(matrix);
    solver.factorize(matrix);
    if (solver.info() != Eigen::Success) return false;
    uv = solver.solve(system.rhs);
  }
  if (!uv.allFinite()) return false;
  // A backward-stable solve leaves a residual near rounding; anything larger is a failed solve.
  double residual = 0, scale = system.rhs.cwiseAbs().maxCoeff();
  const numeric::SparseRows& a = system.matrix;
  for (std::size_t i = 0; i + 1 < a.row_start.size(); ++i) {
    Eigen::RowVector2d r = -system.rhs.row(i);
    for (int e = a.row_start[i]; e < a.row_start[i + 1]; ++e) {
      r += a.value[e] * uv.row(a.column[e]);
      if (a.column[e] == int(i))
        scale = std::max(scale, std::abs(a.value[e]) * uv.row(i).cwiseAbs().maxCoeff());
    }
    residual = std::max(residual, r.cwiseAbs().maxCoeff());
  }
  return residual <= kMaxRelativeResidual * scale;
}

PatchEmbedding PatchEmbedder::measure(PatchWeights weights, const Eigen::MatrixX2d& uv) const {
  PatchEmbedding result;
  result.weights = weights;
  result.interior_vertices = interior_.size();
  result.boundary_vertices = boundary_count_;
  result.corner_uv.resize(3 * patch_.faces.size());
  result.min_area = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < patch_.faces.size(); ++t) {
    const Index f = patch_.faces[t];
    for (Index k = 0; k < 3; ++k) {
      const Index v = mesh_.vertex(3 * f + k);
      result.corner_uv[3 * t + k] =
          local_[v] != kInvalid ? Eigen::Vector2d(uv.row(local_[v]).transpose()) : fixed_uv(v);
    }
    const Eigen::Vector2d& a = result.corner_uv[3 * t];
    const double area = 0.5 * cross2(result.corner_uv[3 * t + 1] - a, result.corner_uv[3 * t + 2] - a);
    if (!(area > 0)) ++result.flipped;
    result.min_area =
        std::min(result.min_area, std::isnan(area) ? -std::numeric_limits<double>::infinity() : area);
  }
  if (patch_.faces.empty()) result.min_area = 0;
  return result;
}

PatchEmbedding PatchEmbedder::embed(PatchWeights first) {
  const auto attempt = [&](PatchWeights weights) {
    Eigen::MatrixX2d uv;
    if (!solve(weights, uv)) {
      PatchEmbedding failed;
      failed.weights = weights;
      failed.flipped = patch_.faces.size() + 1;  // worse than any solve
      return std::pair{failed, uv};
    }
    return std::pair{measure(weights, uv), uv};
  };
  auto [best, uv] = attempt(first);
  if (best.flipped > 0 && first == PatchWeights::kCotangent) {
    auto [other, other_uv] = attempt(PatchWeights::kMeanValue);
    if (other.flipped < best.flipped) {
      best = std::move(other);
      uv = std::move(other_uv);
    }
  }
  if (best.flipped > patch_.faces.size()) fail("cannot be embedded: the Tutte system could not be solved");
  return best;
}

}  // namespace

Eigen::Vector2d patch_boundary_point(std::size_t corner_count, std::size_t k, double param) {
  assert(corner_count > 0 && k < corner_count);
  const double angle = std::numbers::pi + 2 * std::numbers::pi * (double(k) + param) / double(corner_count);
  return {portable::cos(angle), portable::sin(angle)};
}

MeshEmbedding embed_patches(const Mesh& mesh, const BasePartition& partition) {
  return embed_patches(mesh, partition, PatchWeights::kCotangent);
}

MeshEmbedding embed_patches(const Mesh& mesh, const BasePartition& partition, PatchWeights first) {
  const auto start = std::chrono::steady_clock::now();
  assert(mesh.has_corner_table());
  assert(partition.face_patch.size() == mesh.num_faces());
  assert(partition.vertex_corner.size() == mesh.num_vertices() &&
         partition.vertex_side.size() == mesh.num_vertices() &&
         partition.vertex_param.size() == mesh.num_vertices());

  const std::size_t patches = partition.patches.size();
  const Index num_vertices = mesh.num_vertices();
  MeshEmbedding result;
  result.patches.resize(patches);
  result.vertex_patch.assign(num_vertices, kInvalid);
  result.vertex_uv.assign(num_vertices, Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<Index> local(num_vertices, kInvalid);
  std::vector<double> corner_value(mesh.num_corners());
  std::vector<std::string> errors(patches);

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, patches, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t p = r.begin(); p != r.end(); ++p) {
                        PatchEmbedder embedder(mesh, partition, p, local, corner_value);
                        try {
                          embedder.gather();
                          result.patches[p] = embedder.embed(first);
                        } catch (const TopologyError& e) {
                          errors[p] = e.what();
                          continue;
                        }
                        // Interior vertices belong to this patch alone; corner_uv holds their points.
                        const PatchEmbedding& embedding = result.patches[p];
                        const BasePatch& patch = partition.patches[p];
                        for (std::size_t t = 0; t < patch.faces.size(); ++t)
                          for (Index k = 0; k < 3; ++k) {
                            const Index v = mesh.vertex(3 * patch.faces[t] + k);
                            if (local[v] != kInvalid) {
                              result.vertex_patch[v] = Index(p);
                              result.vertex_uv[v] = embedding.corner_uv[3 * t + k];
                            }
                          }
                      }
                    });
  // Reported in patch order, so the message does not depend on scheduling.
  for (const std::string& error : errors)
    if (!error.empty()) throw TopologyError(error);

  // Boundary vertices go home to the lowest-numbered patch whose sides hold them.
  for (std::size_t p = 0; p < patches; ++p) {
    const BasePatch& patch = partition.patches[p];
    const auto home = [&](Index v) {
      if (result.vertex_patch[v] != kInvalid) return;
      result.vertex_patch[v] = Index(p);
      result.vertex_uv[v] = *boundary_uv(partition, patch, v);
    };
    for (std::size_t k = 0; k < patch.corners.size(); ++k) {
      home(partition.corner_vertex[patch.corners[k]]);
      const std::vector<Index>& side = partition.sides[patch.sides[k]].vertices;
      for (std::size_t i = 1; i + 1 < side.size(); ++i) home(side[i]);
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

Eigen::Vector2d domain_uv(const BasePartition& partition, const MeshEmbedding& embedding, Index vertex,
                          Index patch) {
  assert(patch < partition.patches.size() && vertex < partition.vertex_corner.size());
  if (is_interior(partition, vertex)) {
    assert(embedding.vertex_patch[vertex] == patch);
    return embedding.vertex_uv[vertex];
  }
  const std::optional<Eigen::Vector2d> uv = boundary_uv(partition, partition.patches[patch], vertex);
  assert(uv && "the vertex is not on the patch's boundary");
  return *uv;
}

double symmetric_dirichlet(const Eigen::Vector3d& a0, const Eigen::Vector3d& b0, const Eigen::Vector3d& c0,
                           const Eigen::Vector3d& a1, const Eigen::Vector3d& b1, const Eigen::Vector3d& c1) {
  // Each triangle in its own orthonormal frame: a at the origin, b on the first axis, c above it.
  // Columns are the images of b - a and c - a.
  const auto frame = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const Eigen::Vector3d e1 = b - a, e2 = c - a;
    const double length = e1.norm();
    const double twice_area = e1.cross(e2).norm();
    Eigen::Matrix2d local;
    local << length, e1.dot(e2) / length, 0, twice_area / length;
    return std::pair{local, twice_area};
  };
  const auto [from, area0] = frame(a0, b0, c0);
  const auto [to, area1] = frame(a1, b1, c1);
  if (!(area0 > 0) || !(area1 > 0) || !std::isfinite(area0) || !std::isfinite(area1))
    return std::numeric_limits<double>::infinity();
  const Eigen::Matrix2d jacobian = to * from.inverse();
  const double det = jacobian.determinant();
  // The inverse of a 2 x 2 matrix is its adjugate over the determinant, same Frobenius norm.
  const double norm2 = jacobian.squaredNorm();
  return norm2 + norm2 / (det * det);
}

}  // namespace genusmap
