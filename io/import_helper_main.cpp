// genusmap-import: the process in which genusmap's reader runs Assimp (see import_helper.h), so
// that a loader crashing on a malformed file takes only this process down.
#include <sys/resource.h>
#include <sys/stat.h>

#include <cstdint>

#include "import_helper.h"

// AddressSanitizer reserves far more address space than a limit would allow; under it the helper
// caps the size of one allocation (512 MiB: sanitizer builds read small test files) and the
// resident memory instead; the runtime reads these defaults, and without the runtime nothing calls
// them. The DAE above then ends the helper in 3 s, an import error like any other crash.
extern "C" const char* __asan_default_options() {
  return "allocator_may_return_null=1:max_allocation_size_mb=512:soft_rss_limit_mb=1536";
}
// Present when the AddressSanitizer runtime is linked in, whether or not this file was compiled
// with it (the fuzz build instruments the libraries only).
extern "C" void __asan_init() __attribute__((weak));

int main(int argc, char** argv) {
  // Some malformed files make Assimp allocate without end (a 25 KB DAE grows its arrays for minutes
  // towards tens of GB). The address space is capped well above what an honest import needs
  // (measured: peak resident memory 4-6 bytes per byte of a 1M-face PLY, OFF or OBJ file): 512 MiB
  // plus 16 bytes per byte of the file. Such a file then fails within seconds with std::bad_alloc
  // ("out of memory") instead of filling a build farm's machine until the watchdog stops it.
  struct stat file {};
  if (&__asan_init == nullptr && argc == 2 && ::stat(argv[1], &file) == 0) {
    const std::uint64_t limit = (std::uint64_t(512) << 20) + std::uint64_t(file.st_size) * 16;
    const rlimit cap{limit, limit};
    ::setrlimit(RLIMIT_AS, &cap);
  }
  return genusmap::io::import_helper_main(argc, argv);
}
