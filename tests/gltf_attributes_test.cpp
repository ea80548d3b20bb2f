// Both inputs' attributes in the morph glTF (io/gltf_morph_animation_writer.h) and in the keyframe
// OBJs (io/keyframe_obj_writer.h): TEXCOORD_0 / TEXCOORD_1, COLOR_0 and its morph target, the two
// materials as KHR_materials_variants, textures embedded or referenced. Checked with the real
// clients: the Khronos validator on every variant, Assimp 5.2.5 re-importing the plain file,
// three.js rendering it in headless Chromium; read back by genusmap's own reader; the bytes do not
// depend on the thread count.
#include <catch2/catch.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <set>
#include <sstream>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <tbb/global_control.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include "errors.h"
#include "gltf_morph_animation_reader.h"
#include "gltf_morph_animation_writer.h"
#include "keyframe_obj_writer.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "test_helpers.h"

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// A w x h RGB PNG: `colour(x, y)` per pixel.
template <typename Colour>
std::vector<std::uint8_t> png(int w, int h, Colour colour) {
  std::vector<std::uint8_t> pixels(std::size_t(3 * w * h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::array<std::uint8_t, 3> c = colour(x, y);
      std::copy(c.begin(), c.end(), pixels.begin() + 3 * (y * w + x));
    }
  std::vector<std::uint8_t> out;
  stbi_write_png_to_func(
      [](void* context, void* data, int size) {
        auto* bytes = static_cast<std::vector<std::uint8_t>*>(context);
        bytes->insert(bytes->end(), static_cast<std::uint8_t*>(data),
                      static_cast<std::uint8_t*>(data) + size);
      },
      &out, w, h, 3, pixels.data(), 3 * w);
  return out;
}

/// The source's texture: a black and white checker of 8-pixel squares; the target's: stripes.
std::vector<std::uint8_t> checker_png() {
  return png(64, 64, [](int x, int y) -> std::array<std::uint8_t, 3> {
    const std::uint8_t c = ((x / 8 + y / 8) % 2) ? 255 : 0;
    return {c, c, c};
  });
}
std::vector<std::uint8_t> stripes_png() {
  return png(32, 32, [](int x, int) -> std::array<std::uint8_t, 3> {
    return x % 8 < 4 ? std::array<std::uint8_t, 3>{255, 255, 255}
                     : std::array<std::uint8_t, 3>{128, 128, 128};
  });
}

// The morph: the unit cube (at weight 0) to a sheared, stretched box (at weight 1), an affine map,
// so that faces meeting at an edge keep meeting at every weight.
Eigen::Vector3d morphed(const Eigen::Vector3d& p) { return {1.5 * p.x(), p.y(), p.z() + 0.3 * p.x()}; }

/// One face of the cube as a 2 x 2 grid of its own 9 vertices (so every cube edge is a UV seam):
/// origin o, axes a and b (a x b the outward normal), atlas cell (col, row) of a 3 x 2 atlas.
/// `flip`: the other diagonal in every quad (a different surface of the same outline).
void add_face(io::MorphPart& part, Eigen::Vector3d o, Eigen::Vector3d a, Eigen::Vector3d b, int col, int row,
              bool flip = false) {
  const Index first = Index(part.base.size() / 3);
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 2; ++i) {
      const double s = i / 2.0, t = j / 2.0;
      const Eigen::Vector3d p = o + s * a + t * b, q = morphed(p);
      part.base.insert(part.base.end(), {p.x(), p.y(), p.z()});
      part.target.insert(part.target.end(), {q.x(), q.y(), q.z()});
      part.uv_source.insert(part.uv_source.end(), {(col + s) / 3.0, (row + t) / 2.0});
      // The target's UVs reach past [0, 1] (a repeated texture): stored as float when quantized.
      part.uv_target.insert(part.uv_target.end(), {2 * s - 0.5, t});
      part.color_base.insert(part.color_base.end(), {1.0, 0.25, 0.25, 1.0});
      part.color_target.insert(part.color_target.end(), {0.25, 0.25, 1.0, 1.0});
    }
  auto id = [&](int i, int j) { return first + Index(3 * j + i); };
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      if (!flip)
        part.triangles.insert(part.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j),
                                                     id(i + 1, j + 1), id(i, j + 1)});
      else
        part.triangles.insert(part.triangles.end(), {id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j),
                                                     id(i + 1, j + 1), id(i, j + 1)});
    }
}

