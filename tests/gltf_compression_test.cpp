// `genusmap morph --quantize` (KHR_mesh_quantization) and `--compress meshopt`
// (EXT_meshopt_compression) as real clients read them: the Khronos glTF-Validator finds nothing;
// three.js (GLTFLoader with its MeshoptDecoder, tests/clients/render_gltf.js) plays the same
// keyframes as the plain file, vertex by vertex within the reported quantization error; Assimp
// 5.2.5 (genusmap's own import) re-imports the plain file but not the quantized one; `genusmap refine`
// refuses a compact file with one line; the bytes do not depend on the thread count.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "mesh_io.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

// KHR_mesh_quantization on one grid of the animation's box: positions to 1/65535 of the largest
// extent, deltas to 1/32767 of it, so a keyframe vertex lies within about 3e-5 of the diagonal; the
// issue's limit is 1e-4 (0.01 %).
constexpr double kMaxPositionError = 1e-4;

std::string words(std::initializer_list<std::string> list) {
  std::string s;
  for (const std::string& w : list) {
    if (!s.empty()) s += ' ';
    s += w;
  }
  return s;
}

bool render_clients_present() {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "three")) return false;
  const char* chromium = std::getenv("CHROMIUM");
  const std::string probe =
      chromium && *chromium ? std::string("test -x '") + chromium + "'" : std::string("command -v chromium");
  return run_command(probe).exit_code == 0;
}

struct Variants {
  std::filesystem::path plain, quantized, meshopt;
  nlohmann::json plain_report, quantized_report, meshopt_report;
};

/// The three files of one morph: plain, --quantize and --compress meshopt, with their reports.
Variants morph_variants(const std::filesystem::path& folder, const std::string& src, const std::string& dst,
                        const std::string& options) {
  Variants v{folder / "plain.glb", folder / "quantized.glb", folder / "meshopt.glb", {}, {}, {}};
  const std::pair<const std::filesystem::path*, nlohmann::json*> runs[] = {
      {&v.plain, &v.plain_report}, {&v.quantized, &v.quantized_report}, {&v.meshopt, &v.meshopt_report}};
  const char* flags[] = {"", "--quantize", "--compress meshopt"};
  for (int i = 0; i < 3; ++i) {
    const ToolRun run =
        run_tool(words({"morph", src, dst, options, flags[i], "-o", runs[i].first->string(), "--json -"}));
    INFO(run.err);
    REQUIRE(wrote_outputs(run));
    *runs[i].second = nlohmann::json::parse(run.out);
  }
  return v;
}

/// The figures every compact report gives, against the plain file.
void check_reports(const Variants& v) {
  const auto plain_bytes = std::filesystem::file_size(v.plain);
  CHECK_FALSE(v.plain_report["output"].contains("max_position_error"));  // the plain report is unchanged
  for (const nlohmann::json* r : {&v.quantized_report, &v.meshopt_report}) {
    const auto& output = (*r)["output"];
    INFO(output.dump());
    CHECK(output["bytes_uncompressed"].get<std::uintmax_t>() == plain_bytes);
    CHECK(output["bytes"].get<std::uintmax_t>() ==
          std::filesystem::file_size(output["file"].get<std::string>()));
    CHECK(output["max_position_error"].get<double>() > 0);  // the grid rounds: never exactly 0
    CHECK(output["max_position_error"].get<double>() <= kMaxPositionError);
  }
  // The plain layout is 48 bytes a vertex and 12 a triangle, the quantized one 24 and 6 (16-bit
  // indices on these parts), the codecs take it further.
  CHECK(double(plain_bytes) / double(std::filesystem::file_size(v.quantized)) >= 1.8);
  // On these small morphs the JSON (the same in both) is a quarter of the file: the codecs' share
  // shows on the 100k pair (bench/compression_bench.cpp).
  CHECK(double(std::filesystem::file_size(v.meshopt)) <
        0.8 * double(std::filesystem::file_size(v.quantized)));
}

