#pragma once
/// A player for the test suite: evaluates a glTF file's own animation at a time, as an engine
/// would, so that tests check what a viewer shows of an exported morph (tests/morph_animation_test.cpp,
/// the morph and refine command tests). Not part of genusmap's library: tests link it from the
/// genusmap_test_support target.
#include <cstddef>
#include <filesystem>
#include <vector>

#include "mesh.h"

namespace genusmap::io {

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
