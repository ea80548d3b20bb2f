// libFuzzer target: a landmark file (`map/morph --landmarks FILE.json`, a batch job's `landmarks`)
// read and its pairs resolved on two small meshes, as the tool does before the engine sees them.
#include <cstdio>
#include <cstdlib>

#include "fuzz_inputs.h"
#include "fuzz_scratch.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  genusmap::fuzz::fuzz_setup("fuzz_landmark_file");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken =
      genusmap::fuzz::landmark_file_one({data, size}, genusmap::fuzz::fuzz_setup("fuzz_landmark_file"));
  if (!broken.empty()) {
    std::fprintf(stderr, "fuzz_landmark_file: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
