#pragma once
/// One keyframe of a morph animation (morph_animation.h) as a Wavefront OBJ with its MTL, for
/// `genusmap morph --frames-dir`: the surface a viewer of the glTF shows at that keyframe, welded,
/// with the UVs, colours and material of the input it is nearer to.
#include <cstddef>
#include <filesystem>

#include "morph_animation.h"

namespace genusmap::io {

/// Which input a keyframe's UVs and material come from: the source's while the morph weight is
/// below 0.5, the target's from then on; the other one when the file has only that material.
enum class KeyframeSide { source, target };
KeyframeSide keyframe_side(const MorphAnimation& animation, std::size_t keyframe);

/// Writes the MTL of the animation's materials: "source" and "target" (those there are), Kd the
/// base colour, d its alpha when below 1, map_Kd the base-colour texture's path relative to the
/// MTL's folder. A texture the input held inside its file (texture_bytes) is written beside the
/// MTL as `<stem>_source.png` / `<stem>_target.jpg`. Written atomically.
/// \throw IoError naming the texture when its file is missing, or on a failed write.
void write_keyframe_mtl(const MorphMaterials& materials, const std::filesystem::path& mtl_path);

/// Writes keyframe `keyframe` of `animation` as OBJ: the fixed part and the parts shown at it
/// (first <= keyframe <= last), positions at weights[keyframe], vertices welded by exact position
/// (in first-use order; a welded vertex keeps its first part's colour), `v x y z r g b` when the
/// parts have colours (colours morphed by the weight too), one `vt` per part vertex of the side's
/// UV set (seams stay split there) and `f v/vt`, and with materials `mtllib` + `usemtl` of the
/// side's material. `mtl_path`: the MTL to refer to (relative to the OBJ), as written once by
/// write_keyframe_mtl() for all keyframes; empty: `<stem>.mtl` beside the OBJ, written by this
/// call. Without materials no MTL is referred to or written. Same animation, same bytes.
/// \pre keyframe < animation.times.size(), the animation as write_morph_animation_gltf() takes it.
/// \throw IoError when the keyframe is out of range, a part's arrays do not fit, or a write fails.
void write_keyframe_obj(const MorphAnimation& animation, std::size_t keyframe,
                        const std::filesystem::path& path, const std::filesystem::path& mtl_path = {});

}  // namespace genusmap::io
