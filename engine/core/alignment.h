#pragma once
/// Automatic coarse alignment of two closed surfaces: the similarity (rotation, uniform scale,
/// translation) taking DST onto SRC. It replaces the user's hand-given orientation of the second
/// input (seed s.5, "Genus Reduction": both meshes seen from corresponding directions) and lets a
/// morph run between the two shapes placed one onto the other.
///
/// Principal axes of both surfaces (area-weighted) give 24 proper rotations (axis order and signs);
/// each, and the files' own frame, is scored by the symmetric trimmed distance between clouds of a
/// few hundred surface samples (to the nearest sample's tangent plane); the best few and the files'
/// frame are refined by trimmed
/// ICP on closest-point pairs both ways (a point-to-plane Gauss-Newton step per round, Umeyama's
/// point-to-point step where that does not lower the distance); of those within a few percent of the
/// lowest residual, the rotation nearest the files' frame wins and is polished against the exact
/// surfaces. Same bits whatever the thread count: fixed sample order, closest points
/// independent of the schedule, sequential reductions.
#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "mesh.h"
#include "orientation.h"

namespace genusmap {

struct AlignmentOptions {
  std::size_t cloud_samples = 512;   ///< per mesh: the clouds candidates are scored and refined on
  std::size_t final_samples = 1024;  ///< per mesh: polish on the exact surfaces, and the residual
  std::size_t refined_candidates = 4;
  int candidate_iterations = 6;  ///< ICP rounds on the clouds for each refined candidate
  int max_iterations = 30;       ///< then for the best of them
  int final_iterations = 5;      ///< then on the exact surfaces
  /// Refined candidates within this relative margin of the lowest residual fit equally well; of
  /// those, the rotation nearest the files' own frame wins (symmetric shapes fit several ways).
  double equal_fit = 0.05;
  double trim = 0.9;  ///< fraction of each direction's closest-point pairs kept (the nearest)
};

/// x_src ~ scale * rotation * x_dst + translation.
struct Alignment {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< det +1
  double scale = 1;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  /// Symmetric trimmed RMS surface distance after alignment, over SRC's bounding-box diagonal.
  double residual = 0;
  double coarse_residual = 0;  ///< the winner's before its ICP, same measure
  /// Which start won: 0..23 the principal-axis rotations (axis permutation in lexicographic order,
  /// then signs), 24 the files' own frame; -1 when a surface has no area (identity returned).
  int candidate = -1;
  int iterations = 0;  ///< ICP rounds of the winner, its final polish included
  double seconds = 0;

  /// A DST point in SRC's frame.
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (rotation * p) + translation; }
  /// DST's screen orientation seeing it as SRC is seen under `source`: rows source.rotation * R.
  Orientation target_orientation(const Orientation& source) const;
};

/// The similarity taking `target` (DST) onto `source` (SRC). \pre both have faces; any genus.
Alignment align_surfaces(const Mesh& source, const Mesh& target, const AlignmentOptions& options = {});

/// positions: 3 * #V packed xyz, moved in place by the alignment (DST into SRC's frame).
void apply_alignment(const Alignment& alignment, std::span<double> positions);
/// Every vertex of `mesh` moved by the alignment; connectivity untouched.
void apply_alignment(const Alignment& alignment, Mesh& mesh);

}  // namespace genusmap