struct Fixture {
  std::filesystem::path folder, source_texture;
  std::vector<std::uint8_t> source_png, target_png;
  io::MorphAnimation animation;
};

/// The cube morph over 4 keyframes: five faces fixed, the top face a part of its own shown at
/// keyframes 0..1 and, triangulated the other way, at 2..3. The source's material has a texture
/// file (in a folder whose name needs percent-encoding), the target's its PNG bytes only.
Fixture cube_fixture(const std::string& name) {
  Fixture f;
  f.folder = scratch_folder(name);
  f.source_png = checker_png();
  f.target_png = stripes_png();
  std::filesystem::create_directories(f.folder / "tex dir");
  f.source_texture = f.folder / "tex dir" / "source tex.png";
  write_text(f.source_texture, std::string(f.source_png.begin(), f.source_png.end()));

  io::MorphAnimation& a = f.animation;
  a.name = "cube";
  using V = Eigen::Vector3d;
  add_face(a.fixed, V(0, 0, 0), V(0, 1, 0), V(1, 0, 0), 0, 0);  // z = 0
  add_face(a.fixed, V(0, 0, 0), V(0, 0, 1), V(0, 1, 0), 1, 0);  // x = 0
  add_face(a.fixed, V(1, 0, 0), V(0, 1, 0), V(0, 0, 1), 2, 0);  // x = 1
  add_face(a.fixed, V(0, 0, 0), V(1, 0, 0), V(0, 0, 1), 0, 1);  // y = 0
  add_face(a.fixed, V(0, 1, 0), V(0, 0, 1), V(1, 0, 0), 1, 1);  // y = 1
  a.parts.resize(2);
  add_face(a.parts[0], V(0, 0, 1), V(1, 0, 0), V(0, 1, 0), 2, 1);  // z = 1
  add_face(a.parts[1], V(0, 0, 1), V(1, 0, 0), V(0, 1, 0), 2, 1, /*flip=*/true);
  a.parts[0].first = 0, a.parts[0].last = 1;
  a.parts[1].first = 2, a.parts[1].last = 3;
  a.times = {0, 0.5, 1, 1.5};
  a.weights = {0, 1 / 3.0, 2 / 3.0, 1};

  a.materials.has_source = a.materials.has_target = true;
  a.materials.source.name = "checker";
  a.materials.source.base_color = {1, 0.9, 0.8, 1};
  a.materials.source.texture_path = f.source_texture.string();
  a.materials.target.name = "stripes";
  a.materials.target.base_color = {0.8, 0.9, 1, 1};
  a.materials.target.texture_bytes = f.target_png;
  a.materials.target.texture_mime = "image/png";
  return f;
}

/// The JSON of a GLB (chunk 0) or of a .gltf.
nlohmann::json gltf_json(const std::filesystem::path& path) {
  const std::string bytes = read_text(path);
  if (bytes.rfind("glTF", 0) != 0) return nlohmann::json::parse(bytes);
  std::uint32_t length = 0;
  std::memcpy(&length, bytes.data() + 12, 4);
  return nlohmann::json::parse(bytes.substr(20, length));
}

struct Variant {
  std::string name;
  io::GltfCompression compression;
};
const std::vector<Variant>& variants() {
  static const std::vector<Variant> list = {
      {"plain", {}}, {"quantized", {true, false}}, {"meshopt", {true, true}}};
  return list;
}

double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

