#pragma once
// Fixtures shared by the tests: small hand-made meshes with known index layouts, scratch folders,
// and access to the public mesh suite in ../shared/meshes.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "mesh.h"

namespace genusmap::test {

/// The folders scratch_folder made, removed when the test process ends; kept when the
/// environment sets GENUSMAP_KEEP_TEST_FILES (to look at what a failing test wrote).
struct ScratchFolders {
  std::vector<std::filesystem::path> made;
  ~ScratchFolders() {
    if (std::getenv("GENUSMAP_KEEP_TEST_FILES")) return;
    std::error_code ignored;
    for (const auto& folder : made) std::filesystem::remove_all(folder, ignored);
  }
};
inline ScratchFolders& scratch_folders() {
  static ScratchFolders folders;
  return folders;
}

/// A fresh empty folder under the system temporary folder, named after the test and this process
/// (two test runs on one machine do not share it), removed at exit (see ScratchFolders).
inline std::filesystem::path scratch_folder(const std::string& name) {
  std::string leaf = "genusmap-test-";
  leaf += name;
  leaf += '-';
  leaf += std::to_string(::getpid());
  const auto folder = std::filesystem::temp_directory_path() / leaf;
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  scratch_folders().made.push_back(folder);
  return folder;
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// ../shared/meshes beside the repository, or empty when it is absent (tests then skip).
inline std::filesystem::path shared_meshes() {
  const std::filesystem::path folder = GENUSMAP_SHARED_MESHES;
  return std::filesystem::is_directory(folder) ? folder : std::filesystem::path();
}

/// What one run of the genusmap binary printed and returned.
struct ToolRun {
  int exit_code;
  std::string out, err;
};

/// Runs a shell command, no standard input, and captures what it printed.
inline ToolRun run_command(const std::string& shell_command) {
  // CTest runs test cases in parallel processes: every run gets its own capture files.
  static int counter = 0;
  const std::string stem = "genusmap-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const auto folder = std::filesystem::temp_directory_path();
  const auto out = folder / (stem + ".out"), err = folder / (stem + ".err");
  std::string command = shell_command;
  command += " > ";
  command += out.string();
  command += " 2> ";
  command += err.string();
  command += " < /dev/null";
  const int status = std::system(command.c_str());
  ToolRun run{WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out), read_text(err)};
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return run;
}

/// Runs one of the Node.js clients in tests/clients (a script name and its shell word list).
inline ToolRun run_client(const std::string& script, const std::string& arguments) {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  std::string command = "node ";
  command += (clients / script).string();
  command += ' ';
  command += arguments;
  return run_command(command);
}

/// The Khronos glTF-Validator (tests/clients/validate_gltf.js) on the files: one line per file with
/// its counts on standard output; exit 0 when none has an error or a warning.
inline ToolRun validate_gltf(const std::vector<std::filesystem::path>& files) {
  std::string arguments;
  for (const auto& f : files) {
    arguments += ' ';
    arguments += f.string();
  }
  return run_client("validate_gltf.js", arguments);
}

/// Pairs of the shared meshes of different genus every map and morph test runs on.
inline const std::vector<std::pair<const char*, const char*>>& shared_pairs_of_different_genus() {
  static const std::vector<std::pair<const char*, const char*>> pairs = {
      {"torus-25v.obj", "sphere-382v.obj"},   {"kitten-750v.obj", "spot.obj"},
      {"fertility.off", "3holes.off"},        {"skull-5k.obj", "bunny-3k.off"},
      {"cube-26v.obj", "torus-1600v.obj"},    {"fandisk.off", "torus-2304v.obj"},
      {"armadillo-14k.obj", "fertility.off"}, {"torus-25v.obj", "bunny-30k.obj"},
  };
  return pairs;
}

/// Runs the genusmap binary with `arguments` (a shell word list), no standard input.
inline ToolRun run_tool(const std::string& arguments) {
  std::string command = GENUSMAP_TOOL;
  command += ' ';
  command += arguments;
  return run_command(command);
}

/// A `map` or `morph` run that did its work and wrote its outputs: exit 0, or exit 1 with the one
/// line naming the quality checks its result fails ("genusmap morph: check failed: ..."). For the
/// tests of what the outputs hold: today's map misses the quality limits on many pairs; the tests
/// of the checks themselves (quality_cli_test.cpp) require the exact outcome.
inline bool wrote_outputs(const ToolRun& run) {
  return run.exit_code == 0 || (run.exit_code == 1 && std::count(run.err.begin(), run.err.end(), '\n') == 1 &&
                                run.err.find(": check failed: ") != std::string::npos);
}

/// A `batch` run (summary on standard output) whose every failed job failed only its quality checks.
inline bool batch_wrote_outputs(const ToolRun& run) {
  if (run.exit_code != 0 && run.exit_code != 1) return false;
  std::istringstream in(run.out);
  for (std::string line; std::getline(in, line);)
    if (line.find("\"status\":\"failed\"") != std::string::npos &&
        line.find("\"error\":\"check failed: ") == std::string::npos)
      return false;
  return true;
}

/// The JSON lines of a `batch` summary.
inline std::vector<nlohmann::json> summary_lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

}  // namespace genusmap::test
