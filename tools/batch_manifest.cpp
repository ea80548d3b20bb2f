#include "batch_manifest.h"

#include <filesystem>
#include <ios>
#include <stdexcept>

#include "cli_common.h"
#include "files.h"
#include "mesh_io.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// Directions are given as "X,Y,Z" or [x, y, z], passed on as the command line would give them.
std::string direction_text(const std::string& key, const nlohmann::json& value) {
  if (value.is_string()) return value.get<std::string>();
  std::string direction;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!value[k].is_number()) throw std::invalid_argument("'" + key + "' must be X,Y,Z");
    if (k) direction += ',';
    direction += std::to_string(value[k].get<double>());
  }
  return direction;
}

/// One job of the manifest into `e`. \throw std::invalid_argument naming the defect.
void read_job(const nlohmann::json& j, const std::filesystem::path& folder, BatchEntry& e) {
  auto resolve = [&](const std::string& p) {
    const std::filesystem::path q(p);
    return (q.is_absolute() ? q : folder / q).lexically_normal().string();
  };
  if (!j.is_object()) throw std::invalid_argument("a job is not an object");
  for (const char* key : {"src", "dst", "out"})
    if (!j.contains(key) || !j[key].is_string())
      throw std::invalid_argument(std::string("'") + key + "' must be a path");
  e.job.source = resolve(j["src"]);
  e.job.target = resolve(j["dst"]);
  e.job.out = resolve(j["out"]);
  for (const auto& [key, value] : j.items()) {
    if (key == "src" || key == "dst" || key == "out") continue;
    if (key == "frames" && value.is_number_integer()) {
      e.job.frames = value.get<int>();
    } else if (key == "duration" && value.is_number()) {
      e.job.duration = value.get<double>();
    } else if ((key == "src_up" || key == "src_view" || key == "dst_up" || key == "dst_view") &&
               (value.is_string() || (value.is_array() && value.size() == 3))) {
      (key == "src_up"     ? e.job.src_up
       : key == "src_view" ? e.job.src_view
       : key == "dst_up"   ? e.job.dst_up
                           : e.job.dst_view) = direction_text(key, value);
    } else if (key == "subdiv" && value.is_number_integer()) {
      e.job.subdiv = value.get<int>();
    } else if (key == "subdiv_scheme" && value.is_string()) {
      e.job.subdiv_scheme = value.get<std::string>();
    } else if (key == "preview" && value.is_string()) {
      e.job.preview = resolve(value.get<std::string>());
    } else if (key == "embed_textures" && value.is_boolean()) {
      e.job.embed_textures = value.get<bool>();
    } else if (key == "quantize" && value.is_boolean()) {
      e.job.quantize = value.get<bool>();
    } else if (key == "compress" && value.is_string() && value.get<std::string>() == "meshopt") {
      e.job.compress = value.get<std::string>();
    } else if (key == "align" && (value == "auto" || value == "none")) {
      e.job.align = value.get<std::string>();
    } else if (key == "morph_space" && (value == "target" || value == "aligned")) {
      e.job.morph_space = value.get<std::string>();
    } else if (key == "landmarks" && value.is_string()) {
      e.job.landmarks = resolve(value.get<std::string>());
    } else {
      throw std::invalid_argument("unknown key or wrong type: '" + key + "'");
    }
    // Kept only once accepted: an entry with an error is never hashed, and copying a refused value
    // would recurse through however deeply the manifest nests it.
    e.options[key] = value;
  }
}

}  // namespace

std::vector<BatchEntry> parse_manifest(const std::string& text, const std::string& path) {
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw CommandError{kExitInvalidInput,
                       gm::io::file_message(path, std::string("not valid JSON: ") + e.what())};
  }
  if (!manifest.is_object() || !manifest.contains("jobs") || !manifest["jobs"].is_array())
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, "expected {\"jobs\": [...]}")};
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<BatchEntry> entries;
  for (const nlohmann::json& j : manifest["jobs"]) {
    BatchEntry e;
    try {
      read_job(j, folder, e);
    } catch (const std::exception& x) {
      e.error = x.what();
    }
    entries.push_back(std::move(e));
  }
  return entries;
}

std::vector<BatchEntry> read_manifest(const std::string& path) {
  const std::string text = gm::io::file_bytes(path);
  if (text.empty() && !std::filesystem::exists(path))
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, "cannot read the manifest")};
  return parse_manifest(text, path);
}

}  // namespace genusmap::cli