/// Mean RGB of the pixels of a PNG that are not (near) white, and how many of them are dark.
struct PictureStats {
  std::array<double, 3> mean{0, 0, 0};
  std::size_t pixels = 0, dark = 0;
};
PictureStats picture_stats(const std::filesystem::path& file) {
  const std::string bytes = read_text(file);
  int w = 0, h = 0, n = 0;
  stbi_uc* data =
      stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()), &w, &h, &n, 3);
  REQUIRE(data != nullptr);
  PictureStats s;
  for (int i = 0; i < w * h; ++i) {
    const stbi_uc* p = data + 3 * i;
    if (p[0] > 245 && p[1] > 245 && p[2] > 245) continue;
    ++s.pixels;
    for (int k = 0; k < 3; ++k) s.mean[std::size_t(k)] += p[k];
    s.dark += p[0] < 40 && p[1] < 40 && p[2] < 40;
  }
  stbi_image_free(data);
  for (double& m : s.mean) m /= double(std::max<std::size_t>(s.pixels, 1));
  return s;
}

}  // namespace

TEST_CASE("a morph with both inputs' attributes is valid glTF in every variant", "[gltf_attributes]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "gltf-validator"))
    FAIL("the glTF-Validator is not installed: run scripts/clients.sh (scripts/test.sh does)");
  Fixture f = cube_fixture("gltf-attributes");
  std::vector<std::filesystem::path> files;
  for (const bool embed : {false, true})
    for (const Variant& v : variants())
      for (const std::string ext : {".glb", ".gltf"}) {
        f.animation.materials.embed_textures = embed;
        files.push_back(f.folder / (v.name + (embed ? "-embedded" : "-referenced") + ext));
        const io::GltfMorphFigures figures =
            io::write_morph_animation_gltf(f.animation, files.back(), v.compression);
        CHECK(figures.bytes == std::filesystem::file_size(files.back()));
        if (v.compression.quantize) CHECK(figures.max_position_error <= 1e-4);
      }
  const ToolRun run = validate_gltf(files);
  INFO(run.out);
  CHECK(run.exit_code == 0);
  for (const auto& file : files)
    CHECK_THAT(run.out, Catch::Contains(file.string() + ": 0 errors, 0 warnings"));

  SECTION("the plain layout: float UVs and colours, a COLOR_0 morph target, two variants") {
    const nlohmann::json j = gltf_json(f.folder / "plain-referenced.glb");
    CHECK(j["extensionsUsed"] == nlohmann::json::array({"KHR_materials_variants"}));
    CHECK_FALSE(j.contains("extensionsRequired"));
    CHECK(j["extensions"]["KHR_materials_variants"]["variants"] ==
          nlohmann::json::parse(R"([{"name":"source"},{"name":"target"}])"));
    REQUIRE(j["materials"].size() == 2);
    CHECK(j["materials"][0]["name"] == "checker");
    CHECK(j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"].value("texCoord", 0) == 0);
    CHECK(j["materials"][0]["pbrMetallicRoughness"]["metallicFactor"] == 0);
    CHECK(j["materials"][1]["name"] == "stripes");
    CHECK(j["materials"][1]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] == 1);
    REQUIRE(j["images"].size() == 2);
    // Referenced: relative to the output's folder, percent-encoded; the bytes-only one embedded.
    CHECK(j["images"][0]["uri"] == "tex%20dir/source%20tex.png");
    CHECK(j["images"][1]["mimeType"] == "image/png");
    CHECK(j["images"][1].contains("bufferView"));
    CHECK(j["samplers"] ==
          nlohmann::json::parse(R"([{"magFilter":9729,"minFilter":9987,"wrapS":10497,"wrapT":10497}])"));
    for (const auto& mesh : j["meshes"])
      for (const auto& p : mesh["primitives"]) {
        CHECK(p["material"] == 0);
        CHECK(p["extensions"]["KHR_materials_variants"]["mappings"] ==
              nlohmann::json::parse(R"([{"material":0,"variants":[0]},{"material":1,"variants":[1]}])"));
        for (const char* a : {"TEXCOORD_0", "TEXCOORD_1", "COLOR_0"})
          CHECK(j["accessors"][p["attributes"][a].get<std::size_t>()]["componentType"] == 5126);
        CHECK(j["accessors"][p["targets"][0]["COLOR_0"].get<std::size_t>()]["type"] == "VEC4");
      }
    const nlohmann::json e = gltf_json(f.folder / "plain-embedded.glb");
    CHECK(e["images"][0]["mimeType"] == "image/png");
    CHECK_FALSE(e["images"][0].contains("uri"));
  }

  SECTION("the compact layouts: 16-bit UVs in [0, 1], 8-bit colours, 16-bit signed colour deltas") {
    for (const char* name : {"quantized-embedded.glb", "meshopt-embedded.glb"}) {
      INFO(name);
      const nlohmann::json j = gltf_json(f.folder / name);
      for (const auto& mesh : j["meshes"])
        for (const auto& p : mesh["primitives"]) {
          auto accessor = [&](const nlohmann::json& index) {
            return j["accessors"][index.get<std::size_t>()];
          };
          CHECK(accessor(p["attributes"]["TEXCOORD_0"])["componentType"] == 5123);
          CHECK(accessor(p["attributes"]["TEXCOORD_0"])["normalized"] == true);
          CHECK(accessor(p["attributes"]["TEXCOORD_1"])["componentType"] == 5126);  // past [0, 1]
          CHECK(accessor(p["attributes"]["COLOR_0"])["componentType"] == 5121);
          CHECK(accessor(p["targets"][0]["COLOR_0"])["componentType"] == 5122);
          CHECK(accessor(p["targets"][0]["COLOR_0"])["normalized"] == true);
        }
      const auto& required = j["extensionsRequired"];
      CHECK(std::find(required.begin(), required.end(), "KHR_materials_variants") == required.end());
    }
  }

  SECTION("the same bytes on 1, 2 and 8 threads") {
    f.animation.materials.embed_textures = true;
    for (const Variant& v : variants()) {
      std::set<std::string> bytes;
      for (const int threads : {1, 2, 8}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::size_t(threads));
        const auto file = f.folder / ("threads-" + std::to_string(threads) + ".glb");
        io::write_morph_animation_gltf(f.animation, file, v.compression);
        bytes.insert(read_text(file));
      }
      INFO(v.name);
      CHECK(bytes.size() == 1);
    }
  }
}

