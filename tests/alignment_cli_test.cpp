// --align and --morph-space as a user runs them: the report's `alignment`, `--align none` as the
// orientation options alone give it, and a morph that ends at DST moved onto SRC.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "geometry.h"
#include "mesh_io.h"
#include "procedural.h"
#include "spatial_index.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// The report without its timings (as scripts/golden.sh compares them).
nlohmann::json without_seconds(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [key, value] : j.items()) value = without_seconds(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = without_seconds(value);
  }
  return j;
}

/// A genus-1 surface and the same shape of another resolution turned a quarter about X and a third
/// about Y, halved and moved (a copy of the same triangles would make the metamesh's cells slivers:
/// both meshes' edges would nearly coincide).
struct Pair {
  std::filesystem::path source, target;
  Mesh source_mesh, target_mesh;
};

Mesh bent_surface(Index faces) {
  Mesh mesh = make_genus_surface(1, faces);
  const double d = bounding_box_diagonal(mesh);
  for (Index v = 0; v < mesh.num_vertices(); ++v) {  // bent out of its symmetries
    const Eigen::Vector3d q = mesh.position(v) / d;
    mesh.set_position(v, d * Eigen::Vector3d(q.x() + 0.3 * q.y() * q.y(), 1.4 * q.y() + 0.2 * q.x() * q.z(),
                                             0.6 * q.z() + 0.4 * q.x() * q.x()));
  }
  return mesh;
}

Pair turned_pair(const std::filesystem::path& folder) {
  Pair p{folder / "src.obj", folder / "dst.obj", bent_surface(2000), bent_surface(1400)};
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(std::numbers::pi / 3, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  for (Index v = 0; v < p.target_mesh.num_vertices(); ++v)
    p.target_mesh.set_position(v, 0.5 * (r * p.target_mesh.position(v)) + Eigen::Vector3d(2, -1, 3));
  io::write_mesh(p.source_mesh, p.source);
  io::write_mesh(p.target_mesh, p.target);
  return p;
}

}  // namespace

TEST_CASE("map reports the alignment; --align none maps as the orientation options alone",
          "[alignment_cli]") {
  const auto folder = scratch_folder("alignment-cli-map");
  const Pair pair = turned_pair(folder);
  const std::string inputs = pair.source.string() + " " + pair.target.string();
  const ToolRun run = run_tool("map " + inputs + " --align auto --json -o " + (folder / "auto.glb").string());
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const auto report = nlohmann::json::parse(run.out);
  REQUIRE(report.contains("alignment"));
  const auto& a = report["alignment"];
  REQUIRE(a["rotation"].size() == 3);
  for (const auto& row : a["rotation"]) CHECK(row.size() == 3);
  CHECK(a["scale"].get<double>() == Approx(2).epsilon(0.05));  // two resolutions: not quite one size
  CHECK(a["translation"].size() == 3);
  CHECK(a["residual"].get<double>() < 0.005);
  CHECK(a["orients_target"] == true);
  CHECK(a["candidate"].get<int>() >= 0);
  CHECK(a.contains("seconds"));

  // --align none and the default orientation given explicitly (which then wins over the alignment):
  // the same file and the same report but for `alignment`.
  const ToolRun none =
      run_tool("map " + inputs + " --align none --json -o " + (folder / "none.glb").string());
  const ToolRun given =
      run_tool("map " + inputs + " --align auto --dst-up 0,1,0 --dst-view 0,0,-1 --json -o " +
               (folder / "given.glb").string());
  // The default is none, for now: the same file.
  const ToolRun plain = run_tool("map " + inputs + " -o " + (folder / "plain.glb").string());
  REQUIRE(wrote_outputs(plain));
  CHECK(read_text(folder / "none.glb") == read_text(folder / "plain.glb"));
  REQUIRE(wrote_outputs(none));
  REQUIRE(wrote_outputs(given));
  CHECK(read_text(folder / "none.glb") == read_text(folder / "given.glb"));
  const auto none_report = nlohmann::json::parse(none.out);
  auto given_report = nlohmann::json::parse(given.out);
  CHECK_FALSE(none_report.contains("alignment"));
  REQUIRE(given_report.contains("alignment"));
  CHECK(given_report["alignment"]["orients_target"] == false);
  given_report.erase("alignment");
  CHECK(without_seconds(none_report) == without_seconds(given_report));

  const ToolRun text = run_tool("map " + inputs + " --align auto");
  CHECK_THAT(text.out, Catch::Contains("alignment DST onto SRC"));
  CHECK(run_tool("map " + inputs + " --align sideways").exit_code == 2);
}

