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
///
/// Attributes of both inputs, when the parts have them (every part alike): TEXCOORD_0 = uv_source,
/// TEXCOORD_1 = uv_target, COLOR_0 = color_base and, with color_target, a COLOR_0 morph target
/// (color_target - color_base; glTF 2.0 lets clients morph COLOR_n). Materials: materials[0] is the
/// source's (pbrMetallicRoughness: base colour factor and texture on TEXCOORD_0, metallic 0,
/// roughness 1), materials[1] the target's (its texture on TEXCOORD_1); every primitive uses 0 and
/// maps the KHR_materials_variants "source" to 0 and "target" to 1 (in extensionsUsed only: a client
/// without the extension shows the source's). With one of the two only that one (a target-only
/// material still reads TEXCOORD_1). Textures: with embed_textures (and always for texture_bytes)
/// the image's bytes go into the buffer (bufferView + mimeType); otherwise the image's `uri` is the
/// texture file's path relative to the output's folder, percent-encoded. One sampler: LINEAR /
/// LINEAR_MIPMAP_LINEAR, REPEAT. Without attributes and materials the file is as before.
#include <cstdint>
#include <filesystem>

#include "morph_animation.h"

namespace genusmap::io {

/// The compact encodings `genusmap morph` offers; none by default (the plain float layout).
struct GltfCompression {
  /// KHR_mesh_quantization: positions and position deltas as 16-bit integers on one grid of the
  /// whole animation's box, the dequantization (translation and uniform scale) in one parent node
  /// "dequantization" of every part node (whose own scale stays the visibility); normals and
  /// normal deltas as normalised 8-bit integers; 16-bit indices for parts under 65535 vertices.
  /// UVs as normalised 16-bit integers when every value of the set lies in [0, 1] (else float),
  /// colours as normalised unsigned 8-bit, colour deltas as normalised signed 16-bit.
  bool quantize = false;
  /// EXT_meshopt_compression over the quantized layout (implies `quantize`): vertex codec for the
  /// attributes (octahedral filter on normals where it pays), index codec for the triangles, a
  /// fallback buffer without data (so the extension is required).
  bool meshopt = false;
};

/// What was written.
struct GltfMorphFigures {
  std::uintmax_t bytes = 0;               ///< the file's size
  std::uintmax_t bytes_uncompressed = 0;  ///< the plain layout's size (= bytes without compression)
  /// The largest distance between a vertex as the file shows it (dequantized, morphed) and the
  /// exact morph, over every part's vertices and keyframes, over the animation box's diagonal.
  double max_position_error = 0;
};

/// Writes GLB for .glb, embedded-buffer .gltf for .gltf, atomically (temporary file renamed); the
/// same animation gives the same bytes. Parts without triangles get no node.
/// \throw IoError on another extension, inconsistent sizes (times and weights differ in number or
///        are none, a part's keyframes out of order or range; a part's arrays disagree or index out of range;
///        no triangles at all), non-finite values, UVs or colours on some parts and not on others, a
///        texture file that is missing or neither PNG nor JPEG (named; embedded or referenced), or a
///        failed write. Nothing is written then.
GltfMorphFigures write_morph_animation_gltf(const MorphAnimation& animation,
                                            const std::filesystem::path& path,
                                            const GltfCompression& compression = {});

/// `map`'s metamesh with both inputs' attributes (metamesh_part()): one mesh with one morph target,
/// laid out as write_morph_target_gltf() lays it out, with TEXCOORD_0/1, COLOR_0 (and its change in
/// the morph target) and the materials (KHR_materials_variants with both) as the animated export has
/// them; `mesh.weights` = {weight}. Written atomically.
/// \throw IoError on another extension, inconsistent arrays, a texture missing or neither PNG nor
///        JPEG, or a failed write. Nothing is written then.
void write_metamesh_gltf(const MorphPart& part, const MorphMaterials& materials,
                         const std::filesystem::path& path, const std::string& target_name,
                         double weight = 0);

}  // namespace genusmap::io
