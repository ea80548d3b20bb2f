// `genusmap batch`: the morphs of a manifest (batch_manifest.h), a few at a time, one JSON summary
// line per job in manifest order; a job whose output is up to date with its inputs is skipped.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <tbb/parallel_for.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "batch_manifest.h"
#include "commands.h"
#include "files.h"
#include "morph_job.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// FNV-1a, 64 bits: identifies a job's inputs and options (not a cryptographic hash).
struct Fnv1a {
  std::uint64_t state = 14695981039346656037ull;
  void add(std::string_view bytes) {
    for (const unsigned char c : bytes) state = (state ^ c) * 1099511628211ull;
    state = (state ^ 0xff) * 1099511628211ull;  // field separator
  }
  std::string hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(state));
    return text;
  }
};

/// Runs one entry (unless its output is up to date) into its summary line.
/// \throw CommandError or another exception when the entry or its morph fails.
void run_entry(const BatchEntry& e, nlohmann::json& line) {
  if (!e.error.empty()) throw CommandError{kExitUsage, e.error};
  Fnv1a hash;
  hash.add(GENUSMAP_VERSION);
  hash.add(gm::io::file_bytes(e.job.source));
  hash.add(gm::io::file_bytes(e.job.target));
  if (!e.job.landmarks.empty()) hash.add(gm::io::file_bytes(e.job.landmarks));
  hash.add(e.options.dump());
  const std::string stamp = e.job.out + ".genusmap-hash";
  if (std::filesystem::exists(e.job.out) && gm::io::file_bytes(stamp) == hash.hex() + "\n") {
    line["status"] = "skipped";
    return;
  }
  const nlohmann::json report = run_morph_job(e.job);
  line["source_genus"] = report["source"]["genus"];
  line["target_genus"] = report["target"]["genus"];
  line["bytes"] = report["output"]["bytes"];
  line["checks_ok"] = report["checks"]["failed"].empty();
  line["quality"] = report["quality"];
  line["stage_seconds"] = report["seconds"];
  if (const std::string failure = check_failure(report); !failure.empty()) {
    // The output stays for inspection, but without a stamp: a rerun retries the job.
    std::error_code ignored;
    std::filesystem::remove(stamp, ignored);
    throw CommandError{kExitFailed, failure};
  }
  line["status"] = "ok";
  const std::string temporary = stamp + ".partial";
  std::ofstream(temporary) << hash.hex() << '\n';
  std::filesystem::rename(temporary, stamp);
}

/// Runs every job of the manifest, at most `parallel_jobs` at a time (each job's own parallel
/// stages share the same threads); returns the summary lines in manifest order.
std::vector<nlohmann::json> run_entries(std::vector<BatchEntry>& entries, int parallel_jobs) {
  std::vector<nlohmann::json> lines(entries.size());
  const std::size_t lanes =
      std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(parallel_jobs), entries.size()));
  tbb::parallel_for(std::size_t(0), lanes, [&](std::size_t lane) {
    for (std::size_t i = lane; i < entries.size(); i += lanes) {
      BatchEntry& e = entries[i];
      nlohmann::json line = {{"src", e.job.source}, {"dst", e.job.target}, {"out", e.job.out}};
      const auto start = std::chrono::steady_clock::now();
      try {
        run_entry(e, line);
      } catch (const CommandError& x) {
        line["status"] = "failed";
        line["error"] = x.message;
      } catch (const std::exception& x) {
        line["status"] = "failed";
        line["error"] = x.what();
      }
      line["seconds"] = seconds_since(start);
      lines[i] = std::move(line);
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
  batch->add_option("-j,--jobs", command.parallel_jobs, "Jobs run at the same time (default 1)")
      ->check(CLI::Range(1, 1024));
  batch->add_option("--summary", command.summary,
                    "Write the summary (JSON lines) to this file instead of standard output");
  batch->footer(
      "Example:\n  genusmap batch farm.json -j 2 --summary farm.jsonl\n"
      "Optional job keys mirror `morph`: frames, duration, subdiv, subdiv_scheme, preview, src_up, "
      "src_view,\n"
      "dst_up, dst_view (\"X,Y,Z\" or [x,y,z]); relative paths are relative to the manifest. A failing job "
      "does\n"
      "not stop the others; the exit code is 1 when any failed. A job whose output exists from the same "
      "input bytes and options (hash in\n"
      "OUT.genusmap-hash) is skipped. A job whose checks fail (as `morph` checks them) is `failed`, its "
      "error the\n"
      "failed check and its figure, its line still has the quality figures; its output is written for "
      "inspection\n"
      "without a hash, so a rerun retries it.");
  return batch;
}

int run_batch(const BatchCommand& command) {
  std::vector<BatchEntry> entries = read_manifest(command.manifest);
  const std::vector<nlohmann::json> lines = run_entries(entries, command.parallel_jobs);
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
    const std::string temporary = command.summary + ".partial";
    std::ofstream(temporary, std::ios::binary) << summary;
    std::filesystem::rename(temporary, command.summary);
  }
  return failed ? kExitFailed : kExitOk;
}

}  // namespace genusmap::cli