TEST_CASE("morph --morph-space aligned ends at DST moved onto SRC", "[alignment_cli]") {
  const auto folder = scratch_folder("alignment-cli-morph");
  const Pair pair = turned_pair(folder);
  const std::string inputs = pair.source.string() + " " + pair.target.string();
  const auto frames = folder / "frames";
  const ToolRun run =
      run_tool("morph " + inputs + " --align auto --morph-space aligned --frames 4 --json - -o " +
               (folder / "aligned.glb").string() + " --frames-dir " + frames.string());
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const auto report = nlohmann::json::parse(run.out);
  REQUIRE(report.contains("alignment"));
  CHECK(report["alignment"]["morph_space"] == "aligned");
  // The end is measured against the moved DST: within 1% of its diagonal, its coverage check passes
  // (the other end checks are the map's quality, which the space does not change).
  CHECK(report["checks"]["end_hausdorff"].get<double>() < 0.01);
  for (const auto& failed : report["checks"]["failed"])
    CHECK_THAT(failed.get<std::string>(), !Catch::Contains("coverage"));

  // The last keyframe lies on SRC (DST is SRC moved), not where DST's file puts it.
  const Mesh last = io::read_mesh(frames / "frame_0003.obj").mesh;
  const double d = bounding_box_diagonal(pair.source_mesh);
  std::vector<double> points;
  for (Index v = 0; v < last.num_vertices(); ++v)
    for (const double c : {last.x()[v], last.y()[v], last.z()[v]}) points.push_back(c);
  CHECK(max_distance(points, TriangleTree3(pair.source_mesh)) < 0.01 * d);
  CHECK(bounding_box_diagonal(last) == Approx(d).epsilon(0.01));

  const ToolRun in_place = run_tool("morph " + inputs + " --align auto --frames 4 --json - -o " +
                                    (folder / "target.glb").string());
  REQUIRE(wrote_outputs(in_place));
  CHECK(nlohmann::json::parse(in_place.out)["alignment"]["morph_space"] == "target");
  CHECK(run_tool("morph " + inputs + " --align none --morph-space aligned -o " + (folder / "x.glb").string())
            .exit_code == 2);
  CHECK(run_tool("morph " + inputs + " --morph-space aligned -o " + (folder / "x.glb").string()).exit_code ==
        2);
}

TEST_CASE("batch jobs take align and morph_space", "[alignment_cli]") {
  const auto folder = scratch_folder("alignment-cli-batch");
  const Pair pair = turned_pair(folder);
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "src.obj", "dst": "dst.obj", "out": "none.glb", "frames": 3, "align": "none"},
    {"src": "src.obj", "dst": "dst.obj", "out": "aligned.glb", "frames": 3, "align": "auto", "morph_space": "aligned"},
    {"src": "src.obj", "dst": "dst.obj", "out": "bad.glb", "align": "sideways"},
    {"src": "src.obj", "dst": "dst.obj", "out": "bad2.glb", "align": "none", "morph_space": "aligned"}
  ]})");
  const ToolRun run = run_tool("batch " + (folder / "farm.json").string());
  INFO(run.err);
  const auto lines = summary_lines(run.out);
  REQUIRE(lines.size() == 4);
  CHECK(std::filesystem::exists(folder / "none.glb"));
  CHECK(std::filesystem::exists(folder / "aligned.glb"));
  CHECK(lines[2]["status"] == "failed");
  CHECK_THAT(lines[2]["error"].get<std::string>(), Catch::Contains("align"));
  CHECK(lines[3]["status"] == "failed");
  CHECK_THAT(lines[3]["error"].get<std::string>(), Catch::Contains("needs align auto"));
  // A job with align none writes what `morph --align none` writes.
  const ToolRun direct = run_tool("morph " + pair.source.string() + " " + pair.target.string() +
                                  " --align none --frames 3 -o " + (folder / "direct.glb").string());
  REQUIRE(wrote_outputs(direct));
  CHECK(read_text(folder / "none.glb") == read_text(folder / "direct.glb"));
}
