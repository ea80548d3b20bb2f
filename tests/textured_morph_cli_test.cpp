// Textured assets through `genusmap morph` as a pipeline runs it: OBJ + MTL + texture files written
// by `genusmap generate --textured` (box-projected UVs with real seams, a checker texture whose hues
// differ per asset, vertex colours on the target), morphed into every glTF variant, keyframe OBJs
// and a contact sheet; read back by the Khronos validator, Assimp and three.js in headless Chromium.
#include <catch2/catch.hpp>

#include <array>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "gltf_loader.h"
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

/// The first mesh of a glTF file with one morph target, its vertices joined where both their
/// position and their morphed position (weight 1) are equal bit for bit.
Mesh welded_by_both_ends(const std::filesystem::path& file) {
  const tinygltf::Model model = io::load_gltf_model(file);
  REQUIRE(model.meshes.size() == 1);
  const tinygltf::Primitive& primitive = model.meshes[0].primitives.at(0);
  const std::vector<double> base = io::read_gltf_accessor(model, primitive.attributes.at("POSITION"), file);
  const std::vector<double> delta =
      io::read_gltf_accessor(model, primitive.targets.at(0).at("POSITION"), file);
  const std::vector<double> indices = io::read_gltf_accessor(model, primitive.indices, file);
  std::map<std::array<float, 6>, Index> index;
  std::vector<Index> vertex_of(base.size() / 3);
  std::vector<double> positions;
  for (std::size_t v = 0; v < base.size() / 3; ++v) {
    std::array<float, 6> key{};
    for (std::size_t k = 0; k < 3; ++k) {
      key[k] = float(base[3 * v + k]);
      key[3 + k] = float(base[3 * v + k]) + float(delta[3 * v + k]);
    }
    const auto [at, added] = index.emplace(key, Index(positions.size() / 3));
    if (added)
      positions.insert(positions.end(), base.begin() + std::ptrdiff_t(3 * v),
                       base.begin() + std::ptrdiff_t(3 * v + 3));
    vertex_of[v] = at->second;
  }
  std::vector<Index> triangles;
  for (const double i : indices) triangles.push_back(vertex_of[std::size_t(i)]);
  return Mesh(positions, triangles);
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

TEST_CASE("map's metamesh carries both inputs' UVs, colours and materials, watertight and valid",
          "[textured_morph]") {
  if (!has_clients())
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const TexturedPair p = textured_pair("textured-map");
  const std::string pair = p.src.string() + " " + p.dst.string();
  const ToolRun map = run_tool("map " + pair + " --json -o " + (p.folder / "referenced.gltf").string());
  INFO(map.out << map.err);
  REQUIRE(map.exit_code == 0);
  const nlohmann::json r = nlohmann::json::parse(map.out);
  CHECK(r["attributes"]["source"]["uv_sets"] == 1);
  CHECK(r["attributes"]["target"]["vertex_colors"] == true);
  REQUIRE(wrote_outputs(
      run_tool("map " + pair + " --embed-textures -o " + (p.folder / "embedded.glb").string())));
  const ToolRun validated = validate_gltf({p.folder / "referenced.gltf", p.folder / "embedded.glb"});
  INFO(validated.out << validated.err);
  CHECK(validated.exit_code == 0);

  // The same shapes without attributes: the metamesh as map writes it without them (closed; its
  // cut tunnels are scaffolded, so coincident vertices at t = 0 are kept apart on purpose).
  const auto plain_src = p.folder / "plain-src.obj", plain_dst = p.folder / "plain-dst.obj";
  REQUIRE(run_tool("generate --genus 2 --faces 2000 -o " + plain_src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 1500 -o " + plain_dst.string()).exit_code == 0);
  REQUIRE(wrote_outputs(run_tool("map " + plain_src.string() + " " + plain_dst.string() + " -o " +
                                 (p.folder / "plain.glb").string())));
  const TopologyReport plain = validate_mesh(welded_by_both_ends(p.folder / "plain.glb"));
  REQUIRE(plain.closed());
  REQUIRE(plain.genus.has_value());

  for (const char* name : {"referenced.gltf", "embedded.glb"}) {
    INFO(name);
    // Assimp reads both UV sets and the colours back.
    const io::ImportedMesh again = io::read_mesh(p.folder / name);
    CHECK(again.attributes.has_uv(0));
    CHECK(again.attributes.has_uv(1));
    CHECK(again.attributes.has_color());
    // Watertight: the copies of a vertex split at a seam have its positions at both ends bit for
    // bit, so joined by them the file is the metamesh's closed surface again.
    const TopologyReport t = validate_mesh(welded_by_both_ends(p.folder / name));
    CHECK(t.closed());
    REQUIRE(t.genus.has_value());
    CHECK(*t.genus == *plain.genus);
  }

  // three.js at weight 0 draws SRC's red checker; at weight 1 with the "target" variant DST's cyan one.
  const ToolRun render =
      run_client("render_gltf.js", "--out " + (p.folder / "shots").string() +
                                       " --size 160 --box -1,-0.6,-0.3,1,0.6,0.3 " +
                                       (p.folder / "embedded.glb").string() + ":weight=0,weight=1@target");
  INFO(render.out << render.err);
  REQUIRE(render.exit_code == 0);
  const nlohmann::json frames = nlohmann::json::parse(render.out);
  REQUIRE(frames.size() == 2);
  CHECK(frames[1]["influences"][0][0] == 1);
  const auto a = mean_colour(frames[0]["png"].get<std::string>()),
             c = mean_colour(frames[1]["png"].get<std::string>());
  INFO("mean colour at weight 0 " << a[0] << " " << a[1] << " " << a[2] << ", at weight 1 (target variant) "
                                  << c[0] << " " << c[1] << " " << c[2]);
  CHECK(a[0] > 1.5 * a[1]);
  CHECK(a[0] > 1.5 * a[2]);
  CHECK(c[1] > 1.5 * c[0]);
  CHECK(c[2] > 1.5 * c[0]);
}
