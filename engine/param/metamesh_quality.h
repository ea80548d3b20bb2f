#pragma once
/// What a user reads about a map (seed s.5, the metamesh) and the limits it must meet. Each end of
/// the map is shown as a "frame": the metamesh's faces off that end's scaffold at that end's
/// positions (t = 0 on the source, t = 1 on the target), welded by position; the morph's first and
/// last keyframes are frames too (morph.h, check_morph). A frame is measured against its input:
/// - folded area: the share of the frame's area whose face normal points against the normal of the
///   input's closest face. Rule for thin parts (ears, fins), where the point nearest a face's
///   centroid can lie on the far side: the query point is the face's centroid pushed 1e-6 of the
///   input's diagonal along the face's own normal, so a face lying on the input (a tie between the
///   two sides at a rim, or two sheets closer than the push) takes the side it faces; only a face
///   whose centroid is nearer the far side by more than the push counts against the near side.
/// - sliver faces: the share of the frame's faces with a 3-D angle under 1 degree.
/// - coverage both ways: the largest distance from the input's own surface samples to the frame
///   (finds parts of the input the frame misses) and from the frame's samples to the input.
/// Between the ends, the composite map's symmetric Dirichlet energy per metamesh face (its t = 0
/// triangle onto its t = 1 triangle) says how much the map distorts.
#include <algorithm>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "mesh.h"
#include "mesh_validation.h"
#include "metamesh.h"
#include "parameterized_mesh.h"

namespace genusmap {

/// Coverage samples per direction and end at most (vertices, face centroids, edge midpoints, as
/// surface_samples() gives them; within a category that does not fit, evenly spread), so the
/// checks cost the same on any metamesh. An input's vertices come first (its tips are vertices), a
/// frame's last (they lie on the input by construction; its centroids and midpoints are where it
/// leaves the input).
inline constexpr std::size_t kCoverageSamples = std::size_t{1} << 17;

/// One end of the map against its input. Distances relative to the input's bounding-box diagonal.
struct EndQuality {
  TopologyReport topology;    ///< of the frame
  int genus = -1;             ///< of the frame; -1 unless it is a manifold, orientable, connected surface
  int holes = 0;              ///< its boundary loops (0: closed); -1 when genus is
  std::size_t faces = 0;      ///< faces of the frame
  double folded_area = 0;     ///< share of the frame's area facing against the input (rule above)
  double sliver_faces = 0;    ///< share of the frame's faces with a 3-D angle under 1 degree
  double input_to_frame = 0;  ///< coverage: the input's own samples to the frame
  double frame_to_input = 0;  ///< coverage: the frame's samples to the input
  double distance() const { return std::max(input_to_frame, frame_to_input); }
};

/// The frame `frame` (welded by position) against `input` restricted to `input_faces` (its
/// surface; all faces when empty): the figures of EndQuality, the two directions in parallel.
/// Deterministic: the same figures whatever the thread count.
EndQuality measure_end(const Mesh& frame, const Mesh& input, std::span<const Index> input_faces = {});

/// The metamesh's faces off one end's scaffold at that end's positions (t = 0 or t = 1), welded by
/// exact position where that keeps every vertex manifold (the frame the morph shows there).
Mesh metamesh_frame(const Metamesh& metamesh, bool at_target);

/// Symmetric Dirichlet energy of one patch's metamesh faces (off both scaffolds).
struct PatchDistortion {
  double dirichlet_mean = 0, dirichlet_max = 0;  ///< area-weighted mean and max over the finite faces
  std::size_t degenerate = 0;  ///< needle faces at t = 0 or t = 1 (area <= 1e-10 x longest edge^2),
                               ///< not in mean or max: their energy only says they collapsed
};

/// The composite map SRC -> DST per metamesh face off both scaffolds: its t = 0 triangle onto its
/// t = 1 triangle, the target scaled to the source's area (over those faces) so that the energy
/// measures shape, not size. 4 for an isometry.
struct CompositeDistortion {
  std::size_t faces = 0;       ///< faces measured
  std::size_t degenerate = 0;  ///< of those, needle faces at t = 0 or t = 1 (as PatchDistortion)
  double mean = 0;             ///< area-weighted (t = 0) over the finite faces
  double p95 = 0;              ///< 95% of the finite faces' area (t = 0) has an energy at most this
  double max = 0;  ///< largest energy; +infinity when a face is degenerate (its energy is unbounded)
};

/// The composite distortion, and per patch (indexed by the metamesh's patches) when `patches` is
/// given.
CompositeDistortion composite_distortion(const Metamesh& metamesh,
                                         std::vector<PatchDistortion>* patches = nullptr);

/// Metamesh vertices over the larger input's vertex count (the inputs as given).
double metamesh_ratio(const Metamesh& metamesh, const ParameterizedMesh& source,
                      const ParameterizedMesh& target);

/// What a user reads about a metamesh.
struct MetameshQuality {
  EndQuality start;  ///< the frame at t = 0 against the source
  EndQuality end;    ///< the frame at t = 1 against the target
  double metamesh_ratio = 0;
  CompositeDistortion composite;
  using Patch = PatchDistortion;
  std::vector<Patch> patches;  ///< per patch of the metamesh
  /// The coverage figures under their earlier names: source_distance = start.distance(),
  /// target_to_metamesh = end.input_to_frame, metamesh_to_target = end.frame_to_input.
  double source_distance = 0, target_to_metamesh = 0, metamesh_to_target = 0;
};

/// The ends are measured in parallel. \pre metamesh from build_metamesh(source, target, ...).
MetameshQuality measure_metamesh(const Metamesh& metamesh, const ParameterizedMesh& source,
                                 const ParameterizedMesh& target);

/// The limits a map and a morph must meet, stated once (defaults: the map-quality issue's). Shares
/// of area or faces and distances relative to the input's diagonal. The composite distortion and
/// the metamesh ratio are reported, not checked.
struct QualityLimits {
  double start_distance = 1e-6;    ///< t = 0 is the source: coverage both ways
  double start_folded_area = 0;    ///< the source never folds against itself
  double end_folded_area = 1e-3;   ///< 0.1% of the end frame's area
  double end_sliver_faces = 1e-2;  ///< 1% of its faces
  double end_coverage = 5e-3;      ///< 0.5% of the target's diagonal, both ways
};

/// The checks one end fails, each as one phrase naming the check, its figure and its limit (e.g.
/// "end folded area 10.1% (limit 0.1%)"); empty when the end passes. The genus and the number of
/// holes (boundary loops) must be the input's.
std::vector<std::string> start_failures(const EndQuality& start, int source_genus,
                                        const QualityLimits& limits = {}, int source_holes = 0);
std::vector<std::string> end_failures(const EndQuality& end, int target_genus,
                                      const QualityLimits& limits = {}, int target_holes = 0);

}  // namespace genusmap
