// Textured assets through `genusmap morph` as a pipeline runs it: OBJ + MTL + texture files written
// by `genusmap generate --textured` (box-projected UVs with real seams, a checker texture whose hues
// differ per asset, vertex colours on the target), morphed into every glTF variant, keyframe OBJs
// and a contact sheet; read back by the Khronos validator, Assimp and three.js in headless Chromium.
#include <catch2/catch.hpp>

#include <fstream>

#include <nlohmann/json.hpp>

#include "mesh_io.h"
#include "mesh_validation.h"
#include "preview.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

struct TexturedPair {
  std::filesystem::path folder, src, dst;
};

/// Genus 2 with a texture -> genus 1 with a texture and vertex colours (a pair that meets every
/// check of the morph).
TexturedPair textured_pair(const std::string& name) {
  TexturedPair p;
  p.folder = scratch_folder(name);
  p.src = p.folder / "src.obj";
  p.dst = p.folder / "dst.obj";
  REQUIRE(run_tool("generate --genus 2 --faces 2000 --textured -o " + p.src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 --textured --colors -o " + p.dst.string()).exit_code ==
          0);
  return p;
}

bool has_clients() {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  return std::filesystem::exists(clients / "node_modules" / "gltf-validator") &&
         std::filesystem::exists(clients / "node_modules" / "three");
}

/// Mean RGB of a render's drawn pixels (not the white background), decoded by the preview's reader.
std::array<double, 3> mean_colour(const std::filesystem::path& png) {
  SurfaceMaterial m;
  m.texture_path = png.string();
  const io::PreviewTexture image = io::load_preview_texture(m);
  std::array<double, 3> sum{0, 0, 0};
  std::size_t n = 0;
  for (std::size_t i = 0; i < image.rgb.size() / 3; ++i) {
    const std::uint8_t* p = &image.rgb[3 * i];
    if (p[0] > 245 && p[1] > 245 && p[2] > 245) continue;
    ++n;
    for (int k = 0; k < 3; ++k) sum[k] += p[k];
  }
  REQUIRE(n > 1000);
  for (double& x : sum) x /= double(n);
  return sum;
}

}  // namespace

TEST_CASE("a textured pair morphs into valid glTF in every variant with both inputs' UVs and materials",
          "[textured_morph]") {
  if (!has_clients())
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const TexturedPair p = textured_pair("textured-morph-variants");
  const std::string pair = p.src.string() + " " + p.dst.string();
  const auto report = p.folder / "report.json";
  const ToolRun plain = run_tool(
      "morph " + pair + " --frames 5 -o " + (p.folder / "plain.glb").string() + " --json " + report.string() +
      " --frames-dir " + (p.folder / "frames").string() + " --preview " + (p.folder / "sheet.png").string());
  INFO(plain.out << plain.err);
  REQUIRE(plain.exit_code == 0);
  const nlohmann::json r = nlohmann::json::parse(read_text(report));
  CHECK(r["attributes"]["source"]["uv_sets"] == 1);
  CHECK(r["attributes"]["source"]["vertex_colors"] == false);
  CHECK(r["attributes"]["target"]["vertex_colors"] == true);
  CHECK(r["attributes"]["source"]["material"]["texture"] == (p.folder / "src.png").string());
  for (const auto& [name, options] :
       {std::pair{"quantized.glb", "--quantize"},
        std::pair{"meshopt.glb", "--compress meshopt --embed-textures"},
        std::pair{"embedded.gltf", "--embed-textures"}, std::pair{"referenced.gltf", ""}})
    REQUIRE(wrote_outputs(
        run_tool("morph " + pair + " --frames 5 -o " + (p.folder / name).string() + " " + options)));
  std::vector<std::filesystem::path> files;
  for (const char* name : {"plain.glb", "quantized.glb", "meshopt.glb", "embedded.gltf", "referenced.gltf"})
    files.push_back(p.folder / name);
  const ToolRun validated = validate_gltf(files);
  INFO(validated.out << validated.err);
  CHECK(validated.exit_code == 0);

  // Assimp reads the plain file's UV sets back on every corner.
  const io::ImportedMesh again = io::read_mesh(p.folder / "plain.glb");
  CHECK(again.attributes.has_uv(0));
  CHECK(again.attributes.has_uv(1));
  CHECK(again.attributes.has_color());

  // Keyframe OBJs: the ends closed with the inputs' genus, with `vt` and the MTL of their side.
  for (const auto& [k, genus] : {std::pair{0, 2}, std::pair{4, 1}}) {
    const auto obj = p.folder / "frames" / ("frame_000" + std::to_string(k) + ".obj");
    const io::ImportedMesh frame = io::read_mesh(obj);
    const TopologyReport t = validate_mesh(frame.mesh);
    CHECK(t.closed());
    REQUIRE(t.genus.has_value());
    CHECK(*t.genus == genus);
    CHECK(frame.attributes.has_uv(0));
    REQUIRE(frame.attributes.has_material);
    CHECK(frame.attributes.material.texture_path == (p.folder / (k == 0 ? "src.png" : "dst.png")).string());
  }
  CHECK(std::filesystem::file_size(p.folder / "sheet.png") > 1000);
}