TEST_CASE("the morph reader reads the attributes and materials back", "[gltf_attributes]") {
  Fixture f = cube_fixture("gltf-attributes-read");
  for (const bool embed : {false, true})
    for (const std::string ext : {".glb", ".gltf"}) {
      INFO((embed ? "embedded " : "referenced ") << ext);
      f.animation.materials.embed_textures = embed;
      const auto file = f.folder / ("morph" + ext);
      io::write_morph_animation_gltf(f.animation, file);
      const std::optional<io::MorphAnimation> read = io::read_morph_animation_gltf(file);
      REQUIRE(read);
      REQUIRE(read->parts.size() == 2);
      std::vector<std::pair<const io::MorphPart*, const io::MorphPart*>> pairs = {
          {&f.animation.fixed, &read->fixed}};
      for (std::size_t i = 0; i < 2; ++i) pairs.emplace_back(&f.animation.parts[i], &read->parts[i]);
      for (const auto& [written, back] : pairs) {
        // Float precision: values below 2 are stored within 2^-23 of them.
        CHECK(largest_difference(written->uv_source, back->uv_source) < 2e-7);
        CHECK(largest_difference(written->uv_target, back->uv_target) < 2e-7);
        CHECK(largest_difference(written->color_base, back->color_base) < 2e-7);
        CHECK(largest_difference(written->color_target, back->color_target) < 2e-7);
      }
      const io::MorphMaterials& m = read->materials;
      REQUIRE(m.has_source);
      REQUIRE(m.has_target);
      CHECK(m.source.name == "checker");
      CHECK(m.target.name == "stripes");
      CHECK(m.source.base_color[2] == Approx(0.8));
      CHECK(m.target.texture_uv_set == 1);
      CHECK(m.target.texture_bytes == f.target_png);
      CHECK(m.embed_textures);  // the target's texture is in the file either way
      if (embed) {
        CHECK(m.source.texture_bytes == f.source_png);
        CHECK(m.source.texture_mime == "image/png");
      } else {
        CHECK(std::filesystem::equivalent(m.source.texture_path, f.source_texture));
      }
    }
}

