#pragma once
/// Low-distortion patch embeddings: after the Tutte solve (patch_embedding.h), each patch's interior
/// moves to lower the symmetric Dirichlet energy of the map from its 3-D faces onto the domain,
/// its boundary fixed (the sides stay shared by both meshes, bit for bit).
///
/// A harmonic map of a protrusion into the disk shrinks it exponentially along its length, and the
/// two meshes' protrusions shrink by different factors, so the composite map between them stretches
/// by orders of magnitude. Symmetric Dirichlet penalises shrinking as much as stretching. The 3-D
/// patch is scaled to the domain's area (the boundary polygon's, about pi), so 4 is an isometry.
/// Iterations are SLIM's local-global steps with a flip-free line search
/// (numeric/symmetric_dirichlet.h): every accepted step keeps every face positive, so the map stays
/// a bijection onto the convex boundary polygon. Patches run in parallel, each sequential: the
/// result has the same bits whatever the number of threads.
///
/// Degenerate 3-D triangles: a face whose height over its longest edge is below
/// kReferenceHeightFloor times that edge gets, as its reference shape, the triangle with the same
/// longest edge and the apex lifted to that height (same foot point along the edge); a face whose
/// three corners coincide gets an equilateral reference of the patch's mean edge length. Either way
/// its energy is finite and its weight is the reference's area; PatchEmbedding::degenerate_faces
/// counts them.
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "base_partition.h"
#include "mesh.h"
#include "parameterized_mesh.h"
#include "patch_embedding.h"
#include "symmetric_dirichlet.h"

namespace genusmap {

/// Relative height floor of a reference triangle (height over longest edge): only faces flat to
/// about a micro-radian are raised to it. Needles of real meshes and the fans that side alignment
/// makes (a face split at many points of a side) keep their shapes: raising those (at 1e-3, tried)
/// gives a fan shapes that cannot meet around their apex, and a torus-25v -> bunny-30k metamesh
/// that no longer converged.
inline constexpr double kReferenceHeightFloor = 1e-6;

/// Which SLIM steps a patch gets (numeric::SymmetricDirichletSolver): coupled ones while its mean
/// energy is above `coupled_above` (at most `max_coupled_iterations`; they descend much further
/// per step where a Tutte map compressed a protrusion by orders of magnitude, at about four times
/// the cost), isotropic ones after, each `refactor_every`-th with a new Hessian and the others
/// reusing the last one. It stops after `max_iterations` steps, or when a step lowers the energy by
/// less than `min_relative_decrease` of it.
struct SlimSchedule {
  int max_iterations = 6;
  int max_coupled_iterations = 4;
  double coupled_above = 8;
  int refactor_every = 2;
  double min_relative_decrease = 1e-3;
};

struct EmbeddingOptimizationOptions {
  SlimSchedule schedule;
  /// A patch whose Tutte embedding's mean energy is at most this is left as it is: within about
  /// 10% of an isometry (generated plates: 4.1-4.3) the steps gain a few percent at the cost of
  /// three Tutte solves; real meshes' patches start at 9 to 1e7.
  double run_above = 5;
};

/// One patch's problem for the solver: its vertices (interior first, then the boundary), its faces
/// in local ids (the order of BasePatch::faces), their reference inverses and weights (3-D faces
/// scaled to the domain's area), and the current domain points.
struct PatchDistortionProblem {
  std::vector<Index> vertex;  ///< local -> mesh vertex; [0, free_vertices) interior
  Index free_vertices = 0;
  std::vector<Index> triangles;
  std::vector<Eigen::Matrix2d> reference_inverse;
  std::vector<double> weight;
  std::vector<Eigen::Vector2d> uv;
  std::size_t degenerate_faces = 0;
  double scale = 1;  ///< the 3-D patch's lengths times this have the domain's area

  numeric::DistortionTerms terms() const { return {reference_inverse, weight, {}, {}}; }
  /// Area-weighted mean energy at uv (infinite when a face is not positive).
  double mean_energy(const numeric::SymmetricDirichletSolver& solver) const;
};

/// The problem of patch p of an embedded mesh. \pre embedding = embed_patches(mesh, partition).
PatchDistortionProblem patch_distortion_problem(const Mesh& mesh, const BasePartition& partition,
                                                const MeshEmbedding& embedding, std::size_t p);

/// Optimises every patch of `embedding` in place (corner_uv, vertex_uv of interior vertices,
/// flipped, min_area) and fills tutte_energy, energy, optimization_iterations, degenerate_faces and
/// optimization_seconds. A patch that starts with a non-positive face (its energy is infinite) or
/// at most options.run_above is left as it is. Boundary points are not touched. \pre embedding =
/// embed_patches(mesh, partition).
void optimize_embedding(const Mesh& mesh, const BasePartition& partition, MeshEmbedding& embedding,
                        const EmbeddingOptimizationOptions& options = {});

/// The composite map (inter-surface mapping, Schreiner, Asirvatham, Praun, Hoppe 2004): what the
/// morph shows is source -> target, the source's embedding followed by the inverse of the
/// target's. With the source's embedding fixed, the target's interior domain points move to lower
/// its symmetric Dirichlet energy, by the same SLIM steps and flip-free line search (so the
/// target's embedding stays a bijection, its boundary fixed). The composite Jacobian at a point of
/// target face f is K = A D_f B_f: B_f D_f the target's embedding of f (its 3-D triangle scaled to
/// the source's surface area, both off the scaffolds), A the inverse Jacobian of the source's
/// face holding the point in the domain. The energy samples both meshes, so neither one's finer
/// faces go unseen: each target face at its domain centroid (weight: its scaled area) and each
/// source face at its centroid (weight: its area), located in the other mesh's patch; the
/// locations (so A and the face a source sample acts on) are renewed before every step.
struct CompositeOptimizationOptions {
  SlimSchedule schedule{4, 2, 8, 2, 1e-2};
  /// A patch whose estimated composite energy is at most this is left as it is: the steps cost
  /// about as much as the embedding's and gain little where both embeddings already agree.
  double run_above = 8;
};

struct CompositeOptimization {
  struct Patch {
    /// The estimate that decided whether the patch is optimised (target samples alone, at most
    /// a few thousand), compared with CompositeOptimizationOptions::run_above.
    double estimate = 0;
    /// Sampled composite energy (area-weighted mean over both meshes' samples) before the first
    /// step and after the last, each with the locations of its own time; 0 for a patch left as
    /// it was.
    double energy_before = 0, energy_after = 0;
    int iterations = 0;
  };
  std::vector<Patch> patches;
  double seconds = 0;
};

/// Moves the interior domain points of `target` (embedding.patches[p].corner_uv, vertex_uv) to
/// lower the composite map's distortion; rebuilds target's locators. Patches in parallel, each
/// deterministic. A patch whose embedding starts with a non-positive face is left as it is.
/// \pre both embedded on one layout with aligned sides, the source's locators built.
CompositeOptimization optimize_composite(const ParameterizedMesh& source, ParameterizedMesh& target,
                                         const CompositeOptimizationOptions& options = {});

}  // namespace genusmap
