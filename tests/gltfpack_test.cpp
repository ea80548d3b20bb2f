// gltfpack (npm, pinned in tests/clients/package-lock.json) on genusmap's animated morph GLB, then
// the Khronos glTF-Validator and three.js on what it wrote: the flags that keep a morph valid and
// playing, and the failure of the default flags.
//
// Why gltfpack's default output is invalid: gltfpack merges the meshes of sibling nodes that carry no
// transform of their own in the file (no translation, rotation, scale, matrix or weights) into one
// mesh on the first of them, and it does so although those nodes are animated. In a morph whose
// topology changes, node "fixed" and every part node shown at rest (first keyframe 0) are such
// nodes: a part shown at rest has the default scale (1,1,1), which is not written. Their meshes all
// end up on "fixed"; the other nodes keep their channels and lose their mesh, so each of their
// `weights` channels is an ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS error (n - 1 errors for
// n such nodes), and the merged parts are drawn through the whole animation, since their STEP scale
// channels now animate empty nodes. `-kn` keeps named nodes apart (genusmap names every node).
// `-af 0` keeps the keyframe times: gltfpack otherwise resamples animation at 30 Hz, which moves
// every STEP visibility switch onto the 30 Hz grid, up to 1/30 s away from the keyframe at which
// the parts change, so for that long the parts of the wrong keyframe are shown.
//
// What gltfpack keeps with `-kn -af 0`: the nodes, meshes and channels one for one, positions as
// 14-bit integers (KHR_mesh_quantization) unless -noq, and the morph weights as 8-bit unorm values
// whatever the flags (so a weight is off by at most half of 1/255, and exact at 0 and 1).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// The flags a game pipeline runs gltfpack with, each behind `-kn -af 0`: quantized (the default),
/// floats kept (-noq), meshopt-compressed (-c) and more compressed (-cc).
const char* const kValidFlags[] = {"-kn -af 0", "-kn -af 0 -noq", "-kn -af 0 -c", "-kn -af 0 -cc"};

/// gltfpack stores animated morph weights as 8-bit unorm values (with every flag): half a step.
constexpr double kWeightTolerance = 0.5 / 255 + 1e-6;

/// Sizes measured on gltfpack 1.3.0, genusmap GLB over gltfpack's (generated genus 2 -> 0 at 4000
/// faces; torus-2304v -> spot, skull-5k -> cow, fertility -> elephant, spot -> cow): `-kn -af 0`
/// 2.02x, 2.02x, 1.95x, 1.98x, 1.99x; `-kn -af 0 -cc` 4.90x, 4.67x, 4.42x, 4.44x, 4.83x. The limits
/// sit below the smallest of them.
constexpr double kMinQuantizedRatio = 1.8;
constexpr double kMinCompressedRatio = 4.0;

std::filesystem::path gltfpack_cli() {
  return std::filesystem::path(GENUSMAP_CLIENTS) / "node_modules" / "gltfpack" / "cli.js";
}

/// Why gltfpack cannot run, or "" when it can. Only a missing Node.js skips; clients not installed
/// fail the test (scripts/clients.sh installs them, scripts/test.sh runs it).
std::string node_missing() {
  return run_command("command -v node").exit_code == 0 ? "" : "no Node.js (node on PATH)";
}

ToolRun gltfpack(const std::filesystem::path& in, const std::filesystem::path& out,
                 const std::string& flags) {
  return run_command("node " + gltfpack_cli().string() + " -i " + in.string() + " -o " + out.string() + " " +
                     flags);
}

/// A GLB's JSON chunk and binary chunk.
struct Glb {
  nlohmann::json gltf;
  std::string bin;
};

std::uint32_t u32(const std::string& bytes, std::size_t at) {
  std::uint32_t value = 0;
  for (int k = 3; k >= 0; --k) value = value * 256 + std::uint8_t(bytes[at + k]);
  return value;
}