TEST_CASE("a morph's attributes or textures that cannot be written are refused, nothing written",
          "[gltf_attributes]") {
  Fixture f = cube_fixture("gltf-attributes-refused");
  const auto out = f.folder / "out" / "morph.glb";
  std::filesystem::create_directories(out.parent_path());
  auto refused = [&](const io::MorphAnimation& animation, const std::string& words,
                     const io::GltfCompression& compression = {}) {
    INFO(words);
    REQUIRE_THROWS_AS(io::write_morph_animation_gltf(animation, out, compression), IoError);
    REQUIRE_THROWS_WITH(io::write_morph_animation_gltf(animation, out, compression), Catch::Contains(words));
    CHECK(std::filesystem::is_empty(out.parent_path()));
  };
  io::MorphAnimation a = f.animation;
  a.materials.source.texture_path = (f.folder / "missing.png").string();
  for (const bool embed : {false, true}) {
    a.materials.embed_textures = embed;
    refused(a, "missing.png not found");
    refused(a, "missing.png not found", {true, true});
  }
  a = f.animation;
  write_text(f.folder / "not-an-image.png", "GIF89a");
  a.materials.source.texture_path = (f.folder / "not-an-image.png").string();
  refused(a, "neither PNG nor JPEG");
  a = f.animation;
  a.parts[1].uv_target.clear();
  refused(a, "UVs or colours present where other parts have none");
  a = f.animation;
  a.fixed.color_base.pop_back();
  refused(a, "colours are not 4 per vertex");
  a = f.animation;
  a.fixed.uv_source[3] = std::numeric_limits<double>::quiet_NaN();
  refused(a, "NaN or infinite UVs or colours");
}

