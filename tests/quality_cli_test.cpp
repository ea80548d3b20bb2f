// A failed check is a failure, as a user and a build farm see it: `map` and `morph` whose checks
// fail write their file and report, exit 1 and name the failed check with its figure in one line on
// standard error; `batch` reports the job as failed with that line and writes no hash, so a rerun
// retries it. Passing pairs exit 0 with the quality figures in the report.
//
// The failing case is built so that no correct map can pass: a third of the source's faces are
// split into needles (angles of about 1e-2 degrees). The metamesh keeps the source exactly at t = 0,
// so each needle stays a needle (any split of it keeps its tiny corner angles), and a map of low
// distortion carries it to t = 1 as a needle: the end's sliver faces stay far above 1%.
#include <catch2/catch.hpp>

#include <sstream>

#include <nlohmann/json.hpp>

#include "mesh_io.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// A generated genus-g surface with every third face split at a point 1e-4 of the way from its
/// edge 1-2 towards corner 0: that face's piece on the edge is a needle.
void write_needle_surface(int genus, Index faces, const std::filesystem::path& path) {
  Mesh mesh = make_genus_surface(genus, faces);
  mesh.build_corner_table();
  const Index n = mesh.num_faces();
  for (Index f = 0; f < n; f += 3) mesh.split_face(f, 1e-4, 0.5, 0.5 - 1e-4);
  io::write_mesh(mesh, path);
}

std::size_t lines(const std::string& text) { return std::size_t(std::count(text.begin(), text.end(), '\n')); }

/// "check failed: A; B" from the report's failed checks.
std::string failure_line(const nlohmann::json& report) {
  std::string line = "check failed: ";
  const auto& failed = report["checks"]["failed"];
  for (std::size_t i = 0; i < failed.size(); ++i) line += (i ? "; " : "") + failed[i].get<std::string>();
  return line;
}

/// The quality figures every report holds, each within its range.
void require_quality_figures(const nlohmann::json& q) {
  for (const char* share :
       {"start_folded_area", "end_folded_area", "start_sliver_faces", "end_sliver_faces"}) {
    INFO(share);
    REQUIRE(q[share].is_number());
    CHECK(q[share].get<double>() >= 0);
    CHECK(q[share].get<double>() <= 1);
  }
  CHECK(q["start_folded_area"] == 0.0);
  CHECK(q["metamesh_ratio"].get<double>() > 0);
  const auto& d = q["composite_dirichlet"];
  CHECK(d["mean"].get<double>() >= 4 - 1e-9);
  CHECK(d["p95"].get<double>() >= 4 - 1e-9);
  CHECK(d["faces"].get<std::size_t>() > 0);
  // null: infinite, because a face is degenerate.
  CHECK(d["max"].is_null() == (d["degenerate_faces"].get<std::size_t>() > 0));
  for (const char* key : {"target_to_end", "end_to_target"}) CHECK(q["end_coverage"][key].get<double>() >= 0);
  for (const char* key : {"source_to_start", "start_to_source"})
    CHECK(q["start_coverage"][key].get<double>() <= 1e-6);
}

}  // namespace

TEST_CASE("morph whose end check fails writes its file and report, exits 1 and names the check",
          "[quality_cli]") {
  const auto folder = scratch_folder("quality-morph");
  const auto src = folder / "needles.obj", dst = folder / "g1.obj", glb = folder / "m.glb",
             json = folder / "m.json";
  write_needle_surface(1, 1500, src);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + dst.string()).exit_code == 0);
  const ToolRun run = run_tool("morph " + src.string() + " " + dst.string() + " --frames 3 -o " +
                               glb.string() + " --json " + json.string());
  INFO(run.err);
  CHECK(run.exit_code == 1);
  CHECK(std::filesystem::exists(glb));
  REQUIRE(std::filesystem::exists(json));
  const auto report = nlohmann::json::parse(read_text(json));
  require_quality_figures(report["quality"]);
  CHECK(report["checks"]["start_ok"] == true);  // t = 0 is the source, needles and all
  CHECK(report["checks"]["end_ok"] == false);
  CHECK(report["quality"]["start_sliver_faces"].get<double>() > 0.05);
  CHECK(report["quality"]["end_sliver_faces"].get<double>() > 0.01);
  // One line, naming the check with its figure and limit, the same as the report's.
  CHECK(lines(run.err) == 1);
  CHECK_THAT(run.err, Catch::StartsWith("genusmap morph: check failed: "));
  CHECK_THAT(run.err, Catch::Contains("end sliver faces") && Catch::Contains("(limit 1%)"));
  CHECK(run.err == "genusmap morph: " + failure_line(report) + "\n");
  // The text report marks the end and gives the figures.
  CHECK_THAT(run.out, Catch::Contains("(CHECK FAILED)") && Catch::Contains("quality   end folded"));
  // --quiet and --json -: the same exit code and line.
  const ToolRun quiet = run_tool("morph " + src.string() + " " + dst.string() + " --frames 3 -q -o " +
                                 glb.string() + " --json -");
  CHECK(quiet.exit_code == 1);
  CHECK(quiet.err == run.err);
  CHECK(nlohmann::json::parse(quiet.out)["checks"]["failed"] == report["checks"]["failed"]);
}

