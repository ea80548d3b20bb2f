#pragma once
/// Animated glTF 2.0 export of a morph whose topology changes over time (`genusmap morph`).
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

#include "morph_animation.h"

namespace genusmap::io {

/// Writes GLB for .glb, embedded-buffer .gltf for .gltf, atomically (temporary file renamed); the
/// same animation gives the same bytes. Parts without triangles get no node.
/// \throw IoError on another extension, inconsistent sizes (times and weights differ in number or
///        are none, a part's keyframes out of order or range; a part's arrays disagree or index out of range;
///        no triangles at all), non-finite values, or a failed write. Nothing is written then.
void write_morph_animation_gltf(const MorphAnimation& animation, const std::filesystem::path& path);

}  // namespace genusmap::io
