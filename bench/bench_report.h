#pragma once
/// Machine-readable figures of one benchmark run, the contract between the benchmarks and the suite
/// driver (bench_suite.cpp). A benchmark given `--json FILE` writes one object:
///
///   {"bench": "map_bench", "faces": 100000, "peak_rss_mib": 812.5,
///    "stages": [{"name": "embedding", "faces": 99840, "seconds": {"1": 0.31, "2": 0.17}}, ...],
///    "baselines": [{"name": "...", "genusmap": "...", "peer": "...",
///                   "genusmap_seconds": 0.17, "peer_seconds": 0.52, "check": "..."}, ...],
///    "notes": ["..."]}
///
/// A stage's "seconds" holds its best wall time per thread count (keys "1", "2"; a count that was
/// not measured is absent; the suite merges the files of processes that timed different counts); "faces" is
/// the input size the stage is charged with, for faces per second. A baseline compares genusmap's own
/// computation with a peer doing the same job in the same process; the suite reports peer_seconds /
/// genusmap_seconds. A baseline may instead name the genusmap figure it is to be set against ("versus":
/// {"bench", "stage", "threads"}), when the peer runs in a process of its own.
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "bench_timing.h"

namespace genusmap::bench {

class Report {
public:
  explicit Report(std::string bench, double faces) {
    json_["bench"] = std::move(bench);
    json_["faces"] = faces;
    json_["stages"] = nlohmann::json::array();
    json_["baselines"] = nlohmann::json::array();
    json_["notes"] = nlohmann::json::array();
  }

  /// seconds_1 / seconds_2: best wall time on 1 / 2 threads; a negative time was not measured.
  void stage(const std::string& name, double faces, double seconds_1, double seconds_2) {
    if (seconds_1 >= 0) stage_seconds(name, faces, 1, seconds_1);
    if (seconds_2 >= 0) stage_seconds(name, faces, 2, seconds_2);
    if (seconds_1 < 0 && seconds_2 < 0) stage_seconds(name, faces, 0, -1);
  }

  /// The best wall time of a stage on `threads` threads; a stage reported again (another thread
  /// count) is merged into its entry. threads == 0 only lists the stage.
  void stage_seconds(const std::string& name, double faces, int threads, double seconds) {
    nlohmann::json& stages = json_["stages"];
    auto it = std::find_if(stages.begin(), stages.end(),
                           [&](const nlohmann::json& s) { return s["name"] == name; });
    if (it == stages.end()) {
      stages.push_back({{"name", name}, {"faces", faces}, {"seconds", nlohmann::json::object()}});
      it = stages.end() - 1;
    }
    if (threads > 0) (*it)["seconds"][std::to_string(threads)] = seconds;
  }

  /// check: how the two were shown to do the same job (e.g. the largest difference of the results).
  void baseline(const std::string& name, const std::string& genusmap, double genusmap_seconds,
                const std::string& peer, double peer_seconds, const std::string& check) {
    json_["baselines"].push_back({{"name", name},
                                  {"genusmap", genusmap},
                                  {"genusmap_seconds", genusmap_seconds},
                                  {"peer", peer},
                                  {"peer_seconds", peer_seconds},
                                  {"check", check}});
  }

  void note(const std::string& text) { json_["notes"].push_back(text); }
  nlohmann::json& json() { return json_; }

  /// Adds this process's peak memory and writes the object; an empty path writes nothing.
  void write(const std::filesystem::path& path) {
    if (path.empty()) return;
    json_["peak_rss_mib"] = peak_rss_mib();
    std::ofstream out(path);
    out << json_.dump(2) << '\n';
    if (!out) std::fprintf(stderr, "cannot write %s\n", path.string().c_str());
  }

private:
  nlohmann::json json_;
};

/// "100000", "100k", "1M" or "1.5M" as a face count; 0 when it is none of these.
inline unsigned parse_face_count(std::string_view text) {
  double scale = 1;
  if (!text.empty() && (text.back() == 'k' || text.back() == 'K')) scale = 1e3;
  if (!text.empty() && (text.back() == 'm' || text.back() == 'M')) scale = 1e6;
  if (scale != 1) text.remove_suffix(1);
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc{} || end != text.data() + text.size() || !(value > 0) || value * scale > 4e9)
    return 0;
  return unsigned(value * scale + 0.5);
}

/// The options every benchmark takes when the suite runs it on one size:
///   --faces N (10k, 1M, ...), --threads 2,1 (the thread counts to time, each under
///   tbb::global_control), --repeats R (best of R), --genus G, --json FILE.
/// faces == 0 means none was given: the benchmark then runs its own default sizes. The suite runs
/// each thread count in a process of its own, so that no run inherits another's warm memory; the
/// baselines are measured by the process that times 2 threads.
struct SuiteOptions {
  unsigned faces = 0;
  std::vector<int> threads{2, 1};
  int repeats = 0;  ///< 0: the benchmark's default
  int genus = -1;   ///< -1: the benchmark's default
  std::filesystem::path json;
  std::string error;  ///< non-empty: the arguments were not understood
  bool with_baselines() const { return std::find(threads.begin(), threads.end(), 2) != threads.end(); }
  /// The given value, or the benchmark's default when none was given.
  unsigned faces_or(unsigned fallback) const { return faces > 0 ? faces : fallback; }
  int repeats_or(int fallback) const { return repeats > 0 ? repeats : fallback; }
  int genus_or(int fallback) const { return genus >= 0 ? genus : fallback; }
};

inline SuiteOptions parse_suite_options(int argc, char** argv) {
  SuiteOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--faces" && has_value) {
      options.faces = parse_face_count(argv[++i]);
      if (options.faces == 0) options.error = "--faces takes a count such as 100000, 100k or 1M";
    } else if (arg == "--threads" && has_value) {
      options.threads.clear();
      for (std::string_view list = argv[++i]; !list.empty();) {
        const std::size_t comma = std::min(list.find(','), list.size());
        int t = 0;
        const auto [end, error] = std::from_chars(list.data(), list.data() + comma, t);
        if (error != std::errc{} || end != list.data() + comma || t < 1) {
          options.error = "--threads takes thread counts such as 2,1";
          break;
        }
        options.threads.push_back(t);
        list.remove_prefix(std::min(comma + 1, list.size()));
      }
      if (options.threads.empty() && options.error.empty()) options.error = "--threads is empty";
    } else if (arg == "--repeats" && has_value) {
      options.repeats = std::atoi(argv[++i]);
      if (options.repeats < 1) options.error = "--repeats takes a count >= 1";
    } else if (arg == "--genus" && has_value) {
      options.genus = std::atoi(argv[++i]);
      if (options.genus < 0 || options.genus > 32) options.error = "--genus takes 0 .. 32";
    } else if (arg == "--json" && has_value) {
      options.json = argv[++i];
    } else {
      options.error = "unknown argument " + std::string(arg);
    }
  }
  return options;
}

/// Prints the usage line of a benchmark that takes SuiteOptions; returns the exit code 2.
inline int suite_usage(const char* bench, const std::string& error) {
  std::fprintf(stderr,
               "%s: %s\nusage: %s [--faces N] [--threads 2,1] [--repeats R] [--genus G] [--json FILE]\n",
               bench, error.c_str(), bench);
  return 2;
}

}  // namespace genusmap::bench
