// `genusmap batch` as a farm runs it on many machines (tools/batch_farm.h): shards that together run
// every job once and write the bytes a local run writes, their merge in manifest order, a cache keyed
// by SHA-256 that any node can trust, the Slurm scripts, and a task killed mid-job that leaves
// nothing partial behind.
#include <catch2/catch.hpp>

#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

namespace {

/// Files under `folder` whose names say they are a temporary of a write in progress: the
/// ".NAME.XXXXXX" of io::write_atomically, NAME.partial, and anything left in a cache's tmp/.
std::vector<std::string> partial_files(const std::filesystem::path& folder) {
  std::vector<std::string> found;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    const std::string parent = entry.path().parent_path().filename().string();
    if ((name.size() > 8 && name[0] == '.' && name[name.size() - 7] == '.') ||
        name.find(".partial") != std::string::npos || parent == "tmp")
      found.push_back(entry.path().string());
  }
  return found;
}

/// Six jobs of generated surfaces (each meets every check today) and one unreadable input, written
/// into `folder` as farm.json; outputs go to `folder`/out.
void write_farm(const std::filesystem::path& folder) {
  std::filesystem::create_directories(folder / "in");
  for (const auto& [name, genus, faces] : {std::tuple{"a", 2, 2000}, {"b", 1, 1500}, {"c", 0, 1000}})
    REQUIRE(run_tool("generate --genus " + std::to_string(genus) + " --faces " + std::to_string(faces) +
                     " -o " + (folder / "in" / (std::string(name) + ".obj")).string())
                .exit_code == 0);
  write_text(folder / "in" / "bad.obj", "v 0 0 0\n");
  // Every job but the unreadable one passes its checks, with margin: these coarse plates morphed
  // from genus 0 up to genus 1 or 2 end at 1.0-1.6% slivers, on the 1% limit (the map-quality issue).
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/a.obj", "dst": "in/b.obj", "out": "out/ab.glb", "frames": 4},
    {"src": "in/b.obj", "dst": "in/c.obj", "out": "out/bc.glb", "frames": 4, "preview": "out/bc.png"},
    {"src": "in/bad.obj", "dst": "in/c.obj", "out": "out/bad.glb"},
    {"src": "in/a.obj", "dst": "in/a.obj", "out": "out/aa.glb", "frames": 3},
    {"src": "in/a.obj", "dst": "in/c.obj", "out": "out/ac.glb", "frames": 3},
    {"src": "in/b.obj", "dst": "in/c.obj", "out": "out/bc3.glb", "frames": 3}
  ]})");
}

const std::vector<std::string> kOutputs = {"ab.glb", "bc.glb", "bc.png", "aa.glb", "ac.glb", "bc3.glb"};

}  // namespace

TEST_CASE("batch shards run every job once, write a local run's bytes and merge in manifest order",
          "[batch_farm]") {
  const auto folder = scratch_folder("batch-shards");
  write_farm(folder);
  const std::string manifest = (folder / "farm.json").string();
  const ToolRun local =
      run_tool("batch " + manifest + " -j 2 --summary " + (folder / "local.jsonl").string());
  INFO(local.err);
  REQUIRE(local.exit_code == 1);  // the unreadable input
  std::map<std::string, std::string> local_bytes;
  for (const auto& name : kOutputs) local_bytes[name] = read_text(folder / "out" / name);
  std::filesystem::remove_all(folder / "out");

  std::set<std::size_t> seen;
  std::string parts;
  for (int shard = 0; shard < 3; ++shard) {
    const auto part = folder / ("part-" + std::to_string(shard) + ".jsonl");
    const ToolRun run =
        run_tool("batch " + manifest + " --shard " + std::to_string(shard) + "/3 --summary " + part.string());
    INFO(run.err);
    const auto lines = summary_lines(read_text(part));
    CHECK(!lines.empty());  // six jobs on three shards: each gets some
    bool failed = false;
    for (const auto& line : lines) {
      CHECK(seen.insert(line["job"].get<std::size_t>()).second);  // no job in two shards
      failed |= line["status"] == "failed";
    }
    CHECK(run.exit_code == (failed ? 1 : 0));
    parts += ' ' + part.string();
  }
  CHECK(seen.size() == 6);
  for (const auto& name : kOutputs) CHECK(read_text(folder / "out" / name) == local_bytes[name]);

  const auto merged = folder / "merged.jsonl";
  const ToolRun merge = run_tool("batch " + manifest + " --merge-summaries " + merged.string() + parts);
  CHECK(merge.exit_code == 1);
  const auto lines = summary_lines(read_text(merged));
  const auto local_lines = summary_lines(read_text(folder / "local.jsonl"));
  REQUIRE(lines.size() == 6);
  for (std::size_t i = 0; i < 6; ++i) {
    CHECK(lines[i]["job"] == i);
    CHECK(lines[i]["out"] == local_lines[i]["out"]);
    CHECK(lines[i]["status"] == local_lines[i]["status"]);
    CHECK(lines[i].value("bytes", nlohmann::json()) == local_lines[i].value("bytes", nlohmann::json()));
  }
  CHECK(lines[2]["status"] == "failed");

  {  // a shard not reported is missing, and the merge fails
    const ToolRun partial =
        run_tool("batch " + manifest + " --merge-summaries " + merged.string() + " " +
                 (folder / "part-0.jsonl").string() + " " + (folder / "none.jsonl").string());
    CHECK(partial.exit_code == 1);
    CHECK_THAT(partial.err, Catch::Contains("none.jsonl"));
    std::size_t missing = 0;
    for (const auto& line : summary_lines(read_text(merged))) missing += line["status"] == "missing";
    CHECK(missing >= 1);
  }
  {  // shares are the same on every run, and bad shard specifications are refused
    const ToolRun again = run_tool("batch " + manifest + " --shard 1/3");
    std::set<std::size_t> first, second;
    for (const auto& line : summary_lines(read_text(folder / "part-1.jsonl")))
      first.insert(line["job"].get<std::size_t>());
    for (const auto& line : summary_lines(again.out)) second.insert(line["job"].get<std::size_t>());
    CHECK(first == second);
    for (const char* bad : {"3/3", "1/0", "x/2", "1", "-1/2"}) {
      const ToolRun refused = run_tool("batch " + manifest + " --shard " + bad);
      CHECK(refused.exit_code == 2);
      CHECK_THAT(refused.err, Catch::Contains("--shard"));
    }
    CHECK(run_tool("batch " + manifest + " " + merged.string()).exit_code == 2);  // parts without a merge
  }
}

