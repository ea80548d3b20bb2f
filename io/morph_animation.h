#pragma once
/// Animated glTF 2.0 export of a morph whose topology changes over time (`genusmap morph`), and a
/// player that evaluates such a file's own animation at a time, as an engine would.
///
/// Layout written: one scene; node "fixed" holds the part of the surface that is whole at every
/// keyframe; node "keyframe_k" holds the clipped part at keyframe k. Every mesh has the same single
/// morph target (POSITION and NORMAL deltas: shape at weight 1 minus shape at weight 0) and every
/// node gets the same LINEAR `weights` curve, so the parts move together and nothing cracks. Node
/// keyframe_k is shown from times[k] until times[k + 1] (the last one from its time on) by a STEP
/// `scale` animation between (1,1,1) and (0,0,0); at rest keyframe_0 is shown and the others are
/// scaled to 0. `mesh.weights` = {weights[0]} too (for clients that ignore node weights).
#include <filesystem>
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
};

struct MorphAnimation {
  std::string name = "morph";           ///< the animation's and the target's name
  MorphPart fixed;                      ///< shown at all times (may have no faces: then no node)
  std::vector<MorphPart> keyframes;     ///< keyframes[k] shown from times[k] until times[k + 1]
  std::vector<double> times;            ///< seconds, one per keyframe, times[0] = 0 (at least >= 0),
                                        ///< strictly increasing also once rounded to float
  std::vector<double> weights;          ///< morph weight at each time (LINEAR in between), in [0, 1]
};

/// Writes GLB for .glb, embedded-buffer .gltf for .gltf, atomically (temporary file renamed); the
/// same animation gives the same bytes. Parts without triangles get no node.
/// \throw IoError on another extension, inconsistent sizes (times, weights and keyframes differ in
///        number or are none; a part's arrays disagree or index out of range; no triangles at all),
///        non-finite values, or a failed write. Nothing is written then.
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

}  // namespace genusmap::io
