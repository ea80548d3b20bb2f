#pragma once
/// glTF export of a mesh that carries two shapes (the metamesh: connectivity with a position on
/// each input), for `genusmap map`. The animated morph export (gltf_morph_animation_writer.h) stores
/// each of its parts the same way.
#include <filesystem>
#include <span>
#include <string>

#include "mesh.h"

namespace genusmap::io {

/// Writes `base` with one morph target as glTF 2.0 (GLB for .glb, embedded .gltf for .gltf):
/// POSITION and NORMAL of the base, the target as POSITION and NORMAL deltas (target minus base,
/// normals recomputed on the target shape), `mesh.weights` = {weight}, the target named in
/// `mesh.extras.targetNames`. target_positions: 3 per vertex. Written atomically.
/// \throw IoError on another extension, a size mismatch or a failed write.
void write_morph_target_gltf(const Mesh& base, std::span<const double> target_positions,
                             const std::filesystem::path& path, const std::string& target_name,
                             double weight = 0);

}  // namespace genusmap::io
