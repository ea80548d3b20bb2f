// The morph's last keyframe as a user sees it in a real client: three.js (GLTFLoader, WebGL 2 in
// headless Chromium, tests/clients/render_gltf.js) renders it and DST alone with the same camera and
// lights, from the front and from the back, and the shading inside DST's shape is compared
// (tests/clients/shading_speckle.js). A map whose end frame folds or is cut into slivers draws
// speckles and streaks where DST renders smooth; an end a fraction of a percent off DST only moves
// shading edges by a pixel, which the measure does not count.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>

#include "mesh_io.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

// The measure (shading_speckle.js, speckleShare): the share of pixels inside DST's shape (shrunk by
// 2 pixels) where the shade difference "end minus the nearest shade of DST within kShiftRadius
// pixels" departs from its own 3 x 3 median by more than kShadeThreshold of 255 levels: isolated
// pixels and thin streaks of a shade DST has nowhere near. Measured at 512 x 512 from the front (the
// default view; the cow's left flank), before the map-quality work:
//   DST morphed from itself (cow -> cow)                  0        (the same picture)
//   generated genus 2 -> genus 1, 4000 faces              0.013 %  (a clean end)
//   generated genus 3 -> genus 1, 10k faces               0.043 %
//   kitten-750v -> bunny-3k, bunny-30k -> kitten-750v     0.11 %, 0.17 % (no speckle seen; the end
//                                                          smoother than DST: wide, soft changes)
//   torus-2304v -> spot                                   0.17 %   (one small torn spot at the neck)
//   fish-945v -> knight-502v                              1.2 %    (streaks over the legs and chest)
//   spot -> cow                                           2.7 %    (speckles over the legs and belly;
//                                                          0.40 % after it: SLIM embeddings, the
//                                                          outline silhouette, the metamesh by cells)
// From the back (the right flank, lit less): spot -> cow 0.52 %, cow -> cow 0.06 % (the morph writes
// its own end normals, DST's file those write_mesh computes), the generated end 0.04 %.
// kMaxSpeckleShare sits between the ends that look clean (3x above the worst of them) and those
// visibly speckled (2.5x below fish -> knight, 5x below spot -> cow). kShadeThreshold: 24 levels
// is far below the jump of a fold's dark pixel on a lit flank (100-200 levels in the spot -> cow
// picture) and above the soft differences of a smooth end. kShiftRadius: an end frame within 0.5%
// of DST's diagonal moves an edge by about a pixel at this size; the whole picture moved by one
// pixel measures 0 (the probe test below), while without the radius it measures 1.2% on the cow
// (its thin dark creases), as much as a speckled end.
constexpr double kShadeThreshold = 24;
constexpr int kShiftRadius = 1;
constexpr double kMaxSpeckleShare = 0.005;
constexpr int kPictureSize = 512;
// Below this many pixels inside DST's shape the picture shows too little for the measure to mean
// anything (the shapes fill 35k-90k pixels of the 262k).
constexpr int kMinInsidePixels = 20000;

/// Why the render clients cannot run, or "" when they can: three.js installed by scripts/clients.sh
/// and a Chromium ($CHROMIUM, else `chromium` on PATH).
std::string render_clients_missing() {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "three"))
    return "the test clients are not installed (run scripts/clients.sh)";
  const char* chromium = std::getenv("CHROMIUM");
  const std::string probe =
      chromium && *chromium ? std::string("test -x '") + chromium + "'" : std::string("command -v chromium");
  if (run_command(probe).exit_code != 0) return "no Chromium ($CHROMIUM or chromium on PATH)";
  return "";
}

/// "minx,miny,minz,maxx,maxy,maxz" of a mesh: the camera frames DST's box in every picture.
std::string box_of(const Mesh& mesh) {
  const TopologyReport r = validate_mesh(mesh);
  std::string box;
  for (int k = 0; k < 3; ++k) box += std::to_string(r.bbox_min[k]) + ",";
  for (int k = 0; k < 3; ++k) box += std::to_string(r.bbox_max[k]) + (k < 2 ? "," : "");
  return box;
}

/// The two views: the default (camera on +z looking to -z) and the opposite side.
const std::pair<const char*, const char*> kViews[] = {{"front", "0,0,-1"}, {"back", "0,0,1"}};

/// Renders DST (a static GLB, at time 0) and the last keyframe of each morph GLB from one view;
/// returns the PNG of each file, by file name.
std::map<std::string, std::string> render(const std::filesystem::path& folder, const std::string& view_name,
                                          const std::string& view, const std::string& box,
                                          const std::filesystem::path& dst,
                                          const std::vector<std::filesystem::path>& morphs) {
  // Appended piece by piece: `"literal" + std::string` trips a false -Wrestrict in GCC 12.
  std::string arguments = "--out ";
  for (const std::string& word :
       {(folder / ("shots-" + view_name)).string(), std::string("--size"), std::to_string(kPictureSize),
        std::string("--box"), box, std::string("--view"), view, dst.string()}) {
    arguments += word;
    arguments += ' ';
  }
  for (const auto& m : morphs) {
    arguments += m.string();
    arguments += ":end ";
  }
  const ToolRun run = run_client("render_gltf.js", arguments);
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  std::map<std::string, std::string> png;
  for (const auto& frame : nlohmann::json::parse(run.out)) {
    CHECK(frame["nonWhitePixels"].get<int>() > kMinInsidePixels);
    png[std::filesystem::path(frame["file"].get<std::string>()).filename().string()] =
        frame["png"].get<std::string>();
  }
  REQUIRE(png.size() == 1 + morphs.size());
  return png;
}

