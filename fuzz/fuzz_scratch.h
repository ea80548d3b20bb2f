#pragma once
// Per-process scratch folder and single-threaded TBB for the libFuzzer targets.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <tbb/global_control.h>

namespace genusmap::fuzz {

/// A folder of this process's own under /dev/shm (memory, not disk) or the temporary folder,
/// removed at exit. One TBB thread from then on: a run is reproducible from its input alone and
/// no worker pool competes with the fuzzer for the cores.
inline const std::filesystem::path& fuzz_setup(const char* target) {
  static tbb::global_control* const one_thread =
      new tbb::global_control(tbb::global_control::max_allowed_parallelism, 1);
  (void)one_thread;
  static const std::filesystem::path folder = [target] {
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm")
                                           ? std::filesystem::path("/dev/shm")
                                           : std::filesystem::temp_directory_path();
    auto path = base / ("genusmap-" + std::string(target) + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  static const bool cleanup = [] {
    std::atexit([] {
      std::error_code ignored;
      std::filesystem::remove_all(folder, ignored);
    });
    return true;
  }();
  (void)cleanup;
  return folder;
}

}  // namespace genusmap::fuzz
