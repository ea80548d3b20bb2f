#pragma once
// Fixtures shared by the tests: small hand-made meshes with known index layouts, scratch folders,
// and access to the public mesh suite in ../shared/meshes.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "mesh.h"

namespace genusmap::test {

inline Mesh tetrahedron() {
  const std::vector<double> p = {1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1};
  const std::vector<Index> t = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};  // outward
  return Mesh(p, t);
}

/// Octahedron; vertices 0..3 are its equator (a loop of edges), 4 the top, 5 the bottom.
inline Mesh octahedron() {
  const std::vector<double> p = {1, 0, 0, 0, 1, 0, -1, 0, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  const std::vector<Index> t = {0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 1, 0, 5, 2, 1, 5, 3, 2, 5, 0, 3, 5};
  return Mesh(p, t);
}

/// Torus with vertex (i, j) at index i * nv + j: i around the hole, j around the tube. For a fixed
/// i, the vertices i * nv + 0 .. i * nv + nv - 1 form a closed edge loop (a meridian).
inline Mesh grid_torus(Index nu, Index nv, double R = 2.0, double r = 0.7) {
  std::vector<double> p;
  std::vector<Index> t;
  for (Index i = 0; i < nu; ++i)
    for (Index j = 0; j < nv; ++j) {
      const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
      p.insert(p.end(), {(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  auto id = [&](Index i, Index j) { return (i % nu) * nv + (j % nv); };
  for (Index i = 0; i < nu; ++i)
    for (Index j = 0; j < nv; ++j)
      t.insert(t.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)});
  return Mesh(p, t);
}

/// A flat n x n grid of squares split in two: an open disk with one boundary loop.
inline Mesh grid_disk(Index n) {
  std::vector<double> p;
  std::vector<Index> t;
  for (Index i = 0; i <= n; ++i)
    for (Index j = 0; j <= n; ++j) p.insert(p.end(), {double(i), double(j), 0.0});
  auto id = [&](Index i, Index j) { return i * (n + 1) + j; };
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j)
      t.insert(t.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)});
  return Mesh(p, t);
}

/// A fresh empty folder under the system temporary folder, named after the test.
inline std::filesystem::path scratch_folder(const std::string& name) {
  const auto folder = std::filesystem::temp_directory_path() / ("genusmap-test-" + name);
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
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

/// Runs the genusmap binary with `arguments` (a shell word list), no standard input.
inline ToolRun run_tool(const std::string& arguments) {
  // CTest runs test cases in parallel processes: every run gets its own capture files.
  static int counter = 0;
  const std::string stem = "genusmap-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  const auto folder = std::filesystem::temp_directory_path();
  const auto out = folder / (stem + ".out"), err = folder / (stem + ".err");
  const std::string command =
      std::string(GENUSMAP_TOOL) + " " + arguments + " > " + out.string() + " 2> " + err.string() + " < /dev/null";
  const int status = std::system(command.c_str());
  ToolRun run{WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out), read_text(err)};
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return run;
}

}  // namespace genusmap::test
