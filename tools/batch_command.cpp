// `genusmap batch`: the morphs of a manifest (batch_manifest.h), a few at a time, one JSON summary
// line per job in manifest order; a job whose output is up to date with its inputs is skipped. Past
// one machine (batch_farm.h): shards, their merge, a farm-wide cache and Slurm job arrays.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <optional>

#include <tbb/parallel_for.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "batch_farm.h"
#include "batch_manifest.h"
#include "commands.h"
#include "files.h"
#include "morph_job.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// Runs one entry (unless its output is up to date, or in the cache) into its summary line.
/// \throw CommandError or another exception when the entry or its morph fails.
void run_entry(const BatchEntry& e, const JobCache* cache, nlohmann::json& line) {
  if (!e.error.empty()) throw CommandError{kExitUsage, e.error};
  const std::string key = job_key(e);
  const std::string stamp = e.job.out + ".genusmap-hash";
  std::vector<std::filesystem::path> outputs = {e.job.out, stamp};
  if (!e.job.preview.empty()) outputs.emplace_back(e.job.preview);
  const OutputsInProgress writing(outputs);
  remove_stale_temporaries(outputs);
  for (const auto& path : outputs)  // a farm's output tree need not exist beforehand
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  auto write_stamp = [&] { write_text_atomically(stamp, key + '\n'); };
  if (cache && cache->fetch(key, e, line)) {
    line["status"] = "cached";
    write_stamp();
    return;
  }
  if (!cache && std::filesystem::exists(e.job.out) && gm::io::file_bytes(stamp) == key + "\n") {
    line["status"] = "skipped";
    return;
  }
  const nlohmann::json report = run_morph_job(e.job);
  nlohmann::json figures = {{"source_genus", report["source"]["genus"]},
                            {"target_genus", report["target"]["genus"]},
                            {"bytes", report["output"]["bytes"]},
                            {"checks_ok", report["checks"]["failed"].empty()},
                            {"quality", report["quality"]}};
  if (report["output"].contains("bytes_uncompressed")) {  // compact files only: plain summaries as before
    figures["bytes_uncompressed"] = report["output"]["bytes_uncompressed"];
    figures["max_position_error"] = report["output"]["max_position_error"];
  }
  for (const auto& [name, value] : figures.items()) line[name] = value;
  line["stage_seconds"] = report["seconds"];
  if (const std::string failure = check_failure(report); !failure.empty()) {
    // The output stays for inspection, but without a stamp or a cache entry: a rerun retries it.
    std::error_code ignored;
    std::filesystem::remove(stamp, ignored);
    throw CommandError{kExitFailed, failure};
  }
  line["status"] = "ok";
  if (cache) cache->publish(key, e, figures);
  write_stamp();
}

/// Runs every job of the manifest, at most `parallel_jobs` at a time (each job's own parallel
/// stages share the same threads); returns the summary lines in manifest order.
std::vector<nlohmann::json> run_entries(const std::vector<BatchEntry>& entries,
                                        const std::vector<std::size_t>& jobs, int parallel_jobs,
                                        const JobCache* cache) {
  std::vector<nlohmann::json> lines(jobs.size());
  const std::size_t lanes =
      std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(parallel_jobs), jobs.size()));
  tbb::parallel_for(std::size_t(0), lanes, [&](std::size_t lane) {
    for (std::size_t k = lane; k < jobs.size(); k += lanes) {
      const std::size_t i = jobs[k];
      const BatchEntry& e = entries[i];
      nlohmann::json line = {{"job", i}, {"src", e.job.source}, {"dst", e.job.target}, {"out", e.job.out}};
      const auto start = std::chrono::steady_clock::now();
      try {
        run_entry(e, cache, line);
      } catch (const CommandError& x) {
        line["status"] = "failed";
        line["error"] = x.message;
      } catch (const std::exception& x) {
        line["status"] = "failed";
        line["error"] = x.what();
      }
      line["seconds"] = seconds_since(start);
      lines[k] = std::move(line);
    }
  });
  return lines;
}

}  // namespace

