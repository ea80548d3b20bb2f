#pragma once
/// Peer baseline for the morph benchmark: what a user would do without genusmap, an OpenVDB
/// level-set morph (narrow-band SDFs of both meshes, LevelSetMorphing of the source toward the
/// target, marching cubes of every frame). No correspondence: each frame is a new mesh with its own
/// vertex count. OpenVDB stays inside openvdb_morph.cpp; this header needs only the engine.
#include <cstddef>
#include <vector>

#include "mesh.h"

// Global namespace, as the morph bench calls it: a bench-side peer, not part of genusmap.

struct LevelSetMorphTiming {
  double to_level_set_s = 0;     ///< meshToLevelSet of both meshes (including copying them to VDB arrays)
  double morph_s = 0;            ///< LevelSetMorphing::advect over all frames
  double to_mesh_s = 0;          ///< volumeToMesh after every frame
  double total_s = 0;            ///< wall time from the level sets to the last frame (not time_span_s)
  std::size_t output_faces = 0;  ///< triangles over all frames (a quad counts as 2)
  int frames = 0;
  double voxel_size = 0;  ///< world units
  // Beyond the timings: how the morph was set up and whether it arrived.
  double target_scale = 1;    ///< uniform scale applied to the target (1 when used as given)
  double gap_voxels = 0;      ///< Hausdorff distance between source and placed target, in voxels
  double time_span = 0;       ///< T, the level-set time advected in total (see below)
  double time_span_s = 0;     ///< placing the target and measuring the gap: a user picks T by eye
  std::size_t cfl_steps = 0;  ///< CFL-limited sub-steps over all frames
  /// Frame 1..frames. Once the morph has arrived a frame still takes a few steps (the tracker's
  /// renormalisation keeps the speed from reaching 0).
  std::vector<std::size_t> cfl_steps_per_frame;
  std::vector<std::size_t> faces_per_frame;  ///< triangles of frame 1..frames
  /// V - E + F of the last frame's mesh: 2 - 2 genus when it is one closed component.
  long final_euler_characteristic = 0;
  /// After the last frame: the largest |phi_source - phi_target| over the source's voxels within
  /// one voxel of its surface, in voxels (not timed). Below ~0.5 the source has become the target
  /// as far as the grid can tell.
  double final_mismatch_voxels = 0;
};

/// Where the target's level set is built. A level-set morph needs both shapes at one scale: a mesh a
/// few voxels across vanishes from its level set (fertility.off is ~250 units across, kitten ~1).
enum class LevelSetFit {
  as_given,            ///< both meshes in their own coordinates
  target_onto_source,  ///< the target moved and uniformly scaled so that its bounding box has the
                       ///< source's centre and diagonal (what a user does before such a morph)
};

/// Morphs `source` into `target` with OpenVDB 10 and times each stage (TBB inside, default arena:
/// limit threads with tbb::global_control around the call).
///
/// The target is placed by `fit` (the source stays in its own coordinates). voxel size =
/// voxel_fraction x the diagonal of the union of the two bounding boxes after that placement, so one
/// grid covers both; narrow band 3 voxels each side.
///
/// A frame is one advection of the source level set over an equal share T / frames of level-set
/// time, then one volumeToMesh of the result (isovalue 0, no adaptivity), so frame k shows the morph
/// at time k T / frames and frame `frames` is the end state; the source itself (time 0) is not
/// extracted. The morph speed is phi_source - phi_target, clamped by the target's narrow band, so
/// the front moves at most 3 voxels per unit of time where the shapes are far apart and converges
/// like e^-t where they are close: T = gap_voxels / 3 + 8 closes the widest gap and then settles for
/// 8 e-foldings. (A T from the worst case, the union diagonal, would be 1 / (3 voxel_fraction) + 8:
/// 41 at 1%: 115 instead of 93 CFL steps on fertility -> kitten, 59 instead of 36 on the generated
/// 100k pair, whose level set then drifts by up to a voxel while it idles at the target.)
/// \pre frames >= 1, 0 < voxel_fraction <= 0.5, both meshes non-empty triangle meshes.
LevelSetMorphTiming openvdb_level_set_morph(const genusmap::Mesh& source, const genusmap::Mesh& target,
                                            int frames = 10, double voxel_fraction = 0.01,
                                            LevelSetFit fit = LevelSetFit::target_onto_source);