TEST_CASE("three.js draws SRC's texture at the start and DST's (its variant) at the end",
          "[textured_morph]") {
  if (!has_clients())
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const TexturedPair p = textured_pair("textured-morph-threejs");
  const auto glb = p.folder / "morph.glb";
  REQUIRE(wrote_outputs(run_tool("morph " + p.src.string() + " " + p.dst.string() +
                                 " --frames 5 --embed-textures -o " + glb.string())));
  const ToolRun render = run_client("render_gltf.js", "--out " + (p.folder / "shots").string() +
                                                          " --size 160 --box -1,-0.6,-0.3,1,0.6,0.3 " +
                                                          glb.string() + ":0,end,end@target");
  INFO(render.out << render.err);
  REQUIRE(render.exit_code == 0);
  const nlohmann::json frames = nlohmann::json::parse(render.out);
  REQUIRE(frames.size() == 3);
  const auto a = mean_colour(frames[0]["png"].get<std::string>()),
             b = mean_colour(frames[1]["png"].get<std::string>()),
             c = mean_colour(frames[2]["png"].get<std::string>());
  INFO("mean colour at the start " << a[0] << " " << a[1] << " " << a[2] << ", at the end (default material) "
                                   << b[0] << " " << b[1] << " " << b[2] << ", at the end (target variant) "
                                   << c[0] << " " << c[1] << " " << c[2]);
  // The generated checker textures (textured_obj.h): the view along -z sees each asset's +z atlas
  // slot, red in genus 2's palette (SRC) and cyan in genus 1's (DST, whose vertex colours multiply
  // it). At the start SRC's texture; at the end the default material is still SRC's (three.js does
  // not switch variants itself), the "target" variant DST's texture on TEXCOORD_1.
  CHECK(a[0] > 1.5 * a[1]);
  CHECK(a[0] > 1.5 * a[2]);
  CHECK(b[0] > 1.5 * b[1]);
  CHECK(b[0] > 1.5 * b[2]);
  CHECK(c[1] > 1.5 * c[0]);
  CHECK(c[2] > 1.5 * c[0]);
}

TEST_CASE("a textured morph has the same bytes on 1 and 2 threads, plain and compressed",
          "[textured_morph]") {
  const TexturedPair p = textured_pair("textured-morph-threads");
  for (const char* options : {"", "--compress meshopt --embed-textures"}) {
    std::string bytes[2];
    for (int threads = 1; threads <= 2; ++threads) {
      const auto out = p.folder / ("t" + std::to_string(threads) + ".glb");
      REQUIRE(
          wrote_outputs(run_tool("morph " + p.src.string() + " " + p.dst.string() + " --frames 5 --threads " +
                                 std::to_string(threads) + " -o " + out.string() + " " + options)));
      bytes[threads - 1] = read_text(out);
    }
    INFO(options);
    CHECK(bytes[0] == bytes[1]);
  }
}
