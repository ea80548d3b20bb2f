// Internal to the glTF readers (gltf_morph_animation_reader.cpp, and the test suite's player): a
// glTF file parsed by tinygltf, and accessors read from its untrusted bytes with every offset
// checked. Not installed: it includes tiny_gltf.h.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "tinygltf.h"

namespace genusmap::io {

/// Throws the file's defect as the one-line IoError a user reads: "PATH: invalid glTF: DEFECT".
[[noreturn]] void invalid_gltf(const std::filesystem::path& path, const std::string& defect);

/// The file parsed as GLB (told by its magic, whatever the extension says) or as glTF JSON; external
/// buffers are looked up beside it. \throw IoError when it is missing, unreadable, empty or invalid.
GENUSMAP_GLTF_API tinygltf::Model load_gltf_model(const std::filesystem::path& path);

/// The file's extensionsUsed, read from its JSON alone (GLB chunk 0 or the text), before tinygltf
/// parses buffers it may not understand (EXT_meshopt_compression's fallback buffer has no data).
/// Empty when the JSON cannot be read: load_gltf_model() then reports the defect.
std::vector<std::string> gltf_extensions_used(const std::filesystem::path& path);

/// Reads an accessor as doubles, `count x components` of them; normalised integers are mapped to
/// [0, 1] or [-1, 1] as the spec says. Every offset is checked: the bytes are untrusted.
/// \throw IoError for an index out of range, a sparse accessor or one without bufferView, an unknown
///        type, or an accessor reaching outside its bufferView or buffer.
GENUSMAP_GLTF_API std::vector<double> read_gltf_accessor(const tinygltf::Model& model, int index,
                                                         const std::filesystem::path& path);

}  // namespace genusmap::io