TEST_CASE("batch --cache copies out what any run computed, byte for byte, and never caches a failure",
          "[batch_farm]") {
  const auto folder = scratch_folder("batch-cache");
  write_farm(folder);
  const std::string manifest = (folder / "farm.json").string(), cache = (folder / "cache").string();
  // Two processes on one cache at once: the same keys computed twice leave one whole entry each.
  const std::string tool = GENUSMAP_TOOL, one_run = tool + " batch " + manifest + " --cache " + cache;
  std::string both_runs = "(";
  both_runs += one_run + " > " + (folder / "one.jsonl").string() + " & ";
  both_runs += one_run + " > " + (folder / "two.jsonl").string() + "; wait)";
  const ToolRun both = run_command(both_runs);
  INFO(both.err);
  std::map<std::string, std::string> bytes;
  for (const auto& name : kOutputs) bytes[name] = read_text(folder / "out" / name);
  std::size_t entries = 0;
  for (const auto& top : std::filesystem::directory_iterator(cache))
    if (top.path().filename() != "tmp")
      for (const auto& entry : std::filesystem::directory_iterator(top.path())) {
        ++entries;
        CHECK(std::filesystem::exists(entry.path() / "output"));
        CHECK(nlohmann::json::parse(read_text(entry.path() / "line.json"))["checks_ok"] == true);
        CHECK(entry.path().filename().string().size() == 64);  // SHA-256 in hex
      }
  CHECK(entries == 5);  // the five good jobs; the unreadable one is not cached
  CHECK(partial_files(folder).empty());

  std::filesystem::remove_all(folder / "out");
  const ToolRun again = run_tool("batch " + manifest + " --cache " + cache);
  CHECK(again.exit_code == 1);
  const auto lines = summary_lines(again.out);
  REQUIRE(lines.size() == 6);
  for (std::size_t i = 0; i < 6; ++i) CHECK(lines[i]["status"] == (i == 2 ? "failed" : "cached"));
  CHECK(lines[0]["bytes"].get<std::uintmax_t>() == bytes["ab.glb"].size());
  for (const auto& name : kOutputs) CHECK(read_text(folder / "out" / name) == bytes[name]);

  {  // a changed input is another key: computed again
    REQUIRE(run_tool("generate --genus 1 --faces 1600 -o " + (folder / "in" / "b.obj").string()).exit_code ==
            0);
    const auto changed = summary_lines(run_tool("batch " + manifest + " --cache " + cache).out);
    CHECK(changed[0]["status"] == "ok");      // a -> b
    CHECK(changed[3]["status"] == "cached");  // a -> a
  }
}