Glb read_glb(const std::filesystem::path& path) {
  const std::string bytes = read_text(path);
  REQUIRE(bytes.size() >= 20);
  REQUIRE(bytes.compare(0, 4, "glTF") == 0);
  const std::uint32_t length = u32(bytes, 12);
  REQUIRE(bytes.size() >= 28 + std::size_t(length));
  const std::uint32_t bin_length = u32(bytes, 20 + length);
  REQUIRE(bytes.size() >= 28 + std::size_t(length) + bin_length);
  return {nlohmann::json::parse(bytes.substr(20, length)), bytes.substr(28 + length, bin_length)};
}

/// The values of a float SCALAR accessor (tightly packed, as genusmap writes animation times).
std::vector<float> scalars(const Glb& glb, std::size_t accessor) {
  const auto& a = glb.gltf["accessors"][accessor];
  REQUIRE(a["componentType"] == 5126);  // FLOAT
  REQUIRE(a["type"] == "SCALAR");
  const auto& view = glb.gltf["bufferViews"][a["bufferView"].get<std::size_t>()];
  const std::size_t offset = view.value("byteOffset", std::size_t(0)) + a.value("byteOffset", std::size_t(0));
  std::vector<float> values(a["count"].get<std::size_t>());
  REQUIRE(offset + 4 * values.size() <= glb.bin.size());
  for (std::size_t i = 0; i < values.size(); ++i) std::memcpy(&values[i], glb.bin.data() + offset + 4 * i, 4);
  return values;
}

/// The names of the nodes that hold a mesh: directly or, in gltfpack's quantized output, through a
/// child node holding the dequantization transform.
std::set<std::string> nodes_with_meshes(const nlohmann::json& gltf) {
  std::set<std::string> names;
  const auto& nodes = gltf["nodes"];
  for (const auto& node : nodes) {
    if (!node.contains("name")) continue;
    bool has_mesh = node.contains("mesh");
    for (const auto& child : node.value("children", nlohmann::json::array()))
      has_mesh = has_mesh || nodes[child.get<std::size_t>()].contains("mesh");
    if (has_mesh) names.insert(node["name"].get<std::string>());
  }
  return names;
}

/// The number of animation channels that drive morph weights.
std::size_t weights_channels(const nlohmann::json& gltf) {
  std::size_t count = 0;
  for (const auto& channel : gltf["animations"][0]["channels"])
    count += channel["target"]["path"] == "weights";
  return count;
}

/// The number in "FILE: N errors, ..." of validate_gltf.js's line for the file.
int validator_errors(const std::string& out, const std::filesystem::path& file) {
  const std::string key = file.string() + ": ";
  const std::size_t at = out.find(key);
  if (at == std::string::npos) return -1;
  return std::atoi(out.c_str() + at + key.size());
}

/// The poses render_gltf.js is asked for: just after every keyframe (where the parts change; 0.2%
/// of the step to the next one, far past float rounding) and halfway to the next one, then the end.
std::string poses_of(const Glb& morph) {
  const auto& animation = morph.gltf["animations"][0];
  const std::vector<float> times = scalars(morph, animation["samplers"][0]["input"].get<std::size_t>());
  REQUIRE(times.size() >= 2);
  std::string poses;
  for (std::size_t k = 0; k + 1 < times.size(); ++k) {
    const double step = double(times[k + 1]) - times[k];
    poses += std::to_string(times[k] + 0.002 * step) + ",";
    poses += std::to_string(times[k] + 0.5 * step) + ",";
  }
  return poses + "end";
}

/// Why three.js cannot render, or "" when it can (as in morph_render_test.cpp).
std::string render_clients_missing() {
  if (!std::filesystem::exists(std::filesystem::path(GENUSMAP_CLIENTS) / "node_modules" / "three"))
    return "three.js is not installed (run scripts/clients.sh)";
  const char* chromium = std::getenv("CHROMIUM");
  const std::string probe =
      chromium && *chromium ? std::string("test -x '") + chromium + "'" : std::string("command -v chromium");
  return run_command(probe).exit_code == 0 ? "" : "no Chromium ($CHROMIUM or chromium on PATH)";
}

