#pragma once
/// Reading back an animated glTF morph in the layout write_morph_animation_gltf() writes
/// (gltf_morph_animation_writer.h), for `genusmap refine` on a morph GLB. The bytes are untrusted:
/// any other file is refused with one IoError line.
#include <filesystem>
#include <optional>

#include "morph_animation.h"

namespace genusmap::io {

/// Reads back a morph animation written by write_morph_animation_gltf() (nodes "fixed",
/// "keyframe_K", "keyframes_A_B"; one LINEAR weights curve), in float precision: base positions,
/// target = base + delta, triangles, keyframes, times and weights; TEXCOORD_0 and TEXCOORD_1 (the
/// source's and the target's UVs), COLOR_0 and its morph target (color_target = base + delta), and
/// the materials (the KHR_materials_variants "source" and "target", textures as bytes when in the
/// file, else as paths resolved against its folder; embed_textures tells which). Normals are not
/// read (empty).
/// Returns nothing for a static glTF (no animation, no morph target).
/// \throw IoError when the file cannot be read or parsed, or is animated in another layout.
std::optional<MorphAnimation> read_morph_animation_gltf(const std::filesystem::path& path);

}  // namespace genusmap::io
