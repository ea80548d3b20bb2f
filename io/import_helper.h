// The helper program that imports a file through Assimp on genusmap's behalf (assimp_reader.cpp).
// Internal: not installed.
#pragma once

namespace genusmap::io {

/// `genusmap-import FILE`: imports FILE and writes the scene's arrays, or the one-line reason it
/// cannot be read, to standard output in the reader's packet format. Returns the exit status.
int import_helper_main(int argc, char** argv);

}  // namespace genusmap::io
