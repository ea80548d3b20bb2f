// `genusmap batch` as a build farm runs it: many morphs from one manifest, one JSON line per job,
// a failing job reported while the others finish, and a rerun that skips what is up to date.
#include <catch2/catch.hpp>

#include <sstream>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

TEST_CASE("batch runs every job, reports the broken one and skips up-to-date outputs on a rerun",
          "[batch_cli]") {
  const auto folder = scratch_folder("batch");
  std::filesystem::create_directories(folder / "in");
  REQUIRE(run_tool("generate --genus 2 --faces 2000 -o " + (folder / "in" / "a.obj").string()).exit_code ==
          0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + (folder / "in" / "b.obj").string()).exit_code ==
          0);
  write_text(folder / "in" / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  // Job 0 maps a surface onto itself, which meets every check; job 2 changes the genus, and whether
  // it passes depends on today's map: its line must agree with its own checks either way.
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/a.obj", "dst": "in/a.obj", "out": "out/aa.glb", "frames": 4},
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
  CHECK(lines[0]["target_genus"] == 2);
  CHECK(lines[0]["checks_ok"] == true);
  CHECK(lines[0]["quality"]["end_folded_area"] == 0.0);
  CHECK(lines[0]["bytes"].get<std::uintmax_t>() == std::filesystem::file_size(folder / "out" / "aa.glb"));
  CHECK(lines[0]["stage_seconds"]["map"].get<double>() > 0);
  CHECK(std::filesystem::exists(folder / "out" / "aa.glb.genusmap-hash"));
  CHECK(lines[1]["status"] == "failed");
  CHECK_THAT(lines[1]["error"].get<std::string>(), Catch::Contains("open.obj"));
  CHECK(!std::filesystem::exists(folder / "out" / "broken.glb"));
  // Genus 1 -> 2: written either way; ok with a hash when its checks pass, else failed with the
  // failed check as its error and no hash.
  const bool ba_ok = lines[2]["checks_ok"].get<bool>();
  CHECK(lines[2]["source_genus"] == 1);
  CHECK(lines[2]["target_genus"] == 2);
  CHECK(lines[2]["status"] == (ba_ok ? "ok" : "failed"));
  if (!ba_ok) CHECK_THAT(lines[2]["error"].get<std::string>(), Catch::StartsWith("check failed: end "));
  CHECK(std::filesystem::exists(folder / "out" / "ba.glb"));
  CHECK(std::filesystem::exists(folder / "out" / "ba.glb.genusmap-hash") == ba_ok);
  CHECK(lines[3]["status"] == "failed");
  CHECK_THAT(lines[3]["error"].get<std::string>(), Catch::Contains("colour"));
  CHECK(lines[4]["status"] == "failed");
  // A landmark file the manifest names but that is missing: named, relative to the manifest.
  CHECK_THAT(lines[4]["error"].get<std::string>(),
             Catch::Contains((folder / "l.json").string() + ": cannot read the landmark file"));
  for (std::size_t i = 0; i < lines.size(); ++i)
    CHECK(lines[i]["src"].get<std::string>().find("in/") != std::string::npos);

  // A rerun does only new work: the good jobs are up to date; after an input changes, its job runs.
  const std::string before = read_text(folder / "out" / "aa.glb");
  const ToolRun again = run_tool("batch " + (folder / "farm.json").string() + " -j 2");
  CHECK(again.exit_code == 1);
  auto rerun = summary_lines(again.out);
  REQUIRE(rerun.size() == 5);
  CHECK(rerun[0]["status"] == "skipped");
  CHECK(rerun[2]["status"] == (ba_ok ? "skipped" : "failed"));  // a failed check is retried
  CHECK(rerun[1]["status"] == "failed");
  CHECK(read_text(folder / "out" / "aa.glb") == before);
  REQUIRE(run_tool("generate --genus 3 --faces 2000 -o " + (folder / "in" / "a.obj").string()).exit_code ==
          0);
  rerun = summary_lines(run_tool("batch " + (folder / "farm.json").string()).out);
  REQUIRE(rerun.size() == 5);
  CHECK(rerun[0]["status"] == "ok");
  CHECK(rerun[0]["source_genus"] == 3);
  CHECK(rerun[2]["status"] != "skipped");  // a.obj is its target
  CHECK(rerun[2]["target_genus"] == 3);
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
