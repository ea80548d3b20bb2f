#pragma once
// Internal to the glTF morph writer: the compact encodings of `genusmap morph --quantize` and
// `--compress meshopt`. Not installed: it includes tiny_gltf.h.
//
// KHR_mesh_quantization: positions and their morph deltas as 16-bit integers on one grid, with the
// dequantization in a node transform; normals and their deltas as normalised 8-bit integers.
// EXT_meshopt_compression: the mesh bufferViews encoded with meshoptimizer's vertex and index
// codecs, the uncompressed layout kept as a fallback buffer without data.
#include <array>
#include <cstdint>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "tinygltf.h"

#include "morph_animation.h"

namespace genusmap::io {

/// The one dequantization grid of a whole morph: a stored position q (UNSIGNED_SHORT normalised,
/// q / 65535 in [0, 1]) is offset + scale * q / 65535 on every axis. One uniform scale, so normals
/// need no correction, and one grid for every part, so parts that share a vertex store the same
/// integers and stay watertight.
struct QuantizationGrid {
  std::array<double, 3> offset{0, 0, 0};
  double scale = 1;  ///< the box's largest extent (1 for a box of one point)
};

/// The grid of the box lo..hi (every position at weight 0 and 1 of every part).
QuantizationGrid quantization_grid(const std::array<double, 3>& lo, const std::array<double, 3>& hi);

/// Positions (3 per vertex) on the grid: 4 values per vertex, the 4th 0 (8-byte elements: the
/// extension aligns every element to 4 bytes).
std::vector<std::uint16_t> quantize_positions(std::span<const double> positions,
                                              const QuantizationGrid& grid);

/// The morph target's deltas (SHORT normalised, d / 32767 in [-1, 1], in grid units) from the
/// stored base to the nearest value of `target`: 4 per vertex, the 4th 0.
std::vector<std::int16_t> quantize_position_deltas(std::span<const double> target,
                                                   std::span<const std::uint16_t> base,
                                                   const QuantizationGrid& grid);

/// Where a quantized position lands in the file's coordinates (the node transform applied).
inline double dequantize(std::uint16_t q, double offset, double scale) {
  return offset + scale * (double(q) / 65535.0);
}
inline double dequantize_delta(std::int16_t d, double scale) {
  return scale * std::max(double(d) / 32767.0, -1.0);
}

/// Unit normals (3 per vertex) as normalised BYTEs: 4 per vertex, the 4th 0.
std::vector<std::int8_t> quantize_normals(std::span<const float> unit_normals);

/// The normal deltas (BYTE normalised, in [-1, 1]) from the stored base normals towards the unit
/// `target` normals: 4 per vertex. A delta component may need up to 2; clients normalise the morphed
/// normal, so the delta aims at lambda * target with the largest lambda in (0, 1] that keeps every
/// component in range: the direction at weight 1 is the target's.
std::vector<std::int8_t> quantize_normal_deltas(std::span<const std::int8_t> base,
                                                std::span<const float> target_normals);

/// Whether every value lies in [0, 1]: then a UV set is stored as normalised UNSIGNED_SHORT (core
/// glTF), otherwise as float (a normalised integer cannot reach past its range).
bool within_unit_range(std::span<const double> values);

/// UVs (2 per vertex) as normalised UNSIGNED_SHORT (u / 65535), clamped to [0, 1]: 4-byte elements.
std::vector<std::uint16_t> quantize_uvs(std::span<const double> uvs);
/// UVs within [-1, 1] as normalised signed 16-bit (x 32767, rounded; KHR_mesh_quantization).
std::vector<std::int16_t> quantize_signed_uvs(std::span<const double> uvs);

/// RGBA colours (4 per vertex), clamped to [0, 1], as normalised UNSIGNED_BYTE.
std::vector<std::uint8_t> quantize_colors(std::span<const double> rgba);

/// The colour morph target: target RGBA (clamped to [0, 1]) minus the stored 8-bit base, as
/// normalised SHORT (d / 32767). A delta needs a sign, and 16 bits keep base + delta within
/// 1/65534 of the target, well under the base's own 1/510: the colour at weight 1 is the
/// target's to 8 bits. (A signed byte would step by 1/127, twice as coarse as the base.)
std::vector<std::int16_t> quantize_color_deltas(std::span<const std::uint8_t> base,
                                                std::span<const double> target);

/// The part with its triangles in vertex-cache order and its vertices in first-use order
/// (meshoptimizer's optimizeVertexCache and optimizeVertexFetchRemap): the order the index and
/// vertex codecs compress best. The same surface, the vertices renumbered, their UVs and colours
/// with them.
MorphPart codec_ordered(const MorphPart& part);

/// The bufferViews of a model to encode with EXT_meshopt_compression.
struct MeshoptViews {
  std::set<int> attributes;  ///< vertex attribute views (byteStride set, a multiple of 4)
  std::set<int> normals;     ///< of those, the BYTE normal views the octahedral filter may take
  std::set<int> triangles;   ///< index views of triangle lists (UNSIGNED_SHORT or UNSIGNED_INT)
};

/// Serializes the model (buffers[0] holding every view's data) as GLB (`binary`) or JSON glTF with
/// the listed views encoded by meshoptimizer's codecs: buffers[0] then holds the encoded views and
/// the others' data; buffers[1] is the fallback buffer of the extension, with the uncompressed
/// layout's length and no data, which the encoded views point at. Octahedral normals are kept
/// where they encode smaller. Adds EXT_meshopt_compression to extensionsUsed and, as no fallback
/// data is stored, to extensionsRequired. The same model gives the same bytes.
/// \throw IoError naming `path` when the encoder fails.
std::string serialize_meshopt_gltf(tinygltf::Model model, const MeshoptViews& views, bool binary,
                                   const std::string& path);

/// The model serialized as write_gltf_model() would write it (GLB or pretty JSON).
std::string serialize_gltf(tinygltf::Model& model, bool binary);

}  // namespace genusmap::io