/// three.js plays the compact files as the plain one: at t = 0, the middle and the end the same
/// meshes are visible with the same influences, and every vertex three.js computes lies within the
/// reported error (times the box diagonal) of the plain file's, plus float rounding.
void check_three_js(const std::filesystem::path& folder, const Variants& v, const std::string& box,
                    double diagonal) {
  std::string arguments = words({"--out", (folder / "shots").string(), "--size 128 --positions --box", box});
  for (const auto* f : {&v.plain, &v.quantized, &v.meshopt}) {
    arguments += ' ';
    arguments += f->string();
    arguments += ":0,50%,end";
  }
  const ToolRun run = run_client("render_gltf.js", arguments);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const nlohmann::json frames = nlohmann::json::parse(run.out);
  REQUIRE(frames.size() == 9);
  for (int variant = 1; variant < 3; ++variant) {
    const double allowed =
        (variant == 1 ? v.quantized_report : v.meshopt_report)["output"]["max_position_error"].get<double>() *
            diagonal +
        1e-5 * diagonal;
    for (int t = 0; t < 3; ++t) {
      const nlohmann::json& plain = frames[std::size_t(t)];
      const nlohmann::json& compact = frames[std::size_t(3 * variant + t)];
      INFO("variant " << variant << " at " << compact["time"]);
      CHECK(compact["nonWhitePixels"].get<int>() > 0);
      CHECK(compact["meshes"] == plain["meshes"]);
      CHECK(compact["visibleMeshes"] == plain["visibleMeshes"]);
      CHECK(compact["influences"] == plain["influences"]);
      REQUIRE(compact["positions"].size() == plain["positions"].size());
      // The quantized file keeps the plain file's vertex order, the meshopt file has the order its
      // codecs compress best: there every vertex is matched with the nearest one of the same mesh.
      double largest = 0;
      std::size_t vertices = 0;
      for (std::size_t m = 0; m < plain["positions"].size(); ++m) {
        const auto& a = plain["positions"][m];
        const auto& b = compact["positions"][m];
        CHECK(a["name"] == b["name"]);
        const std::vector<double> p = a["positions"].get<std::vector<double>>();
        const std::vector<double> q = b["positions"].get<std::vector<double>>();
        REQUIRE(p.size() == q.size());
        auto distance = [&](std::size_t i, std::size_t j) {
          return std::hypot(p[i] - q[j], p[i + 1] - q[j + 1], p[i + 2] - q[j + 2]);
        };
        for (std::size_t i = 0; i + 2 < p.size(); i += 3, ++vertices) {
          double d = distance(i, i);
          if (variant == 2)
            for (std::size_t j = 0; j + 2 < q.size() && d > allowed; j += 3) d = std::min(d, distance(i, j));
          largest = std::max(largest, d);
        }
      }
      INFO("largest distance " << largest << " over " << vertices << " vertices, allowed " << allowed);
      CHECK(vertices > 100);
      CHECK(largest > 0);  // the files differ: the quantized positions are not the floats
      CHECK(largest <= allowed);
    }
  }
}

}  // namespace

