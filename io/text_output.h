#pragma once
// Internal helpers for the text writers: shortest round-trip numbers (exact and locale-free, so
// the same mesh always gives the same bytes) and checked file output.
#include <charconv>
#include <filesystem>
#include <fstream>
#include <string>

#include "errors.h"
#include "mesh_io.h"

namespace genusmap::io::detail {

inline void append_number(std::string& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

inline void append_number(std::string& out, Index value) {
  char buffer[16];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

/// Writes bytes to `temporary`, reporting failures against `target`, the name the user gave.
inline void write_bytes(const std::filesystem::path& temporary, const std::filesystem::path& target,
                        const std::string& bytes) {
  std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  out.close();
  if (!out) throw IoError(file_message(target, "cannot write (disk full or not writable)"));
}

}  // namespace genusmap::io::detail
