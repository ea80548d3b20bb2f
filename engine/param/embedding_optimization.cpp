#include "embedding_optimization.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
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

namespace {

struct ScheduleResult {
  int iterations = 0;
  double energy = 0;  ///< the sum after the last step, with that step's terms
};

/// The steps of `schedule` from uv (energy: the sum at uv, finite). terms_at(it) gives the terms
/// of step it (renewed by the composite map, fixed for an embedding); their weights sum to the
/// same total every time.
template <class TermsAt>
ScheduleResult run_schedule(numeric::SymmetricDirichletSolver& solver, std::span<Eigen::Vector2d> uv,
                            const SlimSchedule& schedule, double energy, const TermsAt& terms_at) {
  ScheduleResult result;
  result.energy = energy;
  int coupled = 0, isotropic = 0;
  for (int it = 0; it < schedule.max_iterations; ++it) {
    const numeric::DistortionTerms terms = terms_at(it);
    double total = 0;
    for (const double w : terms.weight) total += w;
    if (it > 0) energy = solver.energy(uv, terms);
    const bool couple = coupled < schedule.max_coupled_iterations && energy > schedule.coupled_above * total;
    numeric::SymmetricDirichletSolver::Hessian hessian = numeric::SymmetricDirichletSolver::Hessian::kNew;
    if (couple) {
      ++coupled;
    } else if (isotropic++ % std::max(schedule.refactor_every, 1) != 0) {
      hessian = numeric::SymmetricDirichletSolver::Hessian::kReuse;
    }
    const auto coupling = couple ? numeric::SlimCoupling::kAnisotropic : numeric::SlimCoupling::kIsotropic;
    numeric::SymmetricDirichletSolver::Step step = solver.iterate(uv, terms, coupling, hessian);
    if (!step.moved) {
      // A reused Hessian may be too stale, and either proxy can lose its direction to rounding
      // where energies reach 1e10: the other proxy, freshly assembled, before giving up.
      step = solver.iterate(uv, terms,
                            couple ? numeric::SlimCoupling::kIsotropic : numeric::SlimCoupling::kAnisotropic);
    }
    if (!step.moved) break;
    ++result.iterations;
    result.energy = step.energy_after;
    if ((step.energy_before - step.energy_after) / step.energy_before < schedule.min_relative_decrease) break;
  }
  return result;
}

}  // namespace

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
          double total = 0;
          for (const double w : problem.weight) total += w;
          double energy = numeric::distortion_energy(problem.triangles, problem.uv, problem.terms());
          e.tutte_energy = e.energy = total > 0 ? energy / total : 0.0;
          if (!std::isfinite(energy) || problem.free_vertices == 0 || !(e.tutte_energy > options.run_above))
            continue;
          numeric::SymmetricDirichletSolver solver(problem.triangles, Index(problem.vertex.size()),
                                                   problem.free_vertices);
          const ScheduleResult run = run_schedule(solver, problem.uv, options.schedule, energy,
                                                  [&](int) { return problem.terms(); });
          e.optimization_iterations = run.iterations;
          energy = run.energy;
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

namespace {

/// Area of a mesh's faces off its scaffold (regularised reference areas, as the energies use).
double surface_area(const ParameterizedMesh& m) {
  const Mesh& mesh = m.mesh();
  double area = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    if (m.reduction.scaffold_face[f]) continue;
    std::array<Eigen::Vector3d, 3> corner;
    for (Index k = 0; k < 3; ++k) corner[k] = mesh.position(mesh.vertex(3 * f + k));
    bool degenerate = false;
    area += 0.5 * reference_edges(corner, 0.0, degenerate).determinant();
  }
  return area;
}

/// The source side of one patch, fixed while the target moves: per face the inverse of its
/// embedding's Jacobian (domain -> its 3-D triangle), its domain centroid and its area.
struct SourcePatch {
  std::vector<Index> triangles;     // local ids, as the patch's problem numbers them
  std::vector<Eigen::Vector2d> uv;  // per local vertex
  std::vector<Eigen::Matrix2d> inverse_jacobian;
  std::vector<Eigen::Vector2d> centroid;
  std::vector<double> area;
  std::vector<char> scaffold;
};

