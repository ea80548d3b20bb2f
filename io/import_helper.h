// The import helper process: the reader (assimp_reader.cpp) runs Assimp in `genusmap-import`, a
// program of its own, so that a loader crashing, hanging or leaking on a malformed file takes only
// that process with it. Internal: not installed.
#pragma once
#include <filesystem>

#include "assimp_scene.h"

namespace genusmap::io {

/// import_scene(path) run by the helper process and its arrays sent back through a pipe; in this
/// process when there is no helper (GENUSMAP_IMPORT_HELPER set empty, or none found or started).
/// \throw IoError naming the file and the defect, also when the helper crashed on it or did not
///        finish in time.
SceneArrays import_isolated(const std::filesystem::path& path);

/// `genusmap-import FILE`: imports FILE and writes the scene's arrays, or the one-line reason it
/// cannot be read, to standard output in the reader's packet format. Returns the exit status.
int import_helper_main(int argc, char** argv);

}  // namespace genusmap::io
