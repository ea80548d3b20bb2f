#pragma once
/// Animated glTF 2.0 export of a morph whose topology changes over time (`genusmap morph`), and a
/// player that evaluates such a file's own animation at a time, as an engine would.
///
/// Layout written: one scene; node "fixed" holds the part of the surface that is whole at every
/// keyframe; every other part, shown over a run of keyframes first..last, is a node of its own
/// ("keyframe_k" for a single keyframe, "keyframes_a_b" for a run). Every mesh has the same single
/// morph target (POSITION and NORMAL deltas: shape at weight 1 minus shape at weight 0) and every
/// node gets the same LINEAR `weights` curve, so the parts move together and nothing cracks. A part
/// is shown from times[first] until times[last + 1] (from its time on when last is the final
/// keyframe) by a STEP `scale` animation between (1,1,1) and (0,0,0); at rest the parts with
/// first = 0 are shown and the others scaled to 0. `mesh.weights` = {weights[0]} too (for clients
/// that ignore node weights).
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mesh.h"

namespace genusmap::io {

/// One glTF mesh: its vertices at morph weight 0 and at weight 1, and triangles.
struct MorphPart {
  std::vector<double> base;            ///< 3 per vertex: positions at weight 0
  std::vector<double> target;          ///< 3 per vertex: positions at weight 1
  std::vector<double> base_normals;    ///< 3 per vertex, unit; empty: computed from `base`
  std::vector<double> target_normals;  ///< 3 per vertex, unit; empty: computed from `target`
  std::vector<Index> triangles;        ///< 3 per face, counter-clockwise seen from outside
  std::size_t first = 0, last = 0;     ///< keyframes it is shown at (not used for the fixed part)
};

struct MorphAnimation {
  std::string name = "morph";    ///< the animation's and the target's name
  MorphPart fixed;               ///< shown at all times (may have no faces: then no node)
  std::vector<MorphPart> parts;  ///< each shown over its keyframes first..last
  std::vector<double> times;     ///< seconds, one per keyframe, times[0] = 0 (any >= 0 is taken),
                                 ///< strictly increasing also once rounded to float
  std::vector<double> weights;   ///< morph weight at each time (LINEAR in between), in [0, 1]
};

/// Writes GLB for .glb, embedded-buffer .gltf for .gltf, atomically (temporary file renamed); the
/// same animation gives the same bytes. Parts without triangles get no node.
/// \throw IoError on another extension, inconsistent sizes (times and weights differ in number or
///        are none, a part's keyframes out of order or range; a part's arrays disagree or index out of range;
///        no triangles at all), non-finite values, or a failed write. Nothing is written then.
void write_morph_animation_gltf(const MorphAnimation& animation, const std::filesystem::path& path);

/// The surface a glTF file shows at `time` seconds of its first animation (or its rest pose when it
/// has none): every visible node's triangles in world space, with morph weights and node
/// translation/rotation/scale sampled from the animation (LINEAR, STEP; CUBICSPLINE refused), node
/// weights falling back to mesh weights. Nodes whose world scale is zero are skipped.
struct PlayedSurface {
  std::vector<double> positions;  ///< 3 per vertex, world space
  std::vector<Index> triangles;   ///< 3 per face
  std::size_t visible_nodes = 0;
};
/// \throw IoError when the file cannot be read or parsed, or uses CUBICSPLINE or sparse accessors.
PlayedSurface play_gltf_animation(const std::filesystem::path& path, double time);

/// Reads back a morph animation written by write_morph_animation_gltf() (nodes "fixed",
/// "keyframe_K", "keyframes_A_B"; one LINEAR weights curve), in float precision: base positions,
/// target = base + delta, triangles, keyframes, times and weights. Normals are not read (empty).
/// Returns nothing for a static glTF (no animation, no morph target).
/// \throw IoError when the file cannot be read or parsed, or is animated in another layout.
std::optional<MorphAnimation> read_morph_animation_gltf(const std::filesystem::path& path);

}  // namespace genusmap::io
