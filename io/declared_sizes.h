// The data of a PLY, OFF or binary STL file checked against the counts its header declares, before
// Assimp reads the file (assimp_reader.cpp). Internal: not installed.
#pragma once
#include <filesystem>
#include <string>

namespace genusmap::io {

/// Why the file cannot hold the data its header declares, or what Assimp's loader would get wrong
/// on it (a malformed PLY header, an OFF face Assimp would clamp or drop); empty when there is no
/// such defect, and for extensions other than .ply, .off and .stl. Time linear in the file's size,
/// whatever the declared counts. ext: lower case, with the dot (lower_extension()).
std::string declared_size_defect(const std::filesystem::path& path, const std::string& ext);

}  // namespace genusmap::io
