// libFuzzer target: the loop search of `genusmap loops` (fair Morse function, Reeb graph, saddle
// pairing, Jacobi loops) on small closed meshes decoded from the bytes, with its invariants checked.
#include <cstdio>
#include <cstdlib>

#include "fuzz_inputs.h"
#include "fuzz_scratch.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  genusmap::fuzz::fuzz_setup("fuzz_loops");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken =
      genusmap::fuzz::loops_one({data, size}, genusmap::fuzz::fuzz_setup("fuzz_loops"));
  if (!broken.empty()) {
    std::fprintf(stderr, "fuzz_loops: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