TEST_CASE("a morph with one input's material writes just that one", "[gltf_attributes]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "gltf-validator"))
    FAIL("the glTF-Validator is not installed: run scripts/clients.sh (scripts/test.sh does)");
  Fixture f = cube_fixture("gltf-attributes-one");
  io::MorphAnimation source_only = f.animation, target_only = f.animation, none = f.animation;
  source_only.materials.has_target = false;
  target_only.materials.has_source = false;
  none.materials = {};
  const auto s = f.folder / "source.glb", t = f.folder / "target.glb", n = f.folder / "none.glb";
  io::write_morph_animation_gltf(source_only, s);
  io::write_morph_animation_gltf(target_only, t);
  io::write_morph_animation_gltf(none, n);
  const ToolRun run = validate_gltf({s, t, n});
  INFO(run.out);
  CHECK(run.exit_code == 0);
  const nlohmann::json js = gltf_json(s), jt = gltf_json(t), jn = gltf_json(n);
  CHECK(js["materials"].size() == 1);
  CHECK(js["materials"][0]["name"] == "checker");
  CHECK_FALSE(js.contains("extensionsUsed"));
  CHECK(jt["materials"].size() == 1);
  CHECK(jt["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] == 1);
  CHECK_FALSE(jn.contains("materials"));
  CHECK_FALSE(jn.contains("images"));
  // Read back, the target-only material is the target's again.
  const auto read = io::read_morph_animation_gltf(t);
  REQUIRE(read);
  CHECK_FALSE(read->materials.has_source);
  CHECK(read->materials.has_target);
}

TEST_CASE("a keyframe OBJ has the keyframe's surface welded, its side's UVs and material",
          "[gltf_attributes]") {
  Fixture f = cube_fixture("keyframe-obj");
  const auto folder = f.folder / "frames";
  std::filesystem::create_directories(folder);
  for (const std::size_t k : {std::size_t(0), std::size_t(3)}) {
    INFO("keyframe " << k);
    const auto obj = folder / ("frame_" + std::to_string(k) + ".obj");
    io::write_keyframe_obj(f.animation, k, obj);
    const std::string text = read_text(obj);
    std::istringstream lines(text);
    std::string line;
    std::size_t v = 0, vt = 0, faces = 0;
    std::vector<std::string> usemtl, mtllib;
    std::vector<double> first_vt;
    while (std::getline(lines, line)) {
      std::istringstream words(line);
      std::string word;
      words >> word;
      if (word == "v") {
        std::vector<double> x{std::istream_iterator<double>(words), std::istream_iterator<double>()};
        CHECK(x.size() == 6);  // x y z r g b
        ++v;
      } else if (word == "vt") {
        if (vt++ == 0) first_vt = {std::istream_iterator<double>(words), std::istream_iterator<double>()};
      } else if (word == "f") {
        ++faces;
        CHECK(line.find('/') != std::string::npos);
      } else if (word == "usemtl") {
        usemtl.push_back(line.substr(7));
      } else if (word == "mtllib") {
        mtllib.push_back(line.substr(7));
      }
    }
    // The cube of 6 faces of 2 x 2 quads: 26 distinct positions, 48 triangles; one vt per part
    // vertex (6 faces of 9), the seams split there.
    CHECK(v == 26);
    CHECK(faces == 48);
    CHECK(vt == 54);
    REQUIRE(mtllib == std::vector<std::string>{"frame_" + std::to_string(k) + ".mtl"});
    CHECK(usemtl == std::vector<std::string>{k == 0 ? "source" : "target"});
    // OBJ's v runs upwards: 1 - the glTF v.
    const std::vector<double>& uv = k == 0 ? f.animation.fixed.uv_source : f.animation.fixed.uv_target;
    REQUIRE(first_vt.size() == 2);
    CHECK(first_vt[0] == uv[0]);
    CHECK(first_vt[1] == 1 - uv[1]);

    const std::string mtl = read_text(folder / mtllib[0]);
    CHECK_THAT(mtl, Catch::Contains("newmtl source") && Catch::Contains("newmtl target"));
    CHECK_THAT(mtl, Catch::Contains("map_Kd ../tex dir/source tex.png"));
    const auto embedded = folder / ("frame_" + std::to_string(k) + "_target.png");
    CHECK_THAT(mtl, Catch::Contains("map_Kd " + embedded.filename().string()));
    CHECK(read_text(embedded) == std::string(f.target_png.begin(), f.target_png.end()));

    // Assimp (genusmap's own import) reads it as the closed genus-0 box at the keyframe's weight.
    const io::ImportedMesh read = io::read_mesh(obj);
    const TopologyReport report = validate_mesh(read.mesh);
    CHECK(report.closed());
    CHECK(report.genus == std::optional<int>(0));
    CHECK(read.mesh.num_vertices() == 26);
    CHECK(report.bbox_max[0] == Approx(1 + 0.5 * f.animation.weights[k]));
  }
}

TEST_CASE("Assimp re-imports the morph's UV sets and colours", "[gltf_attributes]") {
  Fixture f = cube_fixture("gltf-attributes-assimp");
  f.animation.materials.embed_textures = true;
  const auto file = f.folder / "plain.glb";
  io::write_morph_animation_gltf(f.animation, file);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(file.string(), 0);
  INFO(importer.GetErrorString());
  REQUIRE(scene != nullptr);
  REQUIRE(scene->mNumMeshes == 3);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    INFO("mesh " << mesh->mName.C_Str());
    REQUIRE(mesh->HasTextureCoords(0));
    REQUIRE(mesh->HasTextureCoords(1));
    REQUIRE(mesh->HasVertexColors(0));
    const io::MorphPart& part = m == 0 ? f.animation.fixed : f.animation.parts[m - 1];
    REQUIRE(mesh->mNumVertices == part.base.size() / 3);
    double uv0 = 0, uv1 = 0, color = 0;
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      // Assimp flips v to OpenGL's convention (aiProcess_FlipUVs undoes it).
      uv0 = std::max({uv0, std::abs(mesh->mTextureCoords[0][v].x - part.uv_source[2 * v]),
                      std::abs(1 - mesh->mTextureCoords[0][v].y - part.uv_source[2 * v + 1])});
      uv1 = std::max({uv1, std::abs(mesh->mTextureCoords[1][v].x - part.uv_target[2 * v]),
                      std::abs(1 - mesh->mTextureCoords[1][v].y - part.uv_target[2 * v + 1])});
      color = std::max({color, std::abs(mesh->mColors[0][v].r - part.color_base[4 * v]),
                        std::abs(mesh->mColors[0][v].b - part.color_base[4 * v + 2])});
    }
    CHECK(uv0 < 1e-6);
    CHECK(uv1 < 1e-6);
    CHECK(color < 1e-6);
  }
  // The mesh's material is the source's, with its embedded texture.
  REQUIRE(scene->mNumMaterials >= 1);
  const aiMaterial* material = scene->mMaterials[scene->mMeshes[0]->mMaterialIndex];
  CHECK(std::string(material->GetName().C_Str()) == "checker");
  aiString texture;
  CHECK(material->GetTexture(aiTextureType_DIFFUSE, 0, &texture) == AI_SUCCESS);
  CHECK(scene->mNumTextures >= 1);
}