CLI::App* add_batch_command(CLI::App& app, BatchCommand& command) {
  auto* batch = app.add_subcommand("batch", "Run many morphs from a JSON manifest, one summary line per job");
  batch
      ->add_option("MANIFEST", command.manifest, "{\"jobs\":[{\"src\":PATH,\"dst\":PATH,\"out\":PATH, ...}]}")
      ->required();
  batch->add_option("PARTS", command.parts, "With --merge-summaries: the shards' summary files");
  batch->add_option("-j,--jobs", command.parallel_jobs, "Jobs run at the same time (default 1)")
      ->check(CLI::Range(1, 1024));
  batch->add_option("--summary", command.summary,
                    "Write the summary (JSON lines) to this file instead of standard output");
  auto* shard = batch->add_option("--shard", command.shard,
                                  "I/N: run only shard I of N (0 <= I < N; the same shares on every node)");
  batch->add_option("--cache", command.cache,
                    "A cache folder shared by the farm: a job whose key (SHA-256 of genusmap's version, the "
                    "inputs' bytes and the options) is there is copied out, a finished one is published");
  auto* merge = batch->add_option("--merge-summaries", command.merge,
                                  "Join the summary PARTS of the shards into this file, in manifest order");
  auto* slurm = batch->add_option("--slurm", command.slurm,
                                  "Write a Slurm job array for the manifest into this folder (see --submit)");
  batch
      ->add_option("--tasks", command.tasks,
                   "With --slurm: array tasks, one shard each (default one per job, "
                   "at most 8)")
      ->check(CLI::Range(std::size_t(1), std::size_t(100000)));
  batch->add_option("--partition", command.partition, "With --slurm: the partition");
  batch
      ->add_option("--cpus-per-task", command.cpus_per_task,
                   "With --slurm: CPUs per task, its --threads (default 2)")
      ->check(CLI::Range(1, 1024));
  batch->add_option("--time", command.time, "With --slurm: each task's time limit (Slurm's format)");
  batch->add_option("--sbatch-arg", command.sbatch_args,
                    "With --slurm: one more #SBATCH argument (repeatable)");
  batch->add_flag("--submit", command.submit, "With --slurm: submit the array and its merge job with sbatch");
  merge->excludes(shard)->excludes(slurm);
  slurm->excludes(shard);
  batch->footer(
      "Examples:\n"
      "  genusmap batch farm.json -j 2 --summary farm.jsonl\n"
      "  genusmap batch farm.json --shard 1/3 --cache /shared/cache --summary part-1.jsonl\n"
      "  genusmap batch farm.json --merge-summaries farm.jsonl part-0.jsonl part-1.jsonl part-2.jsonl\n"
      "  genusmap batch farm.json --slurm farm-run --tasks 8 --cache /shared/cache --submit\n"
      "Optional job keys mirror `morph`: frames, duration, subdiv, subdiv_scheme, preview, landmarks, "
      "src_up,\n"
      "src_view, dst_up, dst_view (\"X,Y,Z\" or [x,y,z]), align (auto, none), morph_space (target,\n"
      "aligned); relative paths are relative to the manifest. A\n"
      "failing job does not stop the others; the exit code is 1 when any failed (or, merging, is missing).\n"
      "Summary status: ok, failed, skipped (output up to date: its key in OUT.genusmap-hash), cached\n"
      "(copied from --cache), missing (merge only). A job whose checks fail (as `morph` checks them) is\n"
      "failed, its error the failed check and its figure; its output is written for inspection without\n"
      "a hash or a cache entry, so a rerun retries it. SIGTERM or SIGINT (a cancelled or timed-out task)\n"
      "removes the temporaries of the jobs in progress and exits 143 or 130: nothing partial is left.\n"
      "--slurm writes DIR/array.sbatch (task I runs --shard I/N with --threads its CPUs, log in\n"
      "DIR/logs/task-I.log, summary DIR/parts/part-I.jsonl), DIR/merge.sbatch (after every task: the one\n"
      "summary DIR/summary.jsonl, its exit status also in DIR/merge.exit) and DIR/submit.sh; without\n"
      "--submit nothing is submitted.");
  return batch;
}

