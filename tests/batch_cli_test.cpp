// `genusmap batch` as a build farm runs it: many morphs from one manifest, one JSON line per job,
// a failing job reported while the others finish, and a rerun that skips what is up to date.
#include <catch2/catch.hpp>

#include <sstream>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

namespace {

std::vector<nlohmann::json> summary_lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

}  // namespace

TEST_CASE("batch runs every job, reports the broken one and skips up-to-date outputs on a rerun",
          "[batch_cli]") {
  const auto folder = scratch_folder("batch");
  std::filesystem::create_directories(folder / "in");
  REQUIRE(run_tool("generate --genus 2 --faces 2000 -o " + (folder / "in" / "a.obj").string()).exit_code ==
          0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + (folder / "in" / "b.obj").string()).exit_code ==
          0);
  write_text(folder / "in" / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/a.obj", "dst": "in/b.obj", "out": "out/ab.glb", "frames": 4},
    {"src": "in/open.obj", "dst": "in/b.obj", "out": "out/broken.glb"},
    {"src": "in/b.obj", "dst": "in/a.obj", "out": "out/ba.glb", "frames": 3, "duration": 1.5, "src_up": [0, 1, 0]},
    {"src": "in/b.obj", "dst": "in/a.obj", "out": "out/colour.glb", "colour": "red"},
    {"src": "in/b.obj", "dst": "in/a.obj", "out": "out/landmarks.glb", "landmarks": "l.json"}
  ]})");
  std::filesystem::create_directories(folder / "out");
  const auto summary = folder / "summary.jsonl";
  const ToolRun run =
      run_tool("batch " + (folder / "farm.json").string() + " -j 2 --summary " + summary.string());
  INFO(run.err);
  CHECK(run.exit_code == 1);  // one job failed
  const auto lines = summary_lines(read_text(summary));
  REQUIRE(lines.size() == 5);
  CHECK(lines[0]["status"] == "ok");
  CHECK(lines[0]["source_genus"] == 2);
  CHECK(lines[0]["target_genus"] == 1);
  CHECK(lines[0]["checks_ok"] == true);
  CHECK(lines[0]["bytes"].get<std::uintmax_t>() == std::filesystem::file_size(folder / "out" / "ab.glb"));
  CHECK(lines[0]["stage_seconds"]["map"].get<double>() > 0);
  CHECK(lines[1]["status"] == "failed");
  CHECK_THAT(lines[1]["error"].get<std::string>(), Catch::Contains("open.obj"));
  CHECK(!std::filesystem::exists(folder / "out" / "broken.glb"));
  CHECK(lines[2]["status"] == "ok");
  CHECK(std::filesystem::exists(folder / "out" / "ba.glb"));
  CHECK(lines[3]["status"] == "failed");
  CHECK_THAT(lines[3]["error"].get<std::string>(), Catch::Contains("colour"));
  CHECK(lines[4]["status"] == "failed");
  // A landmark file the manifest names but that is missing: named, relative to the manifest.
  CHECK_THAT(lines[4]["error"].get<std::string>(),
             Catch::Contains((folder / "l.json").string() + ": cannot read the landmark file"));
  for (std::size_t i = 0; i < lines.size(); ++i)
    CHECK(lines[i]["src"].get<std::string>().find("in/") != std::string::npos);

  // A rerun does only new work: the good jobs are up to date; after an input changes, its job runs.
  const std::string before = read_text(folder / "out" / "ab.glb");
  const ToolRun again = run_tool("batch " + (folder / "farm.json").string() + " -j 2");
  CHECK(again.exit_code == 1);
  auto rerun = summary_lines(again.out);
  REQUIRE(rerun.size() == 5);
  CHECK(rerun[0]["status"] == "skipped");
  CHECK(rerun[2]["status"] == "skipped");
  CHECK(rerun[1]["status"] == "failed");
  CHECK(read_text(folder / "out" / "ab.glb") == before);
  REQUIRE(run_tool("generate --genus 3 --faces 2000 -o " + (folder / "in" / "a.obj").string()).exit_code ==
          0);
  rerun = summary_lines(run_tool("batch " + (folder / "farm.json").string()).out);
  REQUIRE(rerun.size() == 5);
  CHECK(rerun[0]["status"] == "ok");
  CHECK(rerun[0]["source_genus"] == 3);
  CHECK(rerun[2]["status"] == "ok");  // a.obj is its target
}

TEST_CASE("batch refuses a manifest that is not one", "[batch_cli]") {
  const auto folder = scratch_folder("batch-bad");
  write_text(folder / "broken.json", "{\"jobs\": [");
  const ToolRun broken = run_tool("batch " + (folder / "broken.json").string());
  CHECK(broken.exit_code == 3);
  CHECK_THAT(broken.err, Catch::Contains("broken.json"));
  CHECK(std::count(broken.err.begin(), broken.err.end(), '\n') == 1);
  write_text(folder / "shape.json", "{\"tasks\": []}");
  CHECK(run_tool("batch " + (folder / "shape.json").string()).exit_code == 3);
  CHECK(run_tool("batch " + (folder / "missing.json").string()).exit_code == 3);
}
