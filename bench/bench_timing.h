#pragma once
// Timing and memory figures shared by the benchmarks.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <type_traits>
#include <utility>

namespace genusmap::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// The best wall time of `repeats` runs of work().
template <class F>
double best_seconds(int repeats, F&& work) {
  double best = 1e30;
  for (int i = 0; i < repeats; ++i) {
    const auto start = Clock::now();
    work();
    best = std::min(best, seconds_since(start));
  }
  return best;
}

/// What fastest_of() keeps: the result of the fastest run, its wall time, and the first run's.
template <class Result>
struct FastestRun {
  Result result;
  double seconds = 0;        ///< the fastest run
  double first_seconds = 0;  ///< the first (cold) run, which pays for fresh memory as a pipeline run does
};

/// Runs work() `repeats` times (at least once) and keeps the result of the fastest run.
template <class Work>
auto fastest_of(int repeats, Work&& work) {
  FastestRun<std::decay_t<decltype(work())>> best;
  for (int i = 0; i < std::max(repeats, 1); ++i) {
    const auto start = Clock::now();
    auto result = work();
    const double seconds = seconds_since(start);
    if (i == 0) best.first_seconds = seconds;
    if (i == 0 || seconds < best.seconds) {
      best.result = std::move(result);
      best.seconds = seconds;
    }
  }
  return best;
}

/// Peak resident memory of this process so far.
inline double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

}  // namespace genusmap::bench
