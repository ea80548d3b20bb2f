// Assimp's import of a mesh file as flat arrays, with its refusals in genusmap's words. The reader
// (assimp_reader.cpp) runs it in the import helper process (import_helper.h). Internal: not
// installed.
#pragma once
#include <array>
#include <filesystem>
#include <vector>

#include "mesh.h"

namespace genusmap::io {

/// What the reader takes from Assimp's scene: every mesh's vertices, in order, and its triangles
/// as indices into that list.
struct SceneArrays {
  std::vector<double> positions;
  std::vector<Index> triangles;
  Index skipped_primitives = 0;  ///< points, lines and polygons Assimp did not triangulate
  bool per_corner = false;       ///< one vertex per face corner (OBJ as Assimp loads it, STL)
};

/// Assimp's import of the file: all meshes, node transforms applied, polygons triangulated.
/// \throw IoError naming the file and the defect.
SceneArrays import_scene(const std::filesystem::path& path);

/// The `v` lines of an OBJ file, parsed with the very function Assimp's OBJ parser uses, so that
/// positions compare bit for bit. Empty when a `v` line does not hold three numbers.
std::vector<std::array<float, 3>> obj_file_vertices(const std::filesystem::path& path);

}  // namespace genusmap::io