/// What three.js shows of each file at `poses` (render_gltf.js's JSON), by file, pose by pose.
std::map<std::string, std::vector<nlohmann::json>> play(const std::filesystem::path& folder,
                                                        const std::vector<std::filesystem::path>& files,
                                                        const std::string& poses) {
  std::string arguments = "--out " + (folder / "shots").string() + " --size 64 --box -1,-1,-1,1,1,1";
  for (const auto& f : files) {
    arguments += ' ';
    arguments += f.string();
    arguments += ':';
    arguments += poses;
  }
  const ToolRun run = run_client("render_gltf.js", arguments);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  std::map<std::string, std::vector<nlohmann::json>> shown;
  for (const auto& frame : nlohmann::json::parse(run.out))
    shown[frame["file"].get<std::string>()].push_back(frame);
  REQUIRE(shown.size() == files.size());
  return shown;
}

/// Poses at which three.js shows another number of meshes than in `reference`, and the largest
/// morph weight difference; both files must have the same meshes.
std::pair<int, double> compare_poses(const std::vector<nlohmann::json>& reference,
                                     const std::vector<nlohmann::json>& other) {
  REQUIRE(other.size() == reference.size());
  int visibility_differs = 0;
  double weight_difference = 0;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    INFO("pose " << reference[i]["time"]);
    REQUIRE(other[i]["meshes"] == reference[i]["meshes"]);
    if (other[i]["visibleMeshes"] != reference[i]["visibleMeshes"]) ++visibility_differs;
    const auto& a = reference[i]["influences"];
    const auto& b = other[i]["influences"];
    REQUIRE(a.size() == b.size());
    for (std::size_t m = 0; m < a.size(); ++m) {
      REQUIRE(a[m].size() == 1);
      REQUIRE(b[m].size() == 1);
      weight_difference =
          std::max(weight_difference, std::abs(a[m][0].get<double>() - b[m][0].get<double>()));
    }
  }
  return {visibility_differs, weight_difference};
}