TEST_CASE("batch killed mid-job leaves no partial output, and a rerun finishes with the same bytes",
          "[batch_farm]") {
  const auto folder = scratch_folder("batch-kill");
  std::filesystem::create_directories(folder / "in");
  REQUIRE(run_tool("generate --genus 2 --faces 60000 -o " + (folder / "in" / "big.obj").string()).exit_code ==
          0);
  REQUIRE(
      run_tool("generate --genus 0 --faces 60000 -o " + (folder / "in" / "big0.obj").string()).exit_code ==
      0);
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/big.obj", "dst": "in/big0.obj", "out": "out/big.glb", "frames": 30, "preview": "out/big.png"}
  ]})");
  const std::string manifest = (folder / "farm.json").string(), cache = (folder / "cache").string();
  // SIGTERM while the job runs (what Slurm sends a cancelled or timed-out task first).
  const ToolRun killed = run_command(std::string(GENUSMAP_TOOL) + " batch " + manifest + " --cache " + cache +
                                     " --summary " + (folder / "s.jsonl").string() +
                                     " & pid=$!; sleep 0.4; kill -TERM $pid; wait $pid; echo $?");
  CHECK(killed.out == "143\n");
  CHECK(partial_files(folder).empty());
  CHECK(!std::filesystem::exists(folder / "s.jsonl"));
  CHECK(!std::filesystem::exists(folder / "out" / "big.glb.genusmap-hash"));

  // What a task killed outright (SIGKILL, a lost node) would leave: a write's temporary beside the
  // output, and a cache entry in the making of a process that no longer runs. The rerun clears them.
  std::filesystem::create_directories(folder / "out");
  write_text(folder / "out" / ".big.glb.Ab12Cd", "half a file");
  std::string dead_pid = run_command("sh -c 'echo $$'").out;  // a shell that has exited
  dead_pid.pop_back();
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const auto stale_entry = folder / "cache" / "tmp" / ("0123." + std::string(host) + "." + dead_pid + ".0");
  std::filesystem::create_directories(stale_entry);
  write_text(stale_entry / "output", "half an entry");
  const ToolRun rerun = run_tool("batch " + manifest + " --cache " + cache);
  CHECK(partial_files(folder).empty());
  CHECK(rerun.exit_code == 0);
  const std::string bytes = read_text(folder / "out" / "big.glb");
  std::filesystem::remove_all(folder / "out");
  REQUIRE(run_tool("batch " + manifest).exit_code == 0);  // local, no cache
  CHECK(read_text(folder / "out" / "big.glb") == bytes);
}

TEST_CASE("batch --slurm writes a job array of shards and a merge job after it, and submits nothing",
          "[batch_farm]") {
  const auto folder = scratch_folder("batch-slurm-plan");
  write_farm(folder);
  const auto dir = folder / "run";
  std::filesystem::create_directories(dir / "parts");
  write_text(dir / "parts" / "part-7.jsonl", "{}\n");  // from an earlier plan: cleared
  const ToolRun run = run_tool("batch " + (folder / "farm.json").string() + " --slurm " + dir.string() +
                               " --tasks 3 --cpus-per-task 2 --partition test --time 10:00 --cache " +
                               (folder / "cache").string() + " --sbatch-arg=--requeue --sbatch-arg=--nice=5");
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  CHECK_THAT(run.out, Catch::Contains("submit.sh"));
  const std::string array = read_text(dir / "array.sbatch"), merge = read_text(dir / "merge.sbatch"),
                    submit = read_text(dir / "submit.sh");
  CHECK_THAT(array, Catch::Contains("#SBATCH --array=0-2"));
  CHECK_THAT(array, Catch::Contains("#SBATCH --cpus-per-task=2"));
  CHECK_THAT(array, Catch::Contains("#SBATCH --partition=test"));
  CHECK_THAT(array, Catch::Contains("#SBATCH --time=10:00"));
  CHECK_THAT(array, Catch::Contains("#SBATCH --nice=5"));
  CHECK_THAT(array, Catch::Contains("--shard \"${SLURM_ARRAY_TASK_ID}/3\""));
  CHECK_THAT(array, Catch::Contains("--threads \"${SLURM_CPUS_PER_TASK:-2}\""));
  CHECK_THAT(array, Catch::Contains("--cache '" + (folder / "cache").string() + "'"));
  CHECK_THAT(merge, Catch::Contains("--merge-summaries '" + (dir / "summary.jsonl").string() + "'"));
  CHECK_THAT(merge, Catch::Contains((dir / "parts" / "part-2.jsonl").string()));
  CHECK_THAT(submit, Catch::Contains("--dependency=afterany:"));
  CHECK(!std::filesystem::exists(dir / "parts" / "part-7.jsonl"));
  for (const char* script : {"array.sbatch", "merge.sbatch", "submit.sh"})
    CHECK(run_command("bash -n " + (dir / script).string()).exit_code == 0);
  CHECK(run_tool("batch " + (folder / "farm.json").string() + " --submit").exit_code == 2);  // needs --slurm
}