TEST_CASE("three.js renders the morph's texture and plays its COLOR_0 morph target", "[gltf_attributes]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "three"))
    FAIL("three.js is not installed: run scripts/clients.sh (scripts/test.sh does)");
  Fixture f = cube_fixture("gltf-attributes-three");
  f.animation.materials.embed_textures = true;
  io::MorphAnimation untextured = f.animation;
  untextured.materials = {};
  std::string arguments =
      "--out " + (f.folder / "shots").string() + " --size 128 --view -1,-0.8,-1.2 --box 0,0,0,1.5,1,1.5";
  for (const Variant& v : variants()) {
    const auto file = f.folder / (v.name + ".glb");
    io::write_morph_animation_gltf(f.animation, file, v.compression);
    arguments += " " + file.string() + ":0,end";
  }
  const auto untextured_file = f.folder / "untextured.glb";
  io::write_morph_animation_gltf(untextured, untextured_file);
  arguments += " " + untextured_file.string() + ":0";
  const ToolRun run = run_client("render_gltf.js", arguments);
  INFO(run.out << run.err);
  REQUIRE(run.exit_code == 0);
  const nlohmann::json frames = nlohmann::json::parse(run.out);
  REQUIRE(frames.size() == 7);
  const PictureStats plain_start = picture_stats(frames[6]["png"].get<std::string>());
  INFO("untextured at 0: " << plain_start.pixels << " pixels, " << plain_start.dark << " dark");
  CHECK(plain_start.dark < plain_start.pixels / 100);
  for (std::size_t v = 0; v < 3; ++v) {
    const PictureStats start = picture_stats(frames[2 * v]["png"].get<std::string>()),
                       end = picture_stats(frames[2 * v + 1]["png"].get<std::string>());
    INFO(variants()[v].name);
    INFO("textured at 0: " << start.pixels << " pixels, " << start.dark << " dark, mean " << start.mean[0]
                           << " " << start.mean[1] << " " << start.mean[2]);
    INFO("textured at end: " << end.pixels << " pixels, " << end.dark << " dark, mean " << end.mean[0] << " "
                             << end.mean[1] << " " << end.mean[2]);
    CHECK(start.pixels > 1000);
    // The checker's black squares show on the textured cube only (three.js draws material 0, the
    // source's, throughout: it does not read KHR_materials_variants).
    CHECK(start.dark > start.pixels / 10);
    CHECK(end.dark > end.pixels / 10);
    // COLOR_0 is red-ish at weight 0, blue-ish at weight 1 (the morph target): three.js plays it.
    CHECK(start.mean[0] > 1.5 * start.mean[2]);
    CHECK(end.mean[2] > 1.5 * end.mean[0]);
  }
}

