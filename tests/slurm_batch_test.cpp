// `genusmap batch --slurm` on a real Slurm cluster: one node on 127.0.0.1, started and stopped by
// scripts/slurm_cluster.sh (it installs slurm-wlm and munge when missing). A manifest as a job
// array of shards and a merge job after it; a task cancelled mid-job and the array resubmitted; a
// rerun that is all cache hits. Tag [slurm] (ctest label `slurm`).
#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

namespace {

/// A one-node cluster for the test's lifetime; `ok` false (with the script's output in `log`) when
/// it could not be started.
struct Cluster {
  std::filesystem::path dir;
  bool ok = false;
  std::string log;
  explicit Cluster(const std::filesystem::path& folder) : dir(folder / "cluster") {
    const ToolRun run = run_command("bash " + script() + " start " + dir.string());
    ok = run.exit_code == 0;
    log = run.out + run.err;
  }
  ~Cluster() { run_command("bash " + script() + " stop " + dir.string()); }
  static std::string script() {
    return (std::filesystem::path(GENUSMAP_SOURCE_DIR) / "scripts" / "slurm_cluster.sh").string();
  }
  /// A shell command with the cluster's SLURM_CONF.
  ToolRun run(const std::string& command) const {
    return run_command(". " + (dir / "env").string() + " && " + command);
  }
  /// Waits until none of the jobs is listed by squeue (ended), at most `seconds`.
  bool wait(const std::string& jobs, double seconds) const {
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds) {
      const ToolRun q = run("squeue -h -j " + jobs);
      if (q.exit_code == 0 && q.out.find_first_not_of(" \n") == std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    return false;
  }
};

/// "array A merge M" of DIR/submit.sh into (A, M).
std::pair<std::string, std::string> submitted(const ToolRun& run) {
  std::istringstream words(run.out);
  std::string a, array, m, merge;
  words >> a >> array >> m >> merge;
  return {array, merge};
}

}  // namespace

TEST_CASE("batch as a Slurm job array: merged summary, cancelled task resubmitted, cache hits", "[slurm]") {
  const auto folder = scratch_folder("slurm");
  const Cluster cluster(folder);
  if (!cluster.ok) FAIL("the one-node Slurm cluster did not start:\n" << cluster.log);

  // Seven jobs, one unreadable; the last is large enough to be cancelled while it runs.
  std::filesystem::create_directories(folder / "in");
  for (const auto& [name, genus, faces] :
       {std::tuple{"a", 2, 2000}, {"b", 1, 1500}, {"c", 0, 1000}, {"big", 2, 100000}, {"big0", 0, 100000}})
    REQUIRE(run_tool("generate --genus " + std::to_string(genus) + " --faces " + std::to_string(faces) +
                     " -o " + (folder / "in" / (std::string(name) + ".obj")).string())
                .exit_code == 0);
  write_text(folder / "in" / "bad.obj", "v 0 0 0\n");
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/a.obj", "dst": "in/b.obj", "out": "out/ab.glb", "frames": 4},
    {"src": "in/b.obj", "dst": "in/c.obj", "out": "out/bc.glb", "frames": 4},
    {"src": "in/bad.obj", "dst": "in/c.obj", "out": "out/bad.glb"},
    {"src": "in/a.obj", "dst": "in/a.obj", "out": "out/aa.glb", "frames": 3},
    {"src": "in/a.obj", "dst": "in/c.obj", "out": "out/ac.glb", "frames": 3},
    {"src": "in/b.obj", "dst": "in/c.obj", "out": "out/bc3.glb", "frames": 3},
    {"src": "in/big.obj", "dst": "in/big0.obj", "out": "out/big.glb", "frames": 30}
  ]})");
  const std::string manifest = (folder / "farm.json").string();
  const std::vector<std::string> outputs = {"ab.glb", "bc.glb", "aa.glb", "ac.glb", "bc3.glb", "big.glb"};

  // The local run every Slurm run must match byte for byte.
  REQUIRE(run_tool("batch " + manifest + " --summary " + (folder / "local.jsonl").string()).exit_code == 1);
  std::map<std::string, std::string> local;
  for (const auto& name : outputs) local[name] = read_text(folder / "out" / name);
  const auto local_lines = summary_lines(read_text(folder / "local.jsonl"));
  std::filesystem::remove_all(folder / "out");

  const auto dir = folder / "run";
  const std::string cache = (folder / "cache").string();
  const std::string plan =
      "batch " + manifest + " --slurm " + dir.string() + " --tasks 3 --cpus-per-task 1 --cache " + cache;
  REQUIRE(run_tool(plan).exit_code == 0);

  // The array with one task cancelled while it computes the large job (its shard holds it alone:
  // shards balance by input size), then the array resubmitted.
  const ToolRun first = cluster.run("bash " + (dir / "submit.sh").string());
  INFO(first.out << first.err);
  REQUIRE(first.exit_code == 0);
  const auto [array, merge] = submitted(first);
  // Shards balance by input size, largest job first: the large job goes to shard 0, alone.
  const std::string big_task = array + "_0";
  bool cancelled = false;
  for (int tries = 0; tries < 240 && !cancelled; ++tries) {
    const ToolRun state = cluster.run("squeue -h -o '%i %T' -j " + array);
    if (state.out.find(big_task + " RUNNING") != std::string::npos) {
      std::this_thread::sleep_for(std::chrono::milliseconds(700));  // into the job
      cancelled = cluster.run("scancel " + big_task).exit_code == 0;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  }
  REQUIRE(cancelled);
  REQUIRE(cluster.wait(array + "," + merge, 300));
  CHECK(read_text(dir / "merge.exit") == "1\n");  // the bad job, and the cancelled shard's missing
  std::size_t missing = 0;
  for (const auto& line : summary_lines(read_text(dir / "summary.jsonl")))
    missing += line["status"] == "missing";
  CHECK(missing >= 1);
  CHECK_THAT(read_text(dir / "logs" / "task-0.log"), !Catch::Contains("genusmap: error"));

  const ToolRun second = cluster.run("bash " + (dir / "submit.sh").string());
  REQUIRE(second.exit_code == 0);
  const auto [array2, merge2] = submitted(second);
  REQUIRE(cluster.wait(array2 + "," + merge2, 300));
  CHECK(read_text(dir / "merge.exit") == "1\n");  // the bad job only
  const auto lines = summary_lines(read_text(dir / "summary.jsonl"));
  REQUIRE(lines.size() == 7);
  std::size_t cached = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    CHECK(lines[i]["job"] == i);
    CHECK(lines[i]["out"] == local_lines[i]["out"]);
    if (i == 2) {
      CHECK(lines[i]["status"] == "failed");
    } else {
      CHECK((lines[i]["status"] == "ok" || lines[i]["status"] == "cached"));
      cached += lines[i]["status"] == "cached";
    }
  }
  CHECK(lines[6]["status"] == "ok");  // the cancelled job, computed again
  CHECK(cached == 5);                 // the jobs the first array finished
  for (const auto& name : outputs) CHECK(read_text(folder / "out" / name) == local[name]);
  std::vector<std::filesystem::path> files;
  for (const auto& name : outputs) files.push_back(folder / "out" / name);
  const ToolRun valid = validate_gltf(files);
  CHECK(valid.exit_code == 0);
  // Nothing partial anywhere: no temporaries beside the outputs or in the cache.
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder / "out"))
    CHECK(entry.path().filename().string()[0] != '.');
  CHECK(std::filesystem::is_empty(folder / "cache" / "tmp"));

  // The same manifest again, submitted by genusmap itself: every good job a cache hit.
  const ToolRun third = cluster.run(std::string(GENUSMAP_TOOL) + " " + plan + " --submit");
  INFO(third.out << third.err);
  REQUIRE(third.exit_code == 0);
  std::istringstream said(
      third.out);  // "genusmap batch: submitted array job A (3 tasks) and merge job M; ..."
  std::string word, array3, merge3;
  while (said >> word && word != "job") {
  }
  said >> array3;
  while (said >> word && word != "job") {
  }
  said >> merge3;
  if (!merge3.empty() && merge3.back() == ';') merge3.pop_back();
  REQUIRE(!array3.empty());
  REQUIRE(cluster.wait(array3 + "," + merge3, 300));
  CHECK(read_text(dir / "merge.exit") == "1\n");
  for (const auto& line : summary_lines(read_text(dir / "summary.jsonl")))
    if (line["job"] != 2) CHECK(line["status"] == "cached");
  for (const auto& name : outputs) CHECK(read_text(folder / "out" / name) == local[name]);

  // The daemons listen on the loopback address only.
  const ToolRun listening = run_command("ss -ltnpH");
  std::istringstream rows(listening.out);
  for (std::string row; std::getline(rows, row);)
    if (row.find("slurm") != std::string::npos) CHECK_THAT(row, Catch::Contains("127.0.0.1:"));
}
