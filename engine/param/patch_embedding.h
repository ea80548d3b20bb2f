#pragma once
/// Bijective patch embedding (seed s.5, end of "Base Partitioning"): every patch of a base
/// partition is mapped into the same planar domain on both meshes. The boundary goes onto the unit
/// circle (strictly convex, so a face with three boundary vertices keeps positive area): corner k of
/// an n-corner patch at angle pi + 2 pi k / n, side vertices by their side parameter between the two
/// corner angles. The interior is a Tutte embedding with positive weights (cotangent weights floored
/// to a positive minimum), a bijection onto the disk by Tutte's and Floater's theorems. One sparse
/// Cholesky factorisation per patch (multifrontal, nested-dissection order, dense kernels) solves
/// u and v; patches run in parallel.
///
/// Edge weights: w_ij = (cot alpha_ij + cot beta_ij) / 2 from the 3-D triangles, floored at
/// kCotangentWeightFloor times the patch's mean edge weight (every non-Delaunay edge gets a small
/// positive weight; the mean is positive because a triangle's three cotangents sum to at least
/// sqrt 3). Tutte's theorem holds in exact arithmetic; on extreme meshes rounding can still fold a
/// face of nearly zero domain area, and such a patch (or one whose solve leaves a residual above
/// 1e-9 relative) is solved again with mean-value weights (Floater 2003: positive, not symmetric,
/// an LU factorisation) and whichever solve has fewer folded faces is kept.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "base_partition.h"
#include "mesh.h"

namespace genusmap {

/// The domain point of parameter `param` on side k of a patch with n corners (param measured in
/// the patch's direction, i.e. already reversed for a side the patch traverses backwards).
Eigen::Vector2d patch_boundary_point(std::size_t corner_count, std::size_t k, double param);

/// Floor of a cotangent edge weight as a fraction of the patch's mean edge weight. On a regular
/// mesh (all weights cot 60 = 0.58) it is 0.029: only edges far from Delaunay (negative or nearly
/// zero weights) are raised, and Floater's positivity holds with a margin against rounding.
inline constexpr double kCotangentWeightFloor = 0.05;

/// The weights of a patch's Tutte system.
enum class PatchWeights : std::uint8_t {
  kCotangent,  ///< symmetric floored cotangent weights, sparse Cholesky
  kMeanValue,  ///< Floater's mean-value weights, sparse LU
};

struct PatchEmbedding {
  /// 3 per face of the patch, in the order of BasePatch::faces and the face's corner order.
  std::vector<Eigen::Vector2d> corner_uv;
  /// Faces with signed domain area <= 0 (must be 0). Counted from the orientation of the three
  /// uv points in floating point, not an exact predicate: a face this reports as positive has
  /// a computed area above zero, which is what later stages evaluate.
  std::size_t flipped = 0;
  double min_area = 0;  ///< smallest signed domain area of a face
  std::size_t interior_vertices = 0, boundary_vertices = 0;
  PatchWeights weights = PatchWeights::kCotangent;  ///< the solve that was kept
  /// The distortion of the map from the patch's 3-D faces (scaled to the domain's area) onto its
  /// domain: area-weighted mean symmetric Dirichlet energy (4 for an isometry), after the Tutte
  /// solve and as it is now. Set by optimize_embedding (embedding_optimization.h); 0 before.
  double tutte_energy = 0, energy = 0;
  int optimization_iterations = 0;  ///< accepted SLIM steps (optimize_embedding)
  /// Faces whose 3-D triangle has (nearly) no area, given a regularised reference shape by
  /// optimize_embedding (see there).
  std::size_t degenerate_faces = 0;
};

struct MeshEmbedding {
  std::vector<PatchEmbedding> patches;
  /// #V: the vertex's domain point in its home patch: the patch holding it for an interior vertex,
  /// the lowest-numbered patch touching it for a vertex on a side or corner.
  /// A vertex in no face of any patch has kInvalid and a NaN point.
  std::vector<Index> vertex_patch;
  std::vector<Eigen::Vector2d> vertex_uv;
  double seconds = 0;               ///< wall time of embed_patches
  double optimization_seconds = 0;  ///< wall time of optimize_embedding, 0 when not run
};

/// \pre base_partition_defect(mesh, partition) is empty; corner table built. \throw TopologyError
/// when a patch is not a disk bounded by its sides (the message names the lowest such patch). The
/// check is cheap (O(faces of the patch)), not base_partition_defect: Euler characteristic of the
/// patch's faces 1, every vertex on an edge between the patch and another patch (or a mesh
/// boundary) a corner or side vertex of the patch, and every side vertex of the patch on it once.
/// Also when neither solve of a patch succeeds (not expected: the cotangent system is positive
/// definite by construction). The result does not depend on the number of threads, bit for bit.
MeshEmbedding embed_patches(const Mesh& mesh, const BasePartition& partition);
/// The same with the first solve's weights chosen: kMeanValue solves every patch with mean-value
/// weights only (comparisons, tests); kCotangent is the overload above.
MeshEmbedding embed_patches(const Mesh& mesh, const BasePartition& partition, PatchWeights first);

/// The domain point of `vertex` in patch `patch` (which must touch it): its own uv for an interior
/// vertex, the boundary point for a vertex on a side or corner of that patch.
Eigen::Vector2d domain_uv(const BasePartition& partition, const MeshEmbedding& embedding, Index vertex,
                          Index patch);

/// Symmetric Dirichlet energy of the affine map taking a 3-D triangle onto another (each measured
/// in its own plane): |J|_F^2 + |J^-1|_F^2, 4 for an isometry, infinite for a degenerate triangle.
double symmetric_dirichlet(const Eigen::Vector3d& a0, const Eigen::Vector3d& b0, const Eigen::Vector3d& c0,
                           const Eigen::Vector3d& a1, const Eigen::Vector3d& b1, const Eigen::Vector3d& c1);

}  // namespace genusmap
