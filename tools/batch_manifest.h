#pragma once
/// The manifest of `genusmap batch`: {"jobs": [{"src": PATH, "dst": PATH, "out": PATH, ...}]}, the
/// optional keys mirroring `genusmap morph`'s options. A manifest is untrusted input: reading it
/// never runs a job, and a bad one is refused with one line (fuzz/fuzz_manifest.cpp).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morph_job.h"

namespace genusmap::cli {

struct BatchEntry {
  MorphJob job;
  nlohmann::json options = nlohmann::json::object();  ///< as given, for the hash and the summary
  std::string error;                                  ///< a defect of the entry itself
};

/// The jobs of a manifest whose bytes are `text`, read from `path` (named in errors; relative job
/// paths are relative to its folder). A bad job is kept with its error (it fails alone).
/// \throw CommandError (invalid input), one line naming `path`, when the text is not valid JSON
/// or not {"jobs": [...]}.
std::vector<BatchEntry> parse_manifest(const std::string& text, const std::string& path);

/// parse_manifest() of the file at `path`. \throw CommandError (invalid input) also when it cannot
/// be read.
std::vector<BatchEntry> read_manifest(const std::string& path);

}  // namespace genusmap::cli