TEST_CASE("spot's UVs and a generated texture through every variant, the keyframe OBJ closed",
          "[gltf_attributes][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "gltf-validator"))
    FAIL("the glTF-Validator is not installed: run scripts/clients.sh (scripts/test.sh does)");
  // spot.obj read as a client reads it: one vertex per (position, UV) pair, its UV seams split.
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((shared_meshes() / "spot.obj").string(),
                                           aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  REQUIRE(scene != nullptr);
  REQUIRE(scene->mNumMeshes == 1);
  const aiMesh* mesh = scene->mMeshes[0];
  REQUIRE(mesh->HasTextureCoords(0));
  io::MorphAnimation a;
  io::MorphPart& part = a.fixed;
  for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
    const aiVector3D p = mesh->mVertices[v], t = mesh->mTextureCoords[0][v];
    part.base.insert(part.base.end(), {p.x, p.y, p.z});
    // A stretched, lifted spot at weight 1.
    part.target.insert(part.target.end(), {1.3 * p.x, p.y + 0.2 * p.x * p.x, 0.8 * p.z});
    part.uv_source.insert(part.uv_source.end(), {t.x, 1.0 - t.y});  // glTF's v runs downwards
    part.uv_target.insert(part.uv_target.end(), {0.5 * t.x + 0.25, 0.75 - 0.5 * t.y});
    part.color_base.insert(part.color_base.end(),
                           {0.5 + 0.5 * std::clamp(double(p.x), -1.0, 1.0), 0.6, 0.4, 1.0});
    part.color_target.insert(part.color_target.end(),
                             {0.3, 0.5, 0.5 + 0.5 * std::clamp(double(p.y), -1.0, 1.0), 1.0});
  }
  for (unsigned f = 0; f < mesh->mNumFaces; ++f)
    for (unsigned c = 0; c < 3; ++c) part.triangles.push_back(Index(mesh->mFaces[f].mIndices[c]));
  a.times = {0, 1, 2};
  a.weights = {0, 0.5, 1};
  const auto folder = scratch_folder("gltf-attributes-spot");
  const std::vector<std::uint8_t> texture = checker_png();
  a.materials.has_source = a.materials.has_target = true;
  a.materials.source.texture_bytes = a.materials.target.texture_bytes = texture;
  a.materials.embed_textures = true;

  std::vector<std::filesystem::path> files;
  std::vector<io::GltfMorphFigures> figures;
  for (const Variant& v : variants()) {
    files.push_back(folder / (v.name + ".glb"));
    figures.push_back(io::write_morph_animation_gltf(a, files.back(), v.compression));
  }
  const ToolRun run = validate_gltf(files);
  INFO(run.out);
  CHECK(run.exit_code == 0);
  for (const auto& file : files)
    CHECK_THAT(run.out, Catch::Contains(file.string() + ": 0 errors, 0 warnings"));
  INFO("spot, " << mesh->mNumVertices << " vertices with UV seams split: plain " << figures[0].bytes
                << " bytes, quantized " << figures[1].bytes << " (error " << figures[1].max_position_error
                << "), meshopt " << figures[2].bytes << " (error " << figures[2].max_position_error << ")");
  CHECK(mesh->mNumVertices > 2930);  // more than spot's positions: the seams are split
  CHECK(figures[1].max_position_error <= 1e-4);
  CHECK(figures[2].max_position_error <= 1e-4);
  CHECK(figures[1].bytes < figures[0].bytes);
  CHECK(figures[2].bytes < figures[1].bytes);

  // The keyframes welded by position: spot's closed genus-0 surface again, at either end.
  for (const std::size_t k : {std::size_t(0), std::size_t(2)}) {
    const auto obj = folder / ("spot_" + std::to_string(k) + ".obj");
    io::write_keyframe_obj(a, k, obj);
    const TopologyReport report = validate_mesh(io::read_mesh(obj).mesh);
    CHECK(report.closed());
    CHECK(report.genus == std::optional<int>(0));
    CHECK(report.vertices == 2930);
  }
}
