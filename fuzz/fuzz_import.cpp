// libFuzzer target: a mesh file of any readable format (the first byte picks the extension) through
// import, validation and the closed-surface gate, as `genusmap info` and `genusmap loops` read it.
#include <cstdio>
#include <cstdlib>

#include "fuzz_inputs.h"
#include "fuzz_scratch.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  genusmap::fuzz::fuzz_setup("fuzz_import");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken =
      genusmap::fuzz::import_one({data, size}, genusmap::fuzz::fuzz_setup("fuzz_import"));
  if (!broken.empty()) {
    std::fprintf(stderr, "fuzz_import: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
