// Assimp's import of a mesh file as flat arrays, with its refusals in genusmap's words. The reader
// (assimp_reader.cpp) runs it in the import helper process (import_helper.h). Internal: not
// installed.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "mesh.h"
#include "surface_attributes.h"

namespace genusmap::io {

/// What the reader takes from Assimp's scene: every mesh's vertices, in order, and its triangles
/// as indices into that list.
struct SceneArrays {
  std::vector<double> positions;
  std::vector<Index> triangles;
  Index skipped_primitives = 0;  ///< points, lines and polygons Assimp did not triangulate
  bool per_corner = false;       ///< one vertex per face corner (OBJ as Assimp loads it, STL)
  /// UV sets 0 and 1 per vertex of `positions` (2 each, v as Assimp gives it: 0 at the bottom of
  /// the image), and RGBA colour set 0 (4 each); empty when no mesh of the file has them. A mesh
  /// without a set the others have gets (0, 0) and opaque white.
  std::array<std::vector<float>, 2> uv;
  std::vector<float> color;
  bool has_material = false;            ///< the first face-bearing mesh has a material of the file's own
  SurfaceMaterial material;             ///< that material (texture path absolute, embedded bytes copied)
  std::uint64_t materials_dropped = 0;  ///< further distinct materials of face-bearing meshes
};

/// Assimp's import of the file: all meshes, node transforms applied, polygons triangulated, with
/// their UVs, colours and material. The geometry is the same as without them: materials are read
/// before the post-processing steps, which then run on a scene without materials as before.
/// \throw IoError naming the file and the defect.
SceneArrays import_scene(const std::filesystem::path& path);

/// The `v` lines of an OBJ file, parsed with the very function Assimp's OBJ parser uses, so that
/// positions compare bit for bit. Empty when a `v` line does not hold three numbers.
std::vector<std::array<float, 3>> obj_file_vertices(const std::filesystem::path& path);

}  // namespace genusmap::io
