// Blender 3.4 (Debian's `blender`, with `python3-numpy`) imports genusmap's textured morphs with
// its own glTF add-on: the plain and the quantized file come in whole (every part a mesh with its
// shape key, both UV sets, the colours, the materials and textures, the animation, both variants);
// EXT_meshopt_compression it refuses by name. Runs when `blender` is on the PATH
// (scripts/clients.sh installs it unless GENUSMAP_BLENDER=0); skipped with a message otherwise.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

namespace {

nlohmann::json blender_import(const std::filesystem::path& file) {
  const ToolRun run =
      run_command("blender -b --factory-startup --python " + std::string(GENUSMAP_SOURCE_DIR) +
                  "/scripts/blender_import.py -- " + file.string() + " 2>&1");
  const auto at = run.out.find("RESULT ");
  INFO(run.out);
  REQUIRE(at != std::string::npos);
  return nlohmann::json::parse(run.out.substr(at + 7, run.out.find('\n', at) - at - 7));
}

}  // namespace

TEST_CASE("Blender imports the plain and quantized textured morph, and refuses meshopt by name",
          "[blender]") {
  if (run_command("command -v blender > /dev/null").exit_code != 0) {
    WARN("skipped: blender is not installed (apt-get install blender python3-numpy)");
    return;
  }
  const auto folder = scratch_folder("blender-import");
  const auto src = folder / "src.obj", dst = folder / "dst.obj";
  REQUIRE(run_tool("generate --genus 2 --faces 2000 --textured -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 --textured --colors -o " + dst.string()).exit_code == 0);
  for (const auto& [name, options] : {std::pair{"plain.glb", ""}, std::pair{"quantized.glb", "--quantize"},
                                      std::pair{"meshopt.glb", "--compress meshopt"}})
    REQUIRE(wrote_outputs(run_tool("morph " + src.string() + " " + dst.string() +
                                   " --frames 5 --embed-textures -o " + (folder / name).string() + " " +
                                   options)));
  for (const char* name : {"plain.glb", "quantized.glb"}) {
    const nlohmann::json r = blender_import(folder / name);
    INFO(r.dump());
    REQUIRE_FALSE(r.contains("error"));
    CHECK(r["meshes"].get<int>() > 1);
    CHECK(r["shape_keys"] == r["meshes"]);
    CHECK(r["uv_layers"] == 2);
    CHECK(r["color_attributes"] == 1);
    CHECK(r["images"] == 2);
    CHECK(r["variants"] == 2);
    CHECK(r["actions"].get<int>() >= 1);
  }
  const nlohmann::json m = blender_import(folder / "meshopt.glb");
  INFO(m.dump());
  REQUIRE(m.contains("error"));
  CHECK(m["error"].get<std::string>().find("EXT_meshopt_compression") != std::string::npos);
}

TEST_CASE("Blender imports the morph of an open surface: every part with its shape key, and the action",
          "[blender][open_surface]") {
  if (run_command("command -v blender > /dev/null").exit_code != 0) {
    WARN("skipped: blender is not installed (apt-get install blender python3-numpy)");
    return;
  }
  const auto folder = scratch_folder("blender-open");
  const auto src = folder / "open.obj", dst = folder / "plate.obj", glb = folder / "open.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 2000 --holes 2 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 1500 -o " + dst.string()).exit_code == 0);
  REQUIRE(wrote_outputs(
      run_tool("morph " + src.string() + " " + dst.string() + " --frames 5 -o " + glb.string())));
  const nlohmann::json r = blender_import(glb);
  INFO(r.dump());
  REQUIRE_FALSE(r.contains("error"));
  CHECK(r["meshes"].get<int>() > 1);
  CHECK(r["shape_keys"] == r["meshes"]);
  CHECK(r["actions"].get<int>() >= 1);
}

TEST_CASE("Blender imports the morph of files with several parts: every triangle, shape keys, the action",
          "[blender][multipart]") {
  if (run_command("command -v blender > /dev/null").exit_code != 0) {
    WARN("skipped: blender is not installed (apt-get install blender python3-numpy)");
    return;
  }
  const auto folder = scratch_folder("blender-parts");
  const auto src = folder / "parts3.obj", dst = folder / "parts2.obj", glb = folder / "parts.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 4000 --parts 3 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 20000 --parts 2 -o " + dst.string()).exit_code == 0);
  const ToolRun run =
      run_tool("morph " + src.string() + " " + dst.string() + " --frames 5 -o " + glb.string() + " --json -");
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  const nlohmann::json r = blender_import(glb);
  INFO(r.dump());
  REQUIRE_FALSE(r.contains("error"));
  CHECK(r["meshes"] == report["animation"]["parts"]);
  CHECK(r["shape_keys"] == r["meshes"]);
  CHECK(r["faces"] == report["animation"]["glb_faces"]);
  CHECK(r["actions"].get<int>() >= 1);
}