SourcePatch source_patch(const ParameterizedMesh& source, std::size_t p) {
  const PatchDistortionProblem problem =
      patch_distortion_problem(source.mesh(), source.partition, source.embedding, p);
  SourcePatch out;
  out.triangles = problem.triangles;
  out.uv = problem.uv;
  const std::size_t faces = problem.weight.size();
  out.inverse_jacobian.resize(faces);
  out.centroid.resize(faces);
  out.area.resize(faces);
  out.scaffold.resize(faces);
  const double scale2 = problem.scale * problem.scale;
  for (std::size_t t = 0; t < faces; ++t) {
    const Eigen::Vector2d& a = problem.uv[problem.triangles[3 * t]];
    const Eigen::Vector2d& b = problem.uv[problem.triangles[3 * t + 1]];
    const Eigen::Vector2d& c = problem.uv[problem.triangles[3 * t + 2]];
    Eigen::Matrix2d d;
    d.col(0) = b - a;
    d.col(1) = c - a;
    // reference_inverse is (scale G)^-1, G the face's 3-D edges in its plane: G D^-1 maps the
    // domain triangle onto the 3-D one.
    out.inverse_jacobian[t] = (problem.scale * d * problem.reference_inverse[t]).inverse();
    out.centroid[t] = (a + b + c) / 3;
    out.area[t] = problem.weight[t] / scale2;
    out.scaffold[t] = source.reduction.scaffold_face[source.partition.patches[p].faces[t]];
  }
  return out;
}

/// An estimate of patch p's composite energy from at most kEstimateSamples target faces (every
/// k-th, off both scaffolds), each at its domain centroid: whether the patch is worth the steps.
constexpr std::size_t kEstimateSamples = 2048;

double composite_estimate(const ParameterizedMesh& source, const ParameterizedMesh& target, std::size_t p,
                          double sigma) {
  const BasePatch& patch = target.partition.patches[p];
  const std::vector<Eigen::Vector2d>& uv = target.embedding.patches[p].corner_uv;
  const std::vector<Eigen::Vector2d>& source_uv = source.embedding.patches[p].corner_uv;
  const std::vector<Index>& source_faces = source.partition.patches[p].faces;
  const auto corners = [](const Mesh& mesh, Index f) {
    std::array<Eigen::Vector3d, 3> c;
    for (Index k = 0; k < 3; ++k) c[k] = mesh.position(mesh.vertex(3 * f + k));
    return c;
  };
  const auto domain_edges = [](const std::vector<Eigen::Vector2d>& c, std::size_t t) {
    Eigen::Matrix2d d;
    d.col(0) = c[3 * t + 1] - c[3 * t];
    d.col(1) = c[3 * t + 2] - c[3 * t];
    return d;
  };
  const std::size_t stride = std::max<std::size_t>(1, patch.faces.size() / kEstimateSamples);
  double sum = 0, total = 0;
  for (std::size_t t = 0; t < patch.faces.size(); t += stride) {
    if (target.reduction.scaffold_face[patch.faces[t]]) continue;
    const Eigen::Vector2d centroid = (uv[3 * t] + uv[3 * t + 1] + uv[3 * t + 2]) / 3;
    const Index g = source.locators[p].locate(centroid).triangle;
    if (g == kInvalid || source.reduction.scaffold_face[source_faces[g]]) continue;
    bool degenerate = false;
    const Eigen::Matrix2d reference =
        sigma * reference_edges(corners(target.mesh(), patch.faces[t]), 0.0, degenerate);
    const Eigen::Matrix2d source_reference =
        reference_edges(corners(source.mesh(), source_faces[g]), 0.0, degenerate);
    const double w = 0.5 * reference.determinant();
    if (!(w > 0) || !(source_reference.determinant() > 0)) continue;
    const Eigen::Matrix2d k =
        source_reference * domain_edges(source_uv, g).inverse() * domain_edges(uv, t) * reference.inverse();
    sum += w * numeric::symmetric_dirichlet(k);
    total += w;
  }
  return total > 0 ? sum / total : 0.0;
}

/// Point location by walking: from a start triangle, across the edge the point lies beyond, until
/// a triangle holds it. After a small step of the target's points a sample's triangle is its old
/// one or a close neighbour, so a walk costs a few orientation tests where a fresh hierarchy would
/// cost a build and a descent. A walk in a triangulation that is not Delaunay can circle: past
/// kMaxWalk steps the caller falls back to a TriangleLocator2.
class TriangleWalk {
public:
  TriangleWalk() = default;
  /// triangles: 3 local vertex ids per face of a disk (counter-clockwise); must outlive the walk.
  explicit TriangleWalk(std::span<const Index> triangles) : triangles_(triangles) {
    const std::size_t faces = triangles.size() / 3;
    std::vector<std::pair<std::pair<Index, Index>, Index>> edges;  // (from, to) -> corner opposite
    edges.reserve(3 * faces);
    for (std::size_t f = 0; f < faces; ++f)
      for (Index k = 0; k < 3; ++k)
        edges.push_back({{triangles[3 * f + (k + 1) % 3], triangles[3 * f + (k + 2) % 3]}, Index(3 * f + k)});
    std::sort(edges.begin(), edges.end());
    across_.assign(3 * faces, kInvalid);
    for (const auto& [edge, corner] : edges) {
      const auto it = std::lower_bound(edges.begin(), edges.end(),
                                       std::pair{std::pair{edge.second, edge.first}, Index(0)});
      if (it != edges.end() && it->first == std::pair{edge.second, edge.first})
        across_[corner] = it->second / 3;
    }
  }