std::string measure_options() {
  return "--threshold " + std::to_string(int(kShadeThreshold)) + " --radius " + std::to_string(kShiftRadius) +
         " ";
}

/// shading_speckle.js on an end render against DST's render.
nlohmann::json shading(const std::string& end_png, const std::string& dst_png) {
  const ToolRun run = run_client("shading_speckle.js", measure_options() + end_png + " " + dst_png);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  return nlohmann::json::parse(run.out);
}

/// `genusmap morph SRC DST --frames 3 -o OUT`. The GLB is written also when the morph's own end
/// check fails (exit 1 once failed checks are failures), and that end is what is looked at here.
void morph(const std::filesystem::path& src, const std::filesystem::path& dst,
           const std::filesystem::path& out) {
  const ToolRun run =
      run_tool("morph " + src.string() + " " + dst.string() + " --frames 3 -o " + out.string());
  INFO(run.out << run.err);
  REQUIRE((run.exit_code == 0 || run.exit_code == 1));
  REQUIRE(std::filesystem::exists(out));
}

}  // namespace

TEST_CASE("the shading measure counts speckles and not a picture moved by a pixel", "[render][threejs]") {
  if (const std::string missing = render_clients_missing(); !missing.empty()) {
    WARN("skipped: " << missing);
    return;
  }
  const auto folder = scratch_folder("render-probe");
  const auto dst = folder / "dst.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 4000 -o " + dst.string()).exit_code == 0);
  const auto png = render(folder, "front", "0,0,-1", box_of(io::read_mesh(dst).mesh), dst, {});
  // The render against itself, moved right by one pixel, and with 2% of its pixels darkened by 120
  // levels on an isolated pattern (shading_speckle.js --probe).
  const ToolRun run = run_client("shading_speckle.js", measure_options() + "--probe " + png.at("dst.glb"));
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  const auto probe = nlohmann::json::parse(run.out);
  CHECK(probe["identical"]["inside"].get<int>() >= kMinInsidePixels);
  CHECK(probe["identical"]["speckleShare"].get<double>() == 0);
  CHECK(probe["shifted"]["speckleShare"].get<double>() <= 0.1 * kMaxSpeckleShare);
  const double painted = probe["darkenedShare"].get<double>();
  CHECK(painted == Approx(0.02).epsilon(0.05));
  // Every painted pixel inside the shrunk shape is seen (a few lie in the 2-pixel border).
  CHECK(probe["speckled"]["speckleShare"].get<double>() >= 0.9 * painted);
  CHECK(probe["speckled"]["speckleShare"].get<double>() <= 1.1 * painted);
}

TEST_CASE("three.js render: a clean morph's last keyframe shades like DST alone", "[render][threejs]") {
  if (const std::string missing = render_clients_missing(); !missing.empty()) {
    WARN("skipped: " << missing);
    return;
  }
  const auto folder = scratch_folder("render-generated");
  const auto src = folder / "src.glb", dst = folder / "dst.glb", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 2 --faces 4000 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 4000 -o " + dst.string()).exit_code == 0);
  morph(src, dst, glb);
  const std::string box = box_of(io::read_mesh(dst).mesh);
  for (const auto& [name, view] : kViews) {
    INFO("view " << name);
    const auto png = render(folder, name, view, box, dst, {glb});
    const auto s = shading(png.at("morph.glb"), png.at("dst.glb"));
    INFO(s.dump());
    CHECK(s["inside"].get<int>() >= kMinInsidePixels);
    CHECK(s["speckleShare"].get<double>() <= kMaxSpeckleShare);
  }
}

TEST_CASE("three.js render: spot -> cow's and cow -> cow's last keyframes shade like the cow alone",
          "[render][threejs][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  if (const std::string missing = render_clients_missing(); !missing.empty()) {
    WARN("skipped: " << missing);
    return;
  }
  const auto folder = scratch_folder("render-spot-cow");
  const auto cow_file = shared_meshes() / "cow.off";
  const Mesh cow = io::read_mesh(cow_file).mesh;
  const auto dst = folder / "cow.glb", spot_cow = folder / "spot-cow.glb", cow_cow = folder / "cow-cow.glb";
  io::write_mesh(cow, dst);  // DST alone, with the area-weighted normals the morph writer uses too
  morph(shared_meshes() / "spot.obj", cow_file, spot_cow);
  morph(cow_file, cow_file, cow_cow);
  const std::string box = box_of(cow);
  double worst = 0;
  for (const auto& [name, view] : kViews) {
    INFO("view " << name);
    const auto png = render(folder, name, view, box, dst, {spot_cow, cow_cow});
    const auto self = shading(png.at("cow-cow.glb"), png.at("cow.glb"));
    INFO("cow -> cow " << self.dump());
    CHECK(self["inside"].get<int>() >= kMinInsidePixels);
    CHECK(self["speckleShare"].get<double>() <= kMaxSpeckleShare);
    const auto bad = shading(png.at("spot-cow.glb"), png.at("cow.glb"));
    INFO("spot -> cow " << bad.dump());
    CHECK(bad["inside"].get<int>() >= kMinInsidePixels);
    worst = std::max(worst, bad["speckleShare"].get<double>());
  }
  // Before the map-quality work (harmonic embeddings, the metamesh refined by edge bisection) this
  // end was speckled: 2.7% from the front, 10% of its area folded, 38% slivers. The probe test above
  // shows the measure sees such speckles; here the end must shade like DST alone.
  CHECK(worst <= kMaxSpeckleShare);
}
