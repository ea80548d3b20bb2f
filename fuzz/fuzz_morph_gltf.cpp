// libFuzzer target: a glTF morph animation (GLB or glTF JSON) through `genusmap refine`: read back
// as genusmap's morph layout, refined once when small, written again and read back.
#include <cstdio>
#include <cstdlib>

#include "fuzz_inputs.h"
#include "fuzz_scratch.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  genusmap::fuzz::fuzz_setup("fuzz_morph_gltf");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string broken =
      genusmap::fuzz::morph_gltf_one({data, size}, genusmap::fuzz::fuzz_setup("fuzz_morph_gltf"));
  if (!broken.empty()) {
    std::fprintf(stderr, "fuzz_morph_gltf: %s\n", broken.c_str());
    std::abort();
  }
  return 0;
}