  /// The triangle of `uv` holding q, walking from `start`; kInvalid after kMaxWalk steps. A point
  /// outside every triangle stops at the boundary triangle the walk leaves by.
  Index locate(std::span<const Eigen::Vector2d> uv, const Eigen::Vector2d& q, Index start) const {
    Index t = start;
    for (int step = 0; step < kMaxWalk; ++step) {
      // Cross the edge q is farthest beyond (relative to the edge's length), or stop inside.
      Index next = kInvalid;
      double worst = 0;
      for (Index k = 0; k < 3; ++k) {
        const Eigen::Vector2d& a = uv[triangles_[3 * t + (k + 1) % 3]];
        const Eigen::Vector2d& b = uv[triangles_[3 * t + (k + 2) % 3]];
        const Eigen::Vector2d e = b - a, w = q - a;
        const double side = (e.x() * w.y() - e.y() * w.x()) / e.norm();
        if (side < worst && across_[3 * t + k] != kInvalid) {
          worst = side;
          next = across_[3 * t + k];
        }
      }
      if (next == kInvalid) return t;
      t = next;
    }
    return kInvalid;
  }

private:
  static constexpr int kMaxWalk = 256;
  std::span<const Index> triangles_;
  std::vector<Index> across_;  // per corner: the triangle across the edge opposite it
};

/// The composite energy's terms for the target's current points (see optimize_composite), and
/// where every sample was found last (the walks' starts).
struct CompositeTerms {
  std::vector<Eigen::Matrix2d> left, right;
  std::vector<double> weight;
  std::vector<Index> face;
  std::vector<Index> in_source, in_target;  // per target face / per source face: last triangle

  numeric::DistortionTerms terms() const { return {right, weight, left, face}; }
  double total() const {
    double sum = 0;
    for (const double w : weight) sum += w;
    return sum;
  }
};

/// Everything fixed about one patch's composite problem.
struct CompositePatch {
  SourcePatch source;
  const TriangleLocator2* source_locator = nullptr;
  TriangleWalk source_walk, target_walk;
  std::vector<Eigen::Matrix2d> target_right;  // the target's faces at the source's scale
  std::vector<double> target_weight;
  std::vector<char> target_scaffold;
};

/// Terms where either mesh's side is a scaffold face (hidden in the morph at that end, left out of
/// the composite measure) keep the target face's own embedding energy instead: a target sample
/// takes it, a source sample is dropped.
void locate_composite_terms(const CompositePatch& patch, const PatchDistortionProblem& target,
                            CompositeTerms& out) {
  const SourcePatch& source = patch.source;
  const std::size_t faces = target.weight.size();
  const bool first = out.in_source.empty();
  if (first) {
    out.in_source.assign(faces, 0);
    out.in_target.assign(source.centroid.size(), 0);
  }
  std::unique_ptr<TriangleLocator2> target_locator;
  const auto corners = [&] {
    std::vector<Eigen::Vector2d> c(3 * faces);
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = target.uv[target.triangles[i]];
    return c;
  };
  out.left.clear();
  out.right.clear();
  out.weight.clear();
  out.face.clear();
  for (std::size_t t = 0; t < faces; ++t) {
    const Eigen::Vector2d centroid =
        (target.uv[target.triangles[3 * t]] + target.uv[target.triangles[3 * t + 1]] +
         target.uv[target.triangles[3 * t + 2]]) /
        3;
    Index g = first ? kInvalid : patch.source_walk.locate(source.uv, centroid, out.in_source[t]);
    if (g == kInvalid) g = patch.source_locator->locate(centroid).triangle;
    out.in_source[t] = g;
    if (patch.target_scaffold[t] || source.scaffold[g]) {
      out.left.push_back(Eigen::Matrix2d::Identity());
      out.right.push_back(target.reference_inverse[t]);
    } else {
      out.left.push_back(source.inverse_jacobian[g]);
      out.right.push_back(patch.target_right[t]);
    }
    out.weight.push_back(patch.target_weight[t]);
    out.face.push_back(Index(t));
  }
  for (std::size_t g = 0; g < source.centroid.size(); ++g) {
    Index t = first ? kInvalid : patch.target_walk.locate(target.uv, source.centroid[g], out.in_target[g]);
    if (t == kInvalid) {
      if (!target_locator) target_locator = std::make_unique<TriangleLocator2>(corners());
      t = target_locator->locate(source.centroid[g]).triangle;
    }
    out.in_target[g] = t;
    if (source.scaffold[g] || patch.target_scaffold[t]) continue;
    out.left.push_back(source.inverse_jacobian[g]);
    out.right.push_back(patch.target_right[t]);
    out.weight.push_back(source.area[g]);
    out.face.push_back(t);
  }
}

}  // namespace

