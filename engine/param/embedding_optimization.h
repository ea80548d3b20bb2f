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
#include "patch_embedding.h"
#include "symmetric_dirichlet.h"

namespace genusmap {

/// Relative height floor of a reference triangle (height over longest edge): an apex angle of at
/// most about 0.1 degrees at the base is raised to it.
inline constexpr double kReferenceHeightFloor = 1e-3;

struct EmbeddingOptimizationOptions {
  int max_iterations = 10;  ///< SLIM steps per patch at most
  /// Of those, coupled steps (numeric::SlimCoupling) at most, taken while the patch's mean energy
  /// is above `coupled_above`; the other steps are isotropic.
  int max_coupled_iterations = 4;
  double coupled_above = 8;
  /// Stop when a step lowers the energy by less than this fraction of it.
  double min_relative_decrease = 1e-3;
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

  numeric::DistortionTerms terms() const { return {reference_inverse, weight, {}}; }
  /// Area-weighted mean energy at uv (infinite when a face is not positive).
  double mean_energy(const numeric::SymmetricDirichletSolver& solver) const;
};

/// The problem of patch p of an embedded mesh. \pre embedding = embed_patches(mesh, partition).
PatchDistortionProblem patch_distortion_problem(const Mesh& mesh, const BasePartition& partition,
                                                const MeshEmbedding& embedding, std::size_t p);

/// Optimises every patch of `embedding` in place (corner_uv, vertex_uv of interior vertices,
/// flipped, min_area) and fills tutte_energy, energy, optimization_iterations, degenerate_faces and
/// optimization_seconds. A patch that starts with a non-positive face is left as it is (its energy
/// is infinite). Boundary points are not touched. \pre embedding = embed_patches(mesh, partition).
void optimize_embedding(const Mesh& mesh, const BasePartition& partition, MeshEmbedding& embedding,
                        const EmbeddingOptimizationOptions& options = {});

}  // namespace genusmap