/// The whole check on one morph GLB: gltfpack's default output fails the validator with one
/// ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS error per merged node, every flag set of
/// kValidFlags validates with 0 errors and 0 warnings (infos allowed: the validator does not know
/// EXT_meshopt_compression) and keeps every mesh on its node, the sizes shrink, and three.js plays
/// the uncompressed flag sets like genusmap's file while `-kn` alone shows the wrong parts.
void check_gltfpack(const std::filesystem::path& folder, const std::filesystem::path& morph) {
  const Glb source_glb = read_glb(morph);
  const nlohmann::json& source = source_glb.gltf;
  const auto source_meshes = nodes_with_meshes(source);
  // The nodes gltfpack merges: "fixed" and the part nodes shown at rest (no scale written).
  int unscaled = 0;
  for (const auto& node : source["nodes"]) unscaled += node.contains("scale") ? 0 : 1;
  REQUIRE(unscaled >= 2);  // a morph whose topology changes (else nothing is merged)
  const auto bytes = double(std::filesystem::file_size(morph));

  const auto merged = folder / "default.glb";
  {
    const ToolRun run = gltfpack(morph, merged, "");
    INFO(run.out << run.err);
    REQUIRE(run.exit_code == 0);
    const ToolRun validator = validate_gltf({merged});
    INFO(validator.out);
    CHECK(validator.exit_code == 1);
    CHECK_THAT(validator.out, Catch::Contains("ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS"));
    CHECK(validator_errors(validator.out, merged) == unscaled - 1);
    // The merge itself: one mesh instead of `unscaled`, on "fixed".
    const nlohmann::json packed = read_glb(merged).gltf;
    CHECK(packed["meshes"].size() + (unscaled - 1) == source["meshes"].size());
    CHECK(nodes_with_meshes(packed).size() + (unscaled - 1) == source_meshes.size());
    CHECK(nodes_with_meshes(packed).count("fixed") == 1);
  }

  std::vector<std::filesystem::path> valid;
  for (const char* flags : kValidFlags) {
    INFO("gltfpack " << flags);
    const auto out = folder / ("packed" + std::to_string(valid.size()) + ".glb");
    const ToolRun run = gltfpack(morph, out, flags);
    INFO(run.out << run.err);
    REQUIRE(run.exit_code == 0);
    const ToolRun validator = validate_gltf({out});
    INFO(validator.out);
    CHECK(validator.exit_code == 0);
    CHECK_THAT(validator.out, Catch::Contains(out.string() + ": 0 errors, 0 warnings"));
    const nlohmann::json packed = read_glb(out).gltf;
    CHECK(packed["meshes"].size() == source["meshes"].size());
    CHECK(nodes_with_meshes(packed) == source_meshes);
    // A weights channel per mesh, as genusmap wrote them (gltfpack drops only constant tracks: the
    // scale channel of a part shown throughout, which keeps the default scale).
    CHECK(weights_channels(packed) == weights_channels(source));
    CHECK(weights_channels(packed) == source["meshes"].size());
    valid.push_back(out);
  }
  const double quantized = bytes / double(std::filesystem::file_size(valid[0]));
  const double compressed = bytes / double(std::filesystem::file_size(valid[3]));
  INFO("genusmap " << bytes << " bytes, -kn -af 0 " << quantized << "x smaller, -kn -af 0 -cc " << compressed
                   << "x smaller");
  CHECK(quantized >= kMinQuantizedRatio);
  CHECK(compressed >= kMinCompressedRatio);

  if (const std::string missing = render_clients_missing(); !missing.empty()) {
    WARN("three.js playback skipped: " << missing);
    return;
  }
  // three.js reads KHR_mesh_quantization itself; the meshopt-compressed files need its
  // MeshoptDecoder, which tests/clients/gltf_frame.mjs does not register: not played here.
  const auto resampled = folder / "resampled.glb";
  REQUIRE(gltfpack(morph, resampled, "-kn").exit_code == 0);
  REQUIRE(validate_gltf({resampled}).exit_code == 0);
  auto shown = play(folder, {morph, valid[0], valid[1], resampled}, poses_of(source_glb));
  for (const auto& file : {valid[0], valid[1]}) {
    INFO(file.filename().string());
    const auto [visibility_differs, weight_difference] =
        compare_poses(shown[morph.string()], shown[file.string()]);
    CHECK(visibility_differs == 0);
    CHECK(weight_difference <= kWeightTolerance);
  }
  // Without -af 0 the visibility switches leave the keyframes: some poses show other parts.
  CHECK(compare_poses(shown[morph.string()], shown[resampled.string()]).first > 0);
  const auto& end = shown[valid[0].string()].back();
  CHECK(end["influences"][0][0].get<double>() == 1.0);
}

}  // namespace

TEST_CASE("gltfpack: default flags break a generated morph, -kn -af 0 packs it valid and playing",
          "[gltfpack]") {
  if (const std::string missing = node_missing(); !missing.empty()) {
    WARN("skipped: " << missing);
    return;
  }
  if (!std::filesystem::exists(gltfpack_cli()))
    FAIL("gltfpack is not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("gltfpack-generated");
  const auto src = folder / "g2.obj", dst = folder / "g0.obj", morph = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 2 --faces 4000 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 4000 -o " + dst.string()).exit_code == 0);
  REQUIRE(wrote_outputs(run_tool("morph " + src.string() + " " + dst.string() + " -o " + morph.string())));
  check_gltfpack(folder, morph);
}

TEST_CASE("gltfpack: default flags break torus -> spot, -kn -af 0 packs it valid and playing",
          "[gltfpack][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  if (const std::string missing = node_missing(); !missing.empty()) {
    WARN("skipped: " << missing);
    return;
  }
  if (!std::filesystem::exists(gltfpack_cli()))
    FAIL("gltfpack is not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("gltfpack-torus-spot");
  const auto morph = folder / "torus-spot.glb";
  REQUIRE(wrote_outputs(run_tool("morph " + (shared_meshes() / "torus-2304v.obj").string() + " " +
                                 (shared_meshes() / "spot.obj").string() + " -o " + morph.string())));
  check_gltfpack(folder, morph);
}