CompositeOptimization optimize_composite(const ParameterizedMesh& source, ParameterizedMesh& target,
                                         const CompositeOptimizationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t patches = target.partition.patches.size();
  assert(source.partition.patches.size() == patches && source.locators.size() == patches);
  CompositeOptimization result;
  result.patches.resize(patches);
  const double source_area = surface_area(source), target_area = surface_area(target);
  // Target lengths times sigma: the target's surface has the source's area.
  const double sigma = source_area > 0 && target_area > 0 ? std::sqrt(source_area / target_area) : 1.0;
  MeshEmbedding& embedding = target.embedding;
  std::vector<char> changed(patches, 0);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, patches, 1), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
          CompositeOptimization::Patch& stats = result.patches[p];
          PatchEmbedding& e = embedding.patches[p];
          if (e.flipped > 0) continue;
          stats.estimate = composite_estimate(source, target, p, sigma);
          if (!(stats.estimate > options.run_above)) continue;
          PatchDistortionProblem problem =
              patch_distortion_problem(target.mesh(), target.partition, embedding, p);
          if (problem.free_vertices == 0) continue;
          CompositePatch patch;
          patch.source = source_patch(source, p);
          patch.source_locator = &source.locators[p];
          // The target's faces at sigma instead of the patch's own scale.
          const double rescale = problem.scale / sigma;
          const std::vector<Index>& faces = target.partition.patches[p].faces;
          for (std::size_t t = 0; t < problem.weight.size(); ++t) {
            patch.target_right.push_back(rescale * problem.reference_inverse[t]);
            patch.target_weight.push_back(problem.weight[t] / (rescale * rescale));
            patch.target_scaffold.push_back(target.reduction.scaffold_face[faces[t]]);
          }
          CompositeTerms terms;
          locate_composite_terms(patch, problem, terms);
          stats.energy_before = stats.energy_after =
              numeric::distortion_energy(problem.triangles, problem.uv, terms.terms()) / terms.total();
          if (!std::isfinite(stats.energy_before)) continue;
          patch.source_walk = TriangleWalk(patch.source.triangles);
          patch.target_walk = TriangleWalk(problem.triangles);
          numeric::SymmetricDirichletSolver solver(problem.triangles, Index(problem.vertex.size()),
                                                   problem.free_vertices);
          const ScheduleResult run = run_schedule(solver, problem.uv, options.schedule,
                                                  stats.energy_before * terms.total(), [&](int it) {
                                                    if (it > 0) locate_composite_terms(patch, problem, terms);
                                                    return terms.terms();
                                                  });
          stats.iterations = run.iterations;
          if (run.iterations == 0) continue;
          changed[p] = 1;
          locate_composite_terms(patch, problem, terms);
          stats.energy_after = solver.energy(problem.uv, terms.terms()) / terms.total();
          const BasePatch& base = target.partition.patches[p];
          for (std::size_t t = 0; t < base.faces.size(); ++t)
            for (Index k = 0; k < 3; ++k) {
              const Index l = problem.triangles[3 * t + k];
              if (l < problem.free_vertices) e.corner_uv[3 * t + k] = problem.uv[l];
            }
          for (Index l = 0; l < problem.free_vertices; ++l)
            embedding.vertex_uv[problem.vertex[l]] = problem.uv[l];
          measure_faces(e);
        }
      });
  for (std::size_t p = 0; p < patches; ++p)
    if (changed[p]) target.locators[p] = TriangleLocator2(embedding.patches[p].corner_uv);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace genusmap
