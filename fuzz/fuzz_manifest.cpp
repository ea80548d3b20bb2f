// libFuzzer target: the bytes as the manifest of `genusmap batch`, parsed as the tool parses it
// (tools/batch_manifest.h) without running a job. A manifest is refused as invalid input in one
// line that names the file, or gives one entry per job: an entry with its own error, or a job
// whose paths are set and whose options hash and print as the batch hashes and prints them.
// Anything else (another exception, a crash, a leak, a hang) is a bug.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "batch_manifest.h"
#include "cli_common.h"

namespace cli = genusmap::cli;

namespace {

/// Where the fuzzed manifest claims to be: job paths resolve against its folder.
constexpr const char* kManifest = "farm/manifest.json";

/// Empty, or the invariant the manifest `text` broke.
std::string manifest_defect(const std::string& text) {
  std::vector<cli::BatchEntry> entries;
  try {
    entries = cli::parse_manifest(text, kManifest);
  } catch (const cli::CommandError& e) {
    if (e.code != cli::kExitInvalidInput) return "a refused manifest is not invalid input: " + e.message;
    if (e.message.rfind(std::string(kManifest) + ": ", 0) != 0)
      return "the refusal does not start with the manifest's name: " + e.message;
    if (e.message.find_first_of("\r\n") != std::string::npos)
      return "the refusal is not one line: " + e.message;
    return {};
  }
  // Accepted: {"jobs": [...]}, one entry per job.
  if (entries.size() != nlohmann::json::parse(text)["jobs"].size())
    return "not one entry per job: " + std::to_string(entries.size()) + " entries";
  for (const cli::BatchEntry& e : entries) {
    // The summary line of a failing job, as `genusmap batch` prints it.
    const nlohmann::json line = {{"src", e.job.source},
                                 {"dst", e.job.target},
                                 {"out", e.job.out},
                                 {"status", "failed"},
                                 {"error", e.error}};
    (void)line.dump();
    if (!e.error.empty()) continue;
    if (e.job.source.empty() || e.job.target.empty() || e.job.out.empty())
      return "an accepted job has an empty path";
    (void)e.options.dump();  // what the job's hash is made of
  }
  return {};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string defect = manifest_defect(std::string(reinterpret_cast<const char*>(data), size));
  if (!defect.empty()) {
    std::fprintf(stderr, "fuzz_manifest: %s\n", defect.c_str());
    std::abort();
  }
  return 0;
}
