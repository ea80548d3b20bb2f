#include "embedding_optimization.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

namespace genusmap {

namespace {

bool is_interior(const BasePartition& partition, Index v) {
  return partition.vertex_corner[v] == kInvalid && partition.vertex_side[v] == kInvalid;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// A face's reference triangle in its plane as the edge matrix [q1 - q0, q2 - q0] (counter-
/// clockwise), its longest edge on the first axis; the height floored at kReferenceHeightFloor
/// times that edge. `fallback` is the edge of the equilateral reference of a face whose corners
/// coincide. Sets `degenerate` when the shape was changed.
Eigen::Matrix2d reference_edges(const std::array<Eigen::Vector3d, 3>& p, double fallback, bool& degenerate) {
  std::array<double, 3> length{};
  for (int k = 0; k < 3; ++k) length[k] = (p[(k + 1) % 3] - p[k]).norm();  // edge k: corner k -> k + 1
  const int i = int(std::max_element(length.begin(), length.end()) - length.begin());
  const double base = length[i];
  std::array<Eigen::Vector2d, 3> q;
  degenerate = false;
  if (!(base > 0) || !std::isfinite(base)) {
    degenerate = true;
    const double h = fallback * std::sqrt(3.0) / 2;
    q[i] = {0, 0};
    q[(i + 1) % 3] = {fallback, 0};
    q[(i + 2) % 3] = {fallback / 2, h};
  } else {
    const Eigen::Vector3d axis = (p[(i + 1) % 3] - p[i]) / base, apex = p[(i + 2) % 3] - p[i];
    const double along = apex.dot(axis);
    double height = (apex - along * axis).norm();
    if (!(height >= kReferenceHeightFloor * base)) {
      degenerate = true;
      height = kReferenceHeightFloor * base;
    }
    // Corners i, i + 1, i + 2 are the face's cyclic order, so the apex above the base keeps it
    // counter-clockwise.
    q[i] = {0, 0};
    q[(i + 1) % 3] = {base, 0};
    q[(i + 2) % 3] = {along, height};
  }
  Eigen::Matrix2d g;
  g.col(0) = q[1] - q[0];
  g.col(1) = q[2] - q[0];
  return g;
}

/// Flipped faces and the smallest signed area, as embed_patches counts them.
void measure_faces(PatchEmbedding& e) {
  e.flipped = 0;
  e.min_area = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; 3 * t < e.corner_uv.size(); ++t) {
    const Eigen::Vector2d& a = e.corner_uv[3 * t];
    const double area = 0.5 * cross2(e.corner_uv[3 * t + 1] - a, e.corner_uv[3 * t + 2] - a);
    if (!(area > 0)) ++e.flipped;
    e.min_area = std::min(e.min_area, std::isnan(area) ? -std::numeric_limits<double>::infinity() : area);
  }
  if (e.corner_uv.empty()) e.min_area = 0;
}

}  // namespace

double PatchDistortionProblem::mean_energy(const numeric::SymmetricDirichletSolver& solver) const {
  double total = 0;
  for (const double w : weight) total += w;
  return total > 0 ? solver.energy(uv, terms()) / total : 0.0;
}

PatchDistortionProblem patch_distortion_problem(const Mesh& mesh, const BasePartition& partition,
                                                const MeshEmbedding& embedding, std::size_t p) {
  const BasePatch& patch = partition.patches[p];
  const PatchEmbedding& e = embedding.patches[p];
  assert(e.corner_uv.size() == 3 * patch.faces.size());
  PatchDistortionProblem problem;

  // Local ids: interior vertices first (ascending), then the boundary (ascending).
  std::vector<Index> all;
  all.reserve(3 * patch.faces.size());
  for (const Index f : patch.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) all.push_back(mesh.vertex(c));
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  std::vector<Index> local(all.size());
  for (const bool interior : {true, false})
    for (std::size_t i = 0; i < all.size(); ++i)
      if (is_interior(partition, all[i]) == interior) {
        local[i] = Index(problem.vertex.size());
        problem.vertex.push_back(all[i]);
      }
  problem.free_vertices =
      Index(std::count_if(all.begin(), all.end(), [&](Index v) { return is_interior(partition, v); }));
  const auto local_of = [&](Index v) {
    return local[std::lower_bound(all.begin(), all.end(), v) - all.begin()];
  };

  const std::size_t faces = patch.faces.size();
  problem.triangles.resize(3 * faces);
  problem.uv.assign(problem.vertex.size(), Eigen::Vector2d::Zero());
  double edge_sum = 0, domain_area = 0;
  std::size_t edge_count = 0;
  for (std::size_t t = 0; t < faces; ++t) {
    for (Index k = 0; k < 3; ++k) {
      const Index l = local_of(mesh.vertex(3 * patch.faces[t] + k));
      problem.triangles[3 * t + k] = l;
      problem.uv[l] = e.corner_uv[3 * t + k];
      const double length = (mesh.position(mesh.vertex(3 * patch.faces[t] + (k + 1) % 3)) -
                             mesh.position(mesh.vertex(3 * patch.faces[t] + k)))
                                .norm();
      if (length > 0 && std::isfinite(length)) {
        edge_sum += length;
        ++edge_count;
      }
    }
    const Eigen::Vector2d& a = e.corner_uv[3 * t];
    domain_area += 0.5 * cross2(e.corner_uv[3 * t + 1] - a, e.corner_uv[3 * t + 2] - a);
  }
  const double fallback = edge_count > 0 ? edge_sum / double(edge_count) : 1.0;

  problem.reference_inverse.resize(faces);
  problem.weight.resize(faces);
  std::vector<Eigen::Matrix2d> reference(faces);
  double area = 0;
  for (std::size_t t = 0; t < faces; ++t) {
    std::array<Eigen::Vector3d, 3> corner;
    for (Index k = 0; k < 3; ++k) corner[k] = mesh.position(mesh.vertex(3 * patch.faces[t] + k));
    bool degenerate = false;
    reference[t] = reference_edges(corner, fallback, degenerate);
    problem.degenerate_faces += degenerate;
    area += problem.weight[t] = 0.5 * reference[t].determinant();
  }
  // Lengths times `scale` give the 3-D patch the domain polygon's area: energy 4 is an isometry.
  problem.scale = area > 0 && domain_area > 0 ? std::sqrt(domain_area / area) : 1.0;
  for (std::size_t t = 0; t < faces; ++t) {
    problem.reference_inverse[t] = (problem.scale * reference[t]).inverse();
    problem.weight[t] *= problem.scale * problem.scale;
  }
  return problem;
}

void optimize_embedding(const Mesh& mesh, const BasePartition& partition, MeshEmbedding& embedding,
                        const EmbeddingOptimizationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t patches = partition.patches.size();
  assert(embedding.patches.size() == patches);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, patches, 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
          PatchEmbedding& e = embedding.patches[p];
          PatchDistortionProblem problem = patch_distortion_problem(mesh, partition, embedding, p);
          e.degenerate_faces = problem.degenerate_faces;
          e.optimization_iterations = 0;
          numeric::SymmetricDirichletSolver solver(problem.triangles, Index(problem.vertex.size()),
                                                   problem.free_vertices);
          double total = 0;
          for (const double w : problem.weight) total += w;
          double energy = solver.energy(problem.uv, problem.terms());
          e.tutte_energy = e.energy = total > 0 ? energy / total : 0.0;
          if (!std::isfinite(energy) || problem.free_vertices == 0) continue;
          int coupled = 0;
          for (int it = 0; it < options.max_iterations; ++it) {
            const bool couple =
                coupled < options.max_coupled_iterations && energy > options.coupled_above * total;
            coupled += couple;
            const numeric::SymmetricDirichletSolver::Step step = solver.iterate(
                problem.uv, problem.terms(),
                couple ? numeric::SlimCoupling::kAnisotropic : numeric::SlimCoupling::kIsotropic);
            if (!step.moved) break;
            ++e.optimization_iterations;
            const double decrease = (energy - step.energy_after) / energy;
            energy = step.energy_after;
            if (decrease < options.min_relative_decrease) break;
          }
          e.energy = energy / total;
          // Write back: only interior points moved.
          const BasePatch& patch = partition.patches[p];
          for (std::size_t t = 0; t < patch.faces.size(); ++t)
            for (Index k = 0; k < 3; ++k) {
              const Index l = problem.triangles[3 * t + k];
              if (l < problem.free_vertices) e.corner_uv[3 * t + k] = problem.uv[l];
            }
          for (Index l = 0; l < problem.free_vertices; ++l)
            embedding.vertex_uv[problem.vertex[l]] = problem.uv[l];
          measure_faces(e);
        }
      });
  embedding.optimization_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace genusmap
