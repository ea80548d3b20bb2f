#pragma once
/// Small file helpers shared by the readers, the writers and the tool.
#include <filesystem>
#include <string>

namespace genusmap::io {

/// The extension of `path` with its dot, in lower case ("" when it has none): ".obj", ".glb".
std::string lower_extension(const std::filesystem::path& path);

/// Every byte of the file at `path`; empty when it cannot be opened or read (a folder) (callers that must
/// tell an empty file from a missing one check the file first).
std::string file_bytes(const std::filesystem::path& path);

}  // namespace genusmap::io