TEST_CASE("compact morph files: validator, three.js, Assimp, refine, threads", "[gltf_compression]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "gltf-validator"))
    FAIL("the glTF-Validator is not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("gltf-compression");
  const auto src = folder / "g2.obj", dst = folder / "g1.obj";
  REQUIRE(run_tool("generate --genus 2 --faces 2000 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + dst.string()).exit_code == 0);
  const Variants v = morph_variants(folder, src.string(), dst.string(), "--frames 6");
  check_reports(v);

  SECTION("the Khronos validator: 0 errors and 0 warnings") {
    const ToolRun run = validate_gltf({v.plain, v.quantized, v.meshopt});
    INFO(run.out);
    CHECK(run.exit_code == 0);
    for (const auto* f : {&v.quantized, &v.meshopt})
      CHECK_THAT(run.out, Catch::Contains(f->string() + ": 0 errors, 0 warnings"));
    const std::string quantized = read_text(v.quantized), meshopt = read_text(v.meshopt);
    CHECK_THAT(quantized, Catch::Contains("\"extensionsRequired\":[\"KHR_mesh_quantization\"]"));
    CHECK_THAT(
        meshopt,
        Catch::Contains("\"extensionsRequired\":[\"KHR_mesh_quantization\",\"EXT_meshopt_compression\"]"));
    CHECK_THAT(meshopt, Catch::Contains("\"fallback\":true"));
  }

  SECTION("three.js plays the same keyframes") {
    if (!render_clients_present()) FAIL("three.js or Chromium is missing: run scripts/clients.sh");
    const TopologyReport a = validate_mesh(io::read_mesh(src).mesh),
                         b = validate_mesh(io::read_mesh(dst).mesh);
    std::string box;
    double diagonal2 = 0;
    std::array<double, 3> lo{}, hi{};
    for (int k = 0; k < 3; ++k) {
      lo[std::size_t(k)] = std::min(a.bbox_min[k], b.bbox_min[k]);
      hi[std::size_t(k)] = std::max(a.bbox_max[k], b.bbox_max[k]);
      diagonal2 += (hi[std::size_t(k)] - lo[std::size_t(k)]) * (hi[std::size_t(k)] - lo[std::size_t(k)]);
    }
    for (int k = 0; k < 3; ++k) box += std::to_string(lo[std::size_t(k)]) + ",";
    for (int k = 0; k < 3; ++k) box += std::to_string(hi[std::size_t(k)]) + (k < 2 ? "," : "");
    // The animation's box holds both ends; allow for keyframes reaching past the inputs' boxes.
    check_three_js(folder, v, box, 1.5 * std::sqrt(diagonal2));
  }

  SECTION("Assimp re-imports the plain file; the compact ones are refused with one line") {
    // genusmap's own import (Assimp 5.2.5 in its helper process) reads the scene at rest: the parts
    // shown at t = 0, node transforms applied, welded. Assimp 5.2.5 does not implement
    // KHR_mesh_quantization (it copies the 16-bit integers into floats byte for byte) nor
    // EXT_meshopt_compression: genusmap's import refuses such files by their extensionsUsed rather
    // than return a wrong mesh.
    const Mesh plain = io::read_mesh(v.plain).mesh;
    const TopologyReport r = validate_mesh(plain);
    CHECK(plain.num_vertices() > 100);
    // t = 0 is SRC: the same box.
    const TopologyReport source = validate_mesh(io::read_mesh(src).mesh);
    for (int k = 0; k < 3; ++k) {
      CHECK(std::abs(r.bbox_min[k] - source.bbox_min[k]) < 1e-4);
      CHECK(std::abs(r.bbox_max[k] - source.bbox_max[k]) < 1e-4);
    }
    CHECK_THROWS_WITH(io::read_mesh(v.quantized), Catch::Contains("uses KHR_mesh_quantization"));
    CHECK_THROWS_WITH(io::read_mesh(v.meshopt), Catch::Contains("uses KHR_mesh_quantization"));
    const ToolRun info = run_tool("info " + v.meshopt.string());
    CHECK(info.exit_code == 3);
    CHECK(std::count(info.err.begin(), info.err.end(), '\n') == 1);
  }

  SECTION("refine refuses a compact file with one line") {
    for (const auto* f : {&v.quantized, &v.meshopt}) {
      const ToolRun run = run_tool(words({"refine", f->string(), "-o", (folder / "refined.glb").string()}));
      INFO(run.err);
      CHECK(run.exit_code != 0);
      CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
      CHECK_THAT(run.err, Catch::Contains("is not refined: refine the file genusmap morph writes without"));
      CHECK_FALSE(std::filesystem::exists(folder / "refined.glb"));
    }
    REQUIRE(
        run_tool(words({"refine", v.plain.string(), "-o", (folder / "refined.glb").string()})).exit_code ==
        0);
  }

  SECTION("the same bytes on 1, 2 and 8 threads") {
    for (const char* flag : {"--quantize", "--compress meshopt"}) {
      std::string first;
      for (const int threads : {1, 2, 8}) {
        const auto out = folder / ("threads-" + std::to_string(threads) + ".glb");
        REQUIRE(wrote_outputs(run_tool(words({"--threads", std::to_string(threads), "morph", src.string(),
                                              dst.string(), "--frames 6", flag, "-o", out.string()}))));
        const std::string bytes = read_text(out);
        if (first.empty()) first = bytes;
        INFO(flag << " on " << threads << " threads");
        CHECK(bytes == first);
      }
      CHECK(first == read_text(std::string(flag) == "--quantize" ? v.quantized : v.meshopt));
    }
  }
}

TEST_CASE("compact morph files on a shared real pair", "[gltf_compression][shared]") {
  const auto meshes = shared_meshes();
  if (meshes.empty()) {
    WARN("../shared/meshes is absent: skipped");
    return;
  }
  const auto folder = scratch_folder("gltf-compression-real");
  const Variants v = morph_variants(folder, (meshes / "kitten-750v.obj").string(),
                                    (meshes / "spot.obj").string(), "--frames 8");
  check_reports(v);
  const ToolRun run = validate_gltf({v.quantized, v.meshopt});
  INFO(run.out);
  CHECK(run.exit_code == 0);
}

TEST_CASE("batch jobs take quantize and compress", "[gltf_compression][batch]") {
  const auto folder = scratch_folder("gltf-compression-batch");
  const auto src = folder / "g1.obj", dst = folder / "g0.obj";
  REQUIRE(run_tool("generate --genus 1 --faces 800 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 800 -o " + dst.string()).exit_code == 0);
  const nlohmann::json manifest = {
      {"jobs",
       {{{"src", "g1.obj"}, {"dst", "g0.obj"}, {"out", "plain.glb"}, {"frames", 4}},
        {{"src", "g1.obj"}, {"dst", "g0.obj"}, {"out", "quantized.glb"}, {"frames", 4}, {"quantize", true}},
        {{"src", "g1.obj"},
         {"dst", "g0.obj"},
         {"out", "meshopt.glb"},
         {"frames", 4},
         {"compress", "meshopt"}},
        {{"src", "g1.obj"}, {"dst", "g0.obj"}, {"out", "draco.glb"}, {"compress", "draco"}}}}};
  write_text(folder / "jobs.json", manifest.dump());
  const ToolRun run = run_tool("batch " + (folder / "jobs.json").string());
  INFO(run.out << run.err);
  const std::vector<nlohmann::json> lines = summary_lines(run.out);
  REQUIRE(lines.size() == 4);
  CHECK(lines[3]["status"] == "failed");
  CHECK_THAT(lines[3]["error"].get<std::string>(), Catch::Contains("compress"));
  const std::string plain = read_text(folder / "plain.glb"), quantized = read_text(folder / "quantized.glb"),
                    meshopt = read_text(folder / "meshopt.glb");
  CHECK(plain.find("KHR_mesh_quantization") == std::string::npos);
  CHECK(quantized.find("KHR_mesh_quantization") != std::string::npos);
  CHECK(meshopt.find("EXT_meshopt_compression") != std::string::npos);
  CHECK(meshopt.size() < quantized.size());
  CHECK(quantized.size() < plain.size());
}