TEST_CASE("map whose end check fails writes its file, exits 1 and names the check", "[quality_cli]") {
  const auto folder = scratch_folder("quality-map");
  const auto src = folder / "needles.obj", dst = folder / "g0.obj", glb = folder / "map.glb";
  write_needle_surface(0, 1200, src);
  REQUIRE(run_tool("generate --genus 0 --faces 1200 -o " + dst.string()).exit_code == 0);
  const ToolRun run =
      run_tool("map " + src.string() + " " + dst.string() + " -o " + glb.string() + " --json");
  INFO(run.err);
  CHECK(run.exit_code == 1);
  CHECK(std::filesystem::exists(glb));
  const auto report = nlohmann::json::parse(run.out);
  require_quality_figures(report["quality"]);
  CHECK(report["checks"]["end_ok"] == false);
  CHECK(report["checks"]["end_genus"] == 0);
  CHECK(lines(run.err) == 1);
  CHECK_THAT(run.err,
             Catch::StartsWith("genusmap map: check failed: ") && Catch::Contains("end sliver faces"));
  CHECK(run.err == "genusmap map: " + failure_line(report) + "\n");
}

TEST_CASE("map and morph of a passing pair exit 0 with the figures in the report", "[quality_cli]") {
  const auto folder = scratch_folder("quality-pass");
  const auto a = folder / "a.obj", b = folder / "b.obj";
  // Two genus-0 plates of different resolution: every check passes on today's map.
  REQUIRE(run_tool("generate --genus 0 --faces 2000 -o " + a.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 1500 -o " + b.string()).exit_code == 0);
  const ToolRun map = run_tool("map " + a.string() + " " + b.string() + " --json");
  INFO(map.err);
  CHECK(map.exit_code == 0);
  CHECK(map.err.empty());
  const auto map_report = nlohmann::json::parse(map.out);
  require_quality_figures(map_report["quality"]);
  CHECK(map_report["checks"]["failed"].empty());
  CHECK(map_report["checks"]["limits"]["end_folded_area"] == 0.001);
  const ToolRun morph =
      run_tool("morph " + a.string() + " " + b.string() + " --frames 3 -o " + (folder / "m.glb").string());
  INFO(morph.err);
  CHECK(morph.exit_code == 0);
  CHECK(morph.err.empty());
  CHECK_THAT(morph.out, Catch::Contains("quality   end folded") && !Catch::Contains("CHECK FAILED"));
  // The map's end frame and the morph's last keyframe are the same faces: the same figures.
  const ToolRun morph_json = run_tool("morph " + a.string() + " " + b.string() + " --frames 3 -q -o " +
                                      (folder / "m.glb").string() + " --json -");
  REQUIRE(morph_json.exit_code == 0);
  const auto q = nlohmann::json::parse(morph_json.out)["quality"];
  // Faces in another order: sums may differ in the last bits.
  CHECK(q["end_folded_area"].get<double>() ==
        Approx(map_report["quality"]["end_folded_area"].get<double>()).margin(1e-12));
  CHECK(q["end_sliver_faces"] == map_report["quality"]["end_sliver_faces"]);
  CHECK(q["composite_dirichlet"] == map_report["quality"]["composite_dirichlet"]);
  CHECK(q["metamesh_ratio"] == map_report["quality"]["metamesh_ratio"]);
}

TEST_CASE("batch reports a job whose checks fail as failed, writes no hash and retries it", "[quality_cli]") {
  const auto folder = scratch_folder("quality-batch");
  std::filesystem::create_directories(folder / "in");
  write_needle_surface(1, 1500, folder / "in" / "needles.obj");
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + (folder / "in" / "g1.obj").string()).exit_code ==
          0);
  REQUIRE(run_tool("generate --genus 0 --faces 2000 -o " + (folder / "in" / "a.obj").string()).exit_code ==
          0);
  REQUIRE(run_tool("generate --genus 0 --faces 1500 -o " + (folder / "in" / "b.obj").string()).exit_code ==
          0);
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/needles.obj", "dst": "in/g1.obj", "out": "out/needles.glb", "frames": 3},
    {"src": "in/a.obj", "dst": "in/b.obj", "out": "out/ab.glb", "frames": 3}
  ]})");
  std::filesystem::create_directories(folder / "out");
  const ToolRun run = run_tool("batch " + (folder / "farm.json").string() + " -j 2");
  INFO(run.err);
  CHECK(run.exit_code == 1);
  auto lines_of_run = summary_lines(run.out);
  REQUIRE(lines_of_run.size() == 2);
  const nlohmann::json failed = lines_of_run[0];
  CHECK(failed["status"] == "failed");
  CHECK_THAT(failed["error"].get<std::string>(),
             Catch::StartsWith("check failed: ") && Catch::Contains("end sliver faces"));
  CHECK(failed["checks_ok"] == false);
  require_quality_figures(failed["quality"]);
  CHECK(std::filesystem::exists(folder / "out" / "needles.glb"));  // for inspection
  CHECK(!std::filesystem::exists(folder / "out" / "needles.glb.genusmap-hash"));
  const nlohmann::json ok = lines_of_run[1];
  CHECK(ok["status"] == "ok");
  CHECK(ok["checks_ok"] == true);
  require_quality_figures(ok["quality"]);
  CHECK(std::filesystem::exists(folder / "out" / "ab.glb.genusmap-hash"));

  // A rerun skips the good job and runs the failed one again.
  const ToolRun again = run_tool("batch " + (folder / "farm.json").string());
  CHECK(again.exit_code == 1);
  lines_of_run = summary_lines(again.out);
  REQUIRE(lines_of_run.size() == 2);
  CHECK(lines_of_run[0]["status"] == "failed");
  CHECK(lines_of_run[0]["error"] == failed["error"]);
  CHECK(lines_of_run[1]["status"] == "skipped");
}
