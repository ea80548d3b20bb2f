#pragma once
// Timing and memory figures shared by the benchmarks.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>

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

/// Peak resident memory of this process so far.
inline double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

}  // namespace genusmap::bench
