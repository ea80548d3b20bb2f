// Every kind of glTF file genusmap writes, checked by the Khronos glTF-Validator (npm
// gltf-validator, installed by scripts/clients.sh): 0 errors and 0 warnings.
#include <catch2/catch.hpp>

#include <filesystem>

#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {}  // namespace

TEST_CASE("the glTF-Validator passes every kind of glTF file genusmap writes", "[gltf_validator]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "gltf-validator"))
    FAIL("the glTF-Validator is not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("gltf-validator");
  const auto g2 = folder / "g2.obj", g1 = folder / "g1.obj";
  REQUIRE(run_tool("generate --genus 2 --faces 2000 -o " + g2.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + g1.string()).exit_code == 0);
  const std::vector<std::filesystem::path> files = {folder / "static.glb", folder / "static.gltf",
                                                    folder / "loops.glb",  folder / "loops.gltf",
                                                    folder / "map.glb",    folder / "map.gltf"};
  REQUIRE(run_tool("generate --genus 3 --faces 3000 -o " + files[0].string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 3000 -o " + files[1].string()).exit_code == 0);
  REQUIRE(run_tool("loops " + g2.string() + " -o " + files[2].string()).exit_code == 0);
  REQUIRE(run_tool("loops " + g1.string() + " -o " + files[3].string()).exit_code == 0);
  REQUIRE(wrote_outputs(run_tool("map " + g2.string() + " " + g1.string() + " -o " + files[4].string())));
  REQUIRE(wrote_outputs(run_tool("map " + g1.string() + " " + g2.string() + " -o " + files[5].string())));
  const ToolRun run = validate_gltf(files);
  INFO(run.out);
  REQUIRE(run.exit_code == 0);
  for (const auto& f : files) CHECK_THAT(run.out, Catch::Contains(f.string() + ": 0 errors, 0 warnings"));
  CHECK_THAT(run.out, Catch::Contains("map.glb: 0 errors, 0 warnings, 0 infos, morph targets"));

  // The check can fail: a GLB whose binary chunk is cut short is an error.
  const auto broken = folder / "broken.glb";
  std::string bytes = read_text(files[0]);
  write_text(broken, bytes.substr(0, bytes.size() - 64));
  CHECK(validate_gltf({broken}).exit_code == 1);
}
