#pragma once
/// What the benchmarks' main() functions share: the options of the suite and the dispatch between
/// one suite size and a benchmark's own sizes, the thread counts to time, the generated pairs.
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <string>
#include <utility>

#include "bench_report.h"
#include "bench_timing.h"
#include "mesh.h"
#include "procedural.h"

namespace genusmap::bench {

/// main() of a benchmark that takes SuiteOptions: the usage line and exit code 2 for arguments it
/// does not understand; with --faces one size for the suite, run_size(options), otherwise the
/// benchmark's own sizes, run_default(options). An exception stops the run with "bench stopped:
/// <what>" and exit code 1.
template <class RunSize, class RunDefault>
int suite_main(const char* bench, int argc, char** argv, RunSize&& run_size, RunDefault&& run_default) {
  const SuiteOptions options = parse_suite_options(argc, argv);
  if (!options.error.empty()) return suite_usage(bench, options.error);
  try {
    if (options.faces > 0)
      std::forward<RunSize>(run_size)(options);
    else
      std::forward<RunDefault>(run_default)(options);
  } catch (const std::exception& e) {
    std::printf("bench stopped: %s\n", e.what());
    return 1;
  }
  return 0;
}

/// The same for a benchmark that runs one way, the options deciding its size.
template <class Run>
int suite_main(const char* bench, int argc, char** argv, Run&& run) {
  return suite_main(bench, argc, argv, run, run);
}

/// The last line of a benchmark that reports its memory.
inline void print_peak_memory() { std::printf("peak memory %.0f MiB\n", peak_rss_mib()); }

/// run(options), then print_peak_memory(): a run for suite_main() that reports its memory.
template <class Run>
auto with_peak_memory(Run run) {
  return [run](const SuiteOptions& options) {
    run(options);
    print_peak_memory();
  };
}

/// "s" for a count other than one: "%d thread%s".
inline const char* plural(int count) { return count == 1 ? "" : "s"; }

/// body(threads) for each of options.threads in turn, TBB limited to that many threads.
template <class Body>
void for_each_thread_count(const SuiteOptions& options, Body&& body) {
  for (const int threads : options.threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    body(threads);
  }
}

/// A pair of generated genus-g plates (make_genus_surface) of about `faces` faces each, corner
/// tables built: what the map, morph, landmark and refinement benchmarks map.
struct GeneratedPair {
  Mesh source, target;
};
inline GeneratedPair generated_pair(int source_genus, int target_genus, Index faces) {
  GeneratedPair pair{make_genus_surface(source_genus, faces), make_genus_surface(target_genus, faces)};
  pair.source.build_corner_table();
  pair.target.build_corner_table();
  return pair;
}

/// The suite's pair for the map and morph benchmarks: genus G (--genus, default 3) -> genus 1, of
/// --faces faces each.
struct SuitePair {
  int source_genus = 3, target_genus = 1;
  GeneratedPair meshes;
  std::string name;  ///< "pair of N faces"
  double faces = 0;  ///< the source's faces, the figure the stages are charged with
};
inline SuitePair suite_pair(const SuiteOptions& options) {
  SuitePair pair;
  pair.source_genus = options.genus_or(3);
  pair.meshes = generated_pair(pair.source_genus, pair.target_genus, options.faces);
  pair.name = "pair of " + std::to_string(options.faces) + " faces";
  pair.faces = pair.meshes.source.num_faces();
  return pair;
}

}  // namespace genusmap::bench