namespace {

std::string absolute_path(const std::string& path) {
  return std::filesystem::absolute(path).lexically_normal().string();
}

int write_slurm(const BatchCommand& command, const std::vector<BatchEntry>& entries) {
  if (entries.empty()) throw CommandError{kExitUsage, command.manifest + ": the manifest has no jobs"};
  SlurmPlan plan;
  plan.folder = absolute_path(command.slurm);
  for (const std::string* path : std::initializer_list<const std::string*>{&plan.folder, &command.cache})
    if (path->find_first_of(" \t\n'\"\\") != std::string::npos)
      throw CommandError{kExitUsage,
                         "--slurm and --cache need paths without spaces or quotes (#SBATCH lines): " + *path};
  plan.manifest = absolute_path(command.manifest);
  std::error_code error;
  plan.genusmap = std::filesystem::canonical("/proc/self/exe", error).string();
  if (error) throw CommandError{kExitFailed, "cannot find genusmap's own path: " + error.message()};
  if (!command.cache.empty()) plan.cache = absolute_path(command.cache);
  plan.tasks = command.tasks ? command.tasks : std::min<std::size_t>(entries.size(), 8);
  plan.cpus_per_task = command.cpus_per_task;
  plan.partition = command.partition;
  plan.time = command.time;
  plan.extra = command.sbatch_args;
  write_slurm_plan(plan);
  if (!command.submit) {
    std::cout << "genusmap batch: wrote " << plan.folder << "/array.sbatch (" << plan.tasks << " tasks) and "
              << plan.folder << "/merge.sbatch; submit with: bash " << plan.folder << "/submit.sh\n";
    return kExitOk;
  }
  const auto [array, merge] = submit_slurm_plan(plan);
  std::cout << "genusmap batch: submitted array job " << array << " (" << plan.tasks
            << " tasks) and merge job " << merge << "; summary: " << plan.folder << "/summary.jsonl\n";
  return kExitOk;
}

}  // namespace

int run_batch(const BatchCommand& command) {
  if (!command.parts.empty() && command.merge.empty())
    throw CommandError{kExitUsage, "summary parts are given only with --merge-summaries"};
  if (command.submit && command.slurm.empty()) throw CommandError{kExitUsage, "--submit needs --slurm DIR"};
  std::vector<BatchEntry> entries = read_manifest(command.manifest);
  if (!command.merge.empty()) return merge_summaries(entries, command.merge, command.parts);
  if (!command.slurm.empty()) return write_slurm(command, entries);

  std::vector<std::size_t> jobs(entries.size());
  std::iota(jobs.begin(), jobs.end(), 0);
  if (!command.shard.empty()) {
    const auto [shard, shards] = parse_shard(command.shard);
    jobs = shard_jobs(entries, shard, shards);
  }
  std::optional<JobCache> cache;
  if (!command.cache.empty()) cache.emplace(command.cache);
  remove_partial_outputs_on_termination();
  const std::vector<nlohmann::json> lines =
      run_entries(entries, jobs, command.parallel_jobs, cache ? &*cache : nullptr);
  std::string summary;
  bool failed = false;
  for (const auto& line : lines) {
    summary += line.dump();
    summary += '\n';
    failed |= line["status"] == "failed";
  }
  if (command.summary.empty()) {
    std::cout << summary;
  } else {
    const OutputsInProgress writing({command.summary});
    write_text_atomically(command.summary, summary);
  }
  return failed ? kExitFailed : kExitOk;
}

}  // namespace genusmap::cli
