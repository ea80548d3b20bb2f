// A corpus of malformed inputs, generated here, run through the genusmap binary the way a build farm
// runs it: every command that would write a file (`loops -o`, `morph -o` with the bad mesh as source
// or target) must exit 3 with exactly one line on standard error that names the file and the defect,
// leave no output (nor temporary) behind, and finish within seconds and far below a gigabyte, however
// large the counts the file declares.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>

#include "mesh_io.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

/// The time bound is a hang guard, below the import watchdog's 30 s (a file that makes a reader run
/// away is caught by it), not a speed figure: under AddressSanitizer on a loaded two-core machine a
/// prompt refusal has taken up to 4.6 s.
constexpr double kHangGuardSeconds = 15.0;

namespace {

/// One run of the binary: its exit code, what it printed, its wall time and peak memory.
struct MeasuredRun {
  int exit_code = -1;
  std::string out, err;
  double seconds = 0;
  long max_rss_kb = 0;
};

/// Runs the genusmap binary with these arguments (no shell), measuring this one child.
MeasuredRun run_measured(const std::vector<std::string>& arguments, const std::filesystem::path& folder) {
  const auto out_path = folder / "stdout.txt", err_path = folder / "stderr.txt";
  std::vector<std::string> words = {GENUSMAP_TOOL};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  const pid_t child = ::fork();
  if (child == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(in, STDIN_FILENO);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  MeasuredRun run;
  int status = 0;
  rusage usage{};
  REQUIRE(child > 0);
  while (::wait4(child, &status, 0, &usage) < 0 && errno == EINTR) {
  }
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.max_rss_kb = usage.ru_maxrss;
  run.out = read_text(out_path);
  run.err = read_text(err_path);
  std::filesystem::remove(out_path);
  std::filesystem::remove(err_path);
  return run;
}

// ---- Writing bad files ----------------------------------------------------------------------

template <class T>
void append(std::string& bytes, T value) {
  bytes.append(reinterpret_cast<const char*>(&value), sizeof value);
}

/// A binary STL of these triangles (9 floats each).
std::string binary_stl(const std::vector<float>& corners, std::uint32_t declared) {
  std::string out(80, ' ');
  append(out, declared);
  for (std::size_t t = 0; t + 9 <= corners.size(); t += 9) {
    for (int k = 0; k < 3; ++k) append(out, 0.0f);
    for (int k = 0; k < 9; ++k) append(out, corners[t + k]);
    append(out, std::uint16_t{0});
  }
  return out;
}

/// Corners of a closed tetrahedron, counter-clockwise from outside, 9 floats per face.
std::vector<float> tetrahedron_corners() {
  const float p[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  std::vector<float> out;
  for (const auto& f : faces)
    for (const int v : f) out.insert(out.end(), p[v], p[v] + 3);
  return out;
}

/// A GLB holding one triangle primitive: float positions (3 per vertex) and uint32 indices, each
/// accessor declaring the given count whatever the buffer holds.
std::string glb(const std::vector<float>& positions, const std::vector<std::uint32_t>& indices,
                std::uint64_t position_count, std::uint64_t index_count) {
  std::string bin;
  for (const float x : positions) append(bin, x);
  const std::size_t index_offset = bin.size();
  for (const std::uint32_t i : indices) append(bin, i);
  while (bin.size() % 4) bin += '\0';
  std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
                     R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)";
  json += R"("buffers":[{"byteLength":)" + std::to_string(bin.size()) + "}],";
  json += R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":)" + std::to_string(index_offset) +
          R"(},{"buffer":0,"byteOffset":)" + std::to_string(index_offset) + R"(,"byteLength":)" +
          std::to_string(bin.size() - index_offset) + "}],";
  json += R"("accessors":[{"bufferView":0,"componentType":5126,"type":"VEC3","count":)" +
          std::to_string(position_count) + R"(,"min":[0,0,0],"max":[1,1,1]},)";
  json += R"({"bufferView":1,"componentType":5125,"type":"SCALAR","count":)" + std::to_string(index_count) +
          "}]}";
  while (json.size() % 4) json += ' ';
  std::string out = "glTF";
  append(out, std::uint32_t{2});
  append(out, std::uint32_t(12 + 8 + json.size() + 8 + bin.size()));
  append(out, std::uint32_t(json.size()));
  out += "JSON";
  out += json;
  append(out, std::uint32_t(bin.size()));
  out += std::string("BIN\0", 4);
  out += bin;
  return out;
}

const std::vector<float> kTetrahedronPositions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
const std::vector<std::uint32_t> kTetrahedronIndices = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3};

const std::string kTetrahedronVertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
const std::string kTetrahedronFaces = "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";

std::string ascii_ply(const std::string& vertex_count, const std::string& face_count,
                      const std::string& body) {
  return "ply\nformat ascii 1.0\nelement vertex " + vertex_count +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + face_count +
         "\nproperty list uchar int vertex_indices\nend_header\n" + body;
}
const std::string kPlyVertices = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
const std::string kPlyFaces = "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n";

std::string binary_ply_header(std::uint64_t vertices, std::uint64_t faces) {
  return "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(faces) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

const std::string kOffVertices = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
const std::string kOffFaces = "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n";

/// One malformed file and the word its error must contain.
struct BadFile {
  std::string name;
  std::string bytes;
  std::string keyword;
  bool unreadable = true;         ///< read_mesh refuses it (else it reads, but is no closed surface)
  std::string open_keyword = {};  ///< what `morph` (which takes open surfaces) says instead, if it differs
  bool morph_takes = false;       ///< `morph` takes it (an open file of several parts): not refused there
};

std::string cut(const std::string& bytes, double fraction) {
  return bytes.substr(0, std::size_t(bytes.size() * fraction));
}

/// Every regular file in the folder, and everything else in it, by name.
std::vector<std::string> listing(const std::filesystem::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder))
    names.push_back(entry.path().lexically_relative(folder).string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST_CASE("malformed input: one clear line, exit 3, no output, seconds and megabytes", "[malformed]") {
  const auto folder = scratch_folder("malformed");
  const auto bad_folder = folder / "bad", out_folder = folder / "out";
  std::filesystem::create_directories(bad_folder);
  std::filesystem::create_directories(out_folder);

  // Good meshes: the partner of a morph, and the files the truncated cases are cut from.
  const auto good = folder / "good.obj";
  for (const char* ext : {"obj", "ply", "off", "glb"}) {
    const ToolRun made =
        run_tool("generate --genus 1 --faces 500 -o " + (folder / ("good." + std::string(ext))).string());
    REQUIRE(made.exit_code == 0);
  }
  const std::string good_obj = read_text(good), good_ply = read_text(folder / "good.ply"),
                    good_off = read_text(folder / "good.off"), good_glb = read_text(folder / "good.glb");
  // The STL and GLB builders make readable files when nothing is wrong with the data.
  write_text(folder / "tetrahedron.stl", binary_stl(tetrahedron_corners(), 4));
  write_text(folder / "tetrahedron.glb", glb(kTetrahedronPositions, kTetrahedronIndices, 4, 12));
  for (const char* sane : {"tetrahedron.stl", "tetrahedron.glb"}) {
    INFO(sane);
    const ToolRun info = run_tool("info " + (folder / sane).string());
    CHECK(info.exit_code == 0);
    CHECK_THAT(info.out, Catch::Contains("genus              0"));
  }

  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<float> nan_stl = tetrahedron_corners(), nan_glb = kTetrahedronPositions;
  nan_stl[4] = nan;
  nan_glb[7] = nan;
  std::vector<float> inf_glb = kTetrahedronPositions;
  inf_glb[2] = -inf;
  std::vector<std::uint32_t> far_index = kTetrahedronIndices;
  far_index[5] = 7;
  const std::size_t first_face = good_obj.find("\nf ");
  const std::string cut_in_faces =
      good_obj.substr(0, good_obj.find("\nf ", (first_face + good_obj.size()) / 2));
  // Every corner on one line: four faces of zero area closing up like a tetrahedron.
  const std::string flat = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\n" + kTetrahedronFaces;

  const std::vector<BadFile> files = {
      // Truncated files.
      // OBJ declares no counts: cut in its face list, the surface is open; before it, it has no faces.
      // `loops` needs a closed surface; `morph` closes the holes and pairs the parts, so it takes it.
      {"truncated.obj", cut_in_faces, "not closed", false, "", true},
      {"truncated-before-faces.obj", good_obj.substr(0, first_face), "no faces"},
      {"truncated.ply", cut(good_ply, 0.6), "truncated"},
      {"truncated-ascii.ply", ascii_ply("4", "4", kPlyVertices + "3 0 2 1\n3 0 1 3\n"), "truncated"},
      {"truncated.off", cut(good_off, 0.6), "truncated"},
      {"truncated-in-vertices.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n", "truncated"},
      {"truncated.stl", cut(binary_stl(tetrahedron_corners(), 4), 0.6), "truncated"},
      {"truncated.glb", cut(good_glb, 0.6), "truncated"},
      // NaN and infinite coordinates.
      {"nan.ply", ascii_ply("4", "4", "0 0 0\n1 nan 0\n0 1 0\n0 0 1\n" + kPlyFaces), "NaN"},
      {"inf.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 inf\n" + kOffFaces, "infinite"},
      {"minus-inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 -inf\n" + kTetrahedronFaces, "infinite"},
      {"nan.stl", binary_stl(nan_stl, 4), "NaN"},
      {"nan.glb", glb(nan_glb, kTetrahedronIndices, 4, 12), "NaN"},
      {"inf.glb", glb(inf_glb, kTetrahedronIndices, 4, 12), "infinite"},
      // Face indices out of range, and negative ones.
      {"out-of-range.obj", kTetrahedronVertices + "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 9\n", "out of range"},
      {"out-of-range.ply", ascii_ply("4", "4", kPlyVertices + "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 7\n"),
       "out of range"},
      {"out-of-range.off", "OFF\n4 4 0\n" + kOffVertices + "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 7\n",
       "out of range"},
      {"out-of-range.glb", glb(kTetrahedronPositions, far_index, 4, 12), "out of range"},
      {"negative.obj", kTetrahedronVertices + "f 1 3 2\nf 1 2 4\nf 2 3 4\nf -1 -2 -9\n", "out of range"},
      {"negative.ply", ascii_ply("4", "4", kPlyVertices + "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 -1\n"),
       "out of range"},
      {"negative.off", "OFF\n4 4 0\n" + kOffVertices + "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 -3\n", "negative"},
      // Headers declaring 10^9 elements in files of a few hundred bytes.
      {"billion.obj", kTetrahedronVertices + "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 1000000000\n", "out of range"},
      {"billion-vertices.ply", ascii_ply("1000000000", "4", kPlyVertices + kPlyFaces), "1000000000"},
      {"billion-faces.ply", ascii_ply("4", "1000000000", kPlyVertices + kPlyFaces), "1000000000"},
      {"billion-binary.ply", binary_ply_header(1000000000, 4) + std::string(200, '\0'), "1000000000"},
      {"billion-vertices.off", "OFF\n1000000000 4 0\n" + kOffVertices + kOffFaces, "1000000000"},
      {"billion-faces.off", "OFF\n4 1000000000 0\n" + kOffVertices + kOffFaces, "1000000000"},
      // OFF without its keyword: Assimp takes the counts from the first numbers.
      {"billion-no-keyword.off", "1000000000 4 0\n" + kOffVertices + kOffFaces, "1000000000"},
      {"billion.stl", binary_stl(tetrahedron_corners(), 1000000000), "1000000000"},
      {"billion.glb", glb(kTetrahedronPositions, kTetrahedronIndices, 1000000000, 12), "out of range"},
      // Empty files.
      {"empty.obj", "", "empty"},
      {"empty.ply", "", "empty"},
      {"empty.glb", "", "empty"},
      // Zero-area faces only; duplicated faces.
      {"zero-area.obj", flat, "zero area", false},
      {"duplicated-face.obj", kTetrahedronVertices + kTetrahedronFaces + "f 2 3 4\n",
       "1 face repeats the three vertices", false},
      {"duplicated-all.obj", kTetrahedronVertices + kTetrahedronFaces + kTetrahedronFaces,
       "4 faces repeat the three vertices", false},
      {"duplicated-pair.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n", "at least 4", false},
  };

  std::string garbage(2048, '\0');
  std::uint32_t state = 20240611;
  for (char& c : garbage) c = char((state = state * 1664525u + 1013904223u) >> 24);
  std::vector<BadFile> all = files;
  for (const char* ext : {"obj", "ply", "off", "stl", "glb", "gltf"})
    all.push_back({std::string("garbage.") + ext, garbage, "", true});

  for (const BadFile& bad : all) {
    const auto path = bad_folder / bad.name;
    write_text(path, bad.bytes);
  }
  // A directory given as the input.
  std::filesystem::create_directories(bad_folder / "folder.obj");
  all.push_back({"folder.obj", "", "directory", true});

  const auto out_obj = out_folder / "out.obj", out_glb = out_folder / "out.glb";
  for (const BadFile& bad : all) {
    const std::string path = (bad_folder / bad.name).string();
    std::vector<std::vector<std::string>> commands = {
        {"loops", path, "-o", out_obj.string()},
        {"morph", path, good.string(), "-o", out_glb.string(), "--frames", "3", "--frames-dir",
         (out_folder / "frames").string()},
        {"morph", good.string(), path, "-o", out_glb.string(), "--frames", "3"},
    };
    if (bad.morph_takes) commands.resize(1);
    if (bad.unreadable) commands.push_back({"info", path});
    for (const auto& command : commands) {
      INFO(bad.name << ": genusmap " << command[0] << (command[1] == path ? " BAD" : " GOOD BAD"));
      const MeasuredRun run = run_measured(command, folder);
      INFO("stderr: " << run.err);
      CHECK(run.exit_code == 3);
      CHECK(run.out.empty());
      CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
      CHECK_THAT(run.err, Catch::StartsWith("genusmap: error: " + path + ": "));
      CHECK_THAT(run.err,
                 Catch::Contains(command[0] == "morph" && !bad.open_keyword.empty() ? bad.open_keyword
                                                                                    : bad.keyword));
      CHECK(listing(out_folder).empty());
      CHECK(run.seconds < kHangGuardSeconds);
      CHECK(run.max_rss_kb < 1024 * 1024);
    }
    if (bad.morph_takes) {
      INFO(bad.name << ": genusmap morph BAD GOOD");
      const MeasuredRun run =
          run_measured({"morph", path, good.string(), "-o", out_glb.string(), "--frames", "3"}, folder);
      INFO("stderr: " << run.err);
      CHECK((run.exit_code == 0 || run.exit_code == 1));  // 1: written, a quality check failed
      CHECK(std::filesystem::exists(out_glb));
      std::filesystem::remove(out_glb);
    }
  }
}

TEST_CASE("malformed input: geometry too degenerate for the loop search writes nothing", "[malformed]") {
  // A closed genus-1 surface (a 3 x 3 torus folded flat onto y = 0, two vertices at one position)
  // whose fair Morse function, seen along (1, 1, 1), has a single 2-fold saddle: its Reeb graph has
  // no cycle for the tunnel. Found by fuzz_loops; the loop search used to return no loop at all.
  const auto folder = scratch_folder("malformed-degenerate");
  const auto out_folder = folder / "out";
  std::filesystem::create_directories(out_folder);
  const auto bad = folder / "folded-torus.off";
  write_text(bad,
             "OFF\n9 18 0\n1.2 0 0\n-0.45000000000000034 -0 -0.17320508075688767\n"
             "0.89999999999999991 0 -0.17320508075688767\n-0.59999999999999976 0 0\n"
             "-0.44999999999999979 0 0.17320508075688776\n-0.44999999999999973 0 -0.17320508075688767\n"
             "-0.60000000000000053 -0 0\n-0.4500000000000004 -0 0.17320508075688776\n"
             "-0.45000000000000034 -0 -0.17320508075688767\n"
             "3 0 3 4\n3 0 4 1\n3 1 4 5\n3 5 3 1\n3 3 2 1\n3 2 3 0\n3 3 6 7\n3 3 7 4\n3 4 7 8\n"
             "3 4 8 5\n3 5 8 6\n3 5 6 3\n3 6 0 1\n3 6 1 7\n3 7 1 2\n3 7 2 8\n3 8 2 0\n3 8 0 6\n");
  const ToolRun info = run_tool("info --json " + bad.string());
  REQUIRE(info.exit_code == 0);
  REQUIRE_THAT(info.out, Catch::Contains("\"genus\": 1"));
  const auto good = folder / "good.obj";
  REQUIRE(run_tool("generate --genus 1 --faces 500 -o " + good.string()).exit_code == 0);
  const std::string up = "-0.20857,-0.579362,0.787933", view = "0.57735,0.57735,0.57735";
  for (const auto& command : std::vector<std::vector<std::string>>{
           {"loops", bad.string(), "--up", up, "--view", view, "-o", (out_folder / "out.obj").string()},
           {"map", bad.string(), good.string(), "--src-up", up, "--src-view", view, "-o",
            (out_folder / "out.glb").string()},
           {"morph", bad.string(), good.string(), "--src-up", up, "--src-view", view, "--frames", "3", "-o",
            (out_folder / "out.glb").string()},
           {"morph", good.string(), bad.string(), "--dst-up", up, "--dst-view", view, "--frames", "3", "-o",
            (out_folder / "out.glb").string()}}) {
    INFO("genusmap " << command[0] << " " << command[1]);
    const MeasuredRun run = run_measured(command, folder);
    INFO("stderr: " << run.err);
    CHECK(run.exit_code == 3);
    CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
    CHECK_THAT(run.err, Catch::StartsWith("genusmap: error: " + bad.string() + ": "));
    CHECK_THAT(run.err, Catch::Contains("degenerate"));
    CHECK(listing(out_folder).empty());
    CHECK(run.seconds < kHangGuardSeconds);
  }
}
