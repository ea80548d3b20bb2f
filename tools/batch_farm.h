#pragma once
/// `genusmap batch` past one machine: shards of a manifest, the merge of their summaries, a cache
/// shared by a farm, the scripts of a Slurm job array, and the clean-up of a task killed mid-job.
///
/// - A job's key is the SHA-256 of genusmap's version, the bytes of its inputs and landmark file,
///   and its options (as the manifest gives them). The same key means the same output bytes, on any
///   node and thread count (the pipeline is deterministic), so a cached output can stand in for a
///   run.
/// - Shard I of N is a fixed share of the manifest's jobs: the jobs in decreasing input size, each
///   given to the shard with the least input so far (ties to the lower shard). It depends only on
///   the manifest and its files' sizes, so every node computes the same shards.
/// - The cache is a folder on a file system every node sees: entry `KEY[0:2]/KEY/` holds the output
///   (`output`), its contact sheet when the job asks for one (`preview`) and the job's summary
///   figures (`line.json`). An entry is written in a temporary folder inside the cache and renamed
///   into place in one step, so a reader sees a whole entry or none, and two tasks that compute one
///   key at once leave one entry (the second rename fails and its copy is removed).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "batch_manifest.h"

namespace genusmap::cli {

/// `text` written to `path` through io::write_atomically (a temporary beside it renamed onto it).
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

/// Lower-case hex SHA-256 of `bytes` (OpenSSL's libcrypto).
std::string sha256_hex(std::string_view bytes);

/// The job's key (see above); its inputs are read whole. \pre the entry has no error.
std::string job_key(const BatchEntry& entry);

/// Manifest indices of shard `shard` of `shards` (ascending). \pre shard < shards.
std::vector<std::size_t> shard_jobs(const std::vector<BatchEntry>& entries, std::size_t shard,
                                    std::size_t shards);

/// "I/N" of --shard. \throw CommandError (usage) unless 0 <= I < N.
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text);

/// The cache folder of --cache.
class JobCache {
public:
  explicit JobCache(std::filesystem::path folder);

  /// When `key` is in the cache: the job's outputs are made the entry's (written only when their
  /// bytes differ, each through a temporary file renamed into place) and the summary figures
  /// stored with it go into `line`; true. False when there is no such entry.
  bool fetch(const std::string& key, const BatchEntry& entry, nlohmann::json& line) const;

  /// Publishes the finished job's outputs and summary figures under `key` (see above). A failure
  /// to publish is no failure of the job: it is said on standard error.
  void publish(const std::string& key, const BatchEntry& entry, const nlohmann::json& line) const;

  const std::filesystem::path& folder() const { return folder_; }

private:
  std::filesystem::path entry_folder(const std::string& key) const;
  std::filesystem::path folder_;
};

/// The summary lines of shard parts (JSON lines with a "job" index) joined in manifest order into
/// `out` (written through a temporary file). A job no part has a line for gets status "missing".
/// Returns kExitFailed when any job failed or is missing, else kExitOk. A part that cannot be read
/// is said on standard error and counts as absent.
int merge_summaries(const std::vector<BatchEntry>& entries, const std::string& out,
                    const std::vector<std::string>& parts);

/// What --slurm writes.
struct SlurmPlan {
  std::string folder;              ///< DIR: scripts, logs/, parts/, summary.jsonl, merge.exit
  std::string manifest;            ///< absolute
  std::string genusmap;            ///< the tool's absolute path, as the nodes run it
  std::string cache;               ///< absolute, "" for none
  std::size_t tasks = 0;           ///< array tasks (shards)
  int cpus_per_task = 2;           ///< also each task's --threads
  std::string partition, time;     ///< "" to leave them to the cluster's defaults
  std::vector<std::string> extra;  ///< more #SBATCH arguments, as given
};

/// Writes DIR/array.sbatch, DIR/merge.sbatch and DIR/submit.sh (see the README's farm section), and
/// clears the summaries of an earlier plan in DIR. \throw CommandError when DIR cannot be written.
void write_slurm_plan(const SlurmPlan& plan);

/// Submits the plan with sbatch (the array, then the merge job afterany the array) and returns the
/// two job ids. \throw CommandError (failed) when sbatch fails, with its message.
std::pair<std::string, std::string> submit_slurm_plan(const SlurmPlan& plan);

/// Removes what an earlier write to these targets left when its process was killed outright
/// (SIGKILL, a lost node): ".NAME.XXXXXX" temporaries beside them and NAME.partial. Called before
/// a job writes them again.
void remove_stale_temporaries(const std::vector<std::filesystem::path>& targets);

/// From now on, SIGTERM or SIGINT (a cancelled or timed-out Slurm task, a killed terminal) removes
/// the temporary files of every job registered with OutputsInProgress, and the process exits with
/// 128 + the signal's number: no partial output is left. Idempotent.
void remove_partial_outputs_on_termination();

/// While alive, the files a job is writing: targets whose temporaries (".NAME.XXXXXX" beside
/// them, as io::write_atomically makes them, or NAME.partial) are removed on termination, and
/// folders of this process removed whole.
class OutputsInProgress {
public:
  OutputsInProgress(std::vector<std::filesystem::path> targets,
                    std::vector<std::filesystem::path> folders = {});
  ~OutputsInProgress();
  OutputsInProgress(const OutputsInProgress&) = delete;
  OutputsInProgress& operator=(const OutputsInProgress&) = delete;

private:
  std::size_t slot_;
};

}  // namespace genusmap::cli
