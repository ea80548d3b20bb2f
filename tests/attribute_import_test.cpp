// The import of UVs, vertex colours and materials (SurfaceAttributes): the shared spot.obj, and
// OBJ, PLY, GLB, DAE and FBX files written here with known values, read through the import helper
// and in this process; the geometry read exactly as without attributes; malformed helper packets
// refused in one line.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include "assimp_scene.h"
#include "errors.h"
#include "mesh_io.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// A 2 x 2 RGB PNG (red, green / blue, white), made for these tests.
const std::vector<std::uint8_t> kPng = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44,
    0x52, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x02, 0x08, 0x02, 0x00, 0x00, 0x00, 0xfd,
    0xd4, 0x9a, 0x73, 0x00, 0x00, 0x00, 0x12, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8,
    0xcf, 0xc0, 0xc0, 0x00, 0xc2, 0x0c, 0xff, 0x81, 0x00, 0x00, 0x1f, 0xee, 0x05, 0xfb, 0x0b,
    0xd9, 0x68, 0x8b, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

/// Runs the import in this process while alive (GENUSMAP_IMPORT_HELPER set empty), or through the
/// program `helper`; restores the variable afterwards.
class HelperSetting {
public:
  explicit HelperSetting(const std::string& helper) {
    if (const char* old = std::getenv("GENUSMAP_IMPORT_HELPER")) old_ = old;
    ::setenv("GENUSMAP_IMPORT_HELPER", helper.c_str(), 1);
  }
  ~HelperSetting() {
    if (old_)
      ::setenv("GENUSMAP_IMPORT_HELPER", old_->c_str(), 1);
    else
      ::unsetenv("GENUSMAP_IMPORT_HELPER");
  }

private:
  std::optional<std::string> old_;
};

void require_same_attributes(const SurfaceAttributes& a, const SurfaceAttributes& b) {
  REQUIRE(a.corner_positions == b.corner_positions);
  REQUIRE(a.uv[0] == b.uv[0]);
  REQUIRE(a.uv[1] == b.uv[1]);
  REQUIRE(a.color == b.color);
  REQUIRE(a.has_material == b.has_material);
  REQUIRE(a.materials_dropped == b.materials_dropped);
  REQUIRE(a.material.name == b.material.name);
  REQUIRE(a.material.base_color == b.material.base_color);
  REQUIRE(a.material.texture_path == b.material.texture_path);
  REQUIRE(a.material.texture_bytes == b.material.texture_bytes);
  REQUIRE(a.material.texture_mime == b.material.texture_mime);
  REQUIRE(a.material.texture_uv_set == b.material.texture_uv_set);
}

/// read_mesh through the helper process and in this process: both the same, returned once.
io::ImportedMesh read_both_ways(const std::filesystem::path& path) {
  INFO(path);
  io::ImportedMesh helped = io::read_mesh(path);
  io::ImportedMesh local = [&] {
    const HelperSetting in_process("");
    return io::read_mesh(path);
  }();
  REQUIRE(helped.mesh.num_vertices() == local.mesh.num_vertices());
  REQUIRE(std::ranges::equal(helped.mesh.triangles(), local.mesh.triangles()));
  for (Index v = 0; v < helped.mesh.num_vertices(); ++v)
    REQUIRE(helped.mesh.position(v) == local.mesh.position(v));
  REQUIRE(helped.welded_vertices == local.welded_vertices);
  require_same_attributes(helped.attributes, local.attributes);
  return helped;
}

/// Every corner's position is exactly its mesh vertex's, face by face in the mesh's order.
void require_corners_on_mesh(const io::ImportedMesh& in) {
  const SurfaceAttributes& a = in.attributes;
  REQUIRE(a.num_faces() == in.mesh.num_faces());
  for (Index f = 0; f < in.mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = in.mesh.position(in.mesh.vertex(3 * f + k));
      for (int c = 0; c < 3; ++c) REQUIRE(a.corner_positions[9 * f + 3 * k + c] == p[c]);
    }
}

/// Assimp's import of the file as genusmap made it before attributes were read: one ReadFile with
/// every step, materials removed; `keep_materials` imports them too (which regroups faces).
io::SceneArrays reference_scene(const std::filesystem::path& path, bool keep_materials = false) {
  Assimp::Importer importer;
  unsigned removed = aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS | aiComponent_TEXTURES |
                     aiComponent_LIGHTS | aiComponent_CAMERAS;
  if (!keep_materials) removed |= aiComponent_MATERIALS;
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, int(removed));
  const aiScene* scene =
      importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_RemoveComponent |
                                           aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
  REQUIRE(scene);
  io::SceneArrays out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const Index base = Index(out.positions.size() / 3);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v)
      out.positions.insert(out.positions.end(), {double(mesh->mVertices[v].x), double(mesh->mVertices[v].y),
                                                 double(mesh->mVertices[v].z)});
    for (unsigned f = 0; f < mesh->mNumFaces; ++f)
      if (mesh->mFaces[f].mNumIndices == 3)
        for (unsigned k = 0; k < 3; ++k) out.triangles.push_back(base + mesh->mFaces[f].mIndices[k]);
  }
  return out;
}

void require_geometry_as_before(const std::filesystem::path& path) {
  INFO(path);
  const io::SceneArrays now = io::import_scene(path), before = reference_scene(path);
  REQUIRE(now.positions.size() == before.positions.size());
  REQUIRE(std::memcmp(now.positions.data(), before.positions.data(), now.positions.size() * sizeof(double)) ==
          0);
  REQUIRE(now.triangles == before.triangles);
}

/// A tetrahedron, one (u, v) per face corner in the file, as an OBJ with `vt` lines.
struct ObjCorner {
  int v;
  double u, t;
};
const double kTetra[4][3] = {{1, 1, 1}, {-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}};
const int kTetraFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

std::string tetra_obj(const std::string& header, const std::vector<std::string>& before_face = {}) {
  std::string text = header;
  for (const auto& p : kTetra)
    text += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  // vt k+1 = (0.05 + 0.07 k, 0.9 - 0.06 k): every corner its own UV, so the tetrahedron is all seams.
  for (int k = 0; k < 12; ++k)
    text += "vt " + std::to_string(0.05 + 0.07 * k) + " " + std::to_string(0.9 - 0.06 * k) + "\n";
  for (int f = 0; f < 4; ++f) {
    if (f < int(before_face.size())) text += before_face[f];
    text += "f";
    for (int k = 0; k < 3; ++k)
      text += " " + std::to_string(kTetraFaces[f][k] + 1) + "/" + std::to_string(3 * f + k + 1);
    text += "\n";
  }
  return text;
}

void put_u32(std::string& out, std::uint32_t x) { out.append(reinterpret_cast<const char*>(&x), 4); }
template <class T>
void put_values(std::string& out, const std::vector<T>& values) {
  out.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

}  // namespace

TEST_CASE("spot.obj: the file's UVs on every corner, with seams, and no material",
          "[suite][io][attributes]") {
  const auto meshes = shared_meshes();
  if (meshes.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const io::ImportedMesh in = read_both_ways(meshes / "spot.obj");
  const SurfaceAttributes& a = in.attributes;
  REQUIRE(in.mesh.num_faces() == 5856);
  REQUIRE(a.has_uv(0));
  REQUIRE_FALSE(a.has_uv(1));
  REQUIRE_FALSE(a.has_color());
  // spot.obj names no MTL file: Assimp's default material only.
  REQUIRE_FALSE(a.has_material);
  REQUIRE(a.uv[0].size() == 6 * std::size_t(in.mesh.num_faces()));
  require_corners_on_mesh(in);
  // Value by value against the file: corner k of face f has the `vt` its `f` line names, v flipped.
  std::vector<std::array<double, 2>> vt;
  std::vector<int> corner_vt;
  {
    std::istringstream file(read_text(meshes / "spot.obj"));
    for (std::string line; std::getline(file, line);) {
      std::istringstream words(line);
      std::string kind;
      words >> kind;
      if (kind == "vt") {
        std::array<double, 2> t{};
        words >> t[0] >> t[1];
        vt.push_back(t);
      } else if (kind == "f") {
        for (std::string corner; words >> corner;)
          corner_vt.push_back(std::stoi(corner.substr(corner.find('/') + 1)) - 1);
      }
    }
  }
  REQUIRE(corner_vt.size() == 3 * std::size_t(in.mesh.num_faces()));
  // spot.obj's UVs lie in the unit square but for 4 of its 3225 vt lines (u down to -0.0522, v up
  // to 1.00065): every corner of ours is inside [0, 1] exactly when the file's is.
  for (std::size_t c = 0; c < corner_vt.size(); ++c) {
    const auto& t = vt[corner_vt[c]];
    REQUIRE(a.uv[0][2 * c] == Approx(t[0]).margin(1e-6));
    REQUIRE(a.uv[0][2 * c + 1] == Approx(1 - t[1]).margin(1e-6));
    const bool file_inside = t[0] >= 0 && t[0] <= 1 && t[1] >= 0 && t[1] <= 1;
    const bool inside =
        a.uv[0][2 * c] >= 0 && a.uv[0][2 * c] <= 1 && a.uv[0][2 * c + 1] >= 0 && a.uv[0][2 * c + 1] <= 1;
    REQUIRE(inside == file_inside);
  }
  // A seam: some vertex with corners of different UVs.
  std::map<Index, std::pair<double, double>> first;
  std::size_t seam_vertices = 0;
  std::map<Index, bool> on_seam;
  for (std::size_t c = 0; c < a.uv[0].size() / 2; ++c) {
    const Index v = in.mesh.vertex(Index(c));
    const std::pair<double, double> uv{a.uv[0][2 * c], a.uv[0][2 * c + 1]};
    const auto [it, fresh] = first.emplace(v, uv);
    if (!fresh && it->second != uv && !on_seam[v]) {
      on_seam[v] = true;
      ++seam_vertices;
    }
  }
  REQUIRE(first.size() == in.mesh.num_vertices());
  INFO(seam_vertices << " vertices on a UV seam");
  CHECK(seam_vertices > 0);
  require_geometry_as_before(meshes / "spot.obj");
}

TEST_CASE("an OBJ with vt and an MTL: UVs flipped to glTF's v, the material and its texture path",
          "[io][attributes]") {
  const auto dir = scratch_folder("attributes-obj");
  write_text(dir / "tetra.mtl", "newmtl painted\nKd 0.8 0.4 0.2\nd 0.5\nmap_Kd tex.png\n");
  std::ofstream(dir / "tex.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(kPng.data()), kPng.size());
  write_text(dir / "tetra.obj", tetra_obj("mtllib tetra.mtl\nusemtl painted\n"));
  const io::ImportedMesh in = read_both_ways(dir / "tetra.obj");
  const SurfaceAttributes& a = in.attributes;
  REQUIRE(in.mesh.num_faces() == 4);
  require_corners_on_mesh(in);
  REQUIRE(a.has_uv(0));
  REQUIRE_FALSE(a.has_uv(1));
  REQUIRE_FALSE(a.has_color());
  for (int f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k) {
      const int c = 3 * f + k;
      for (int x = 0; x < 3; ++x) CHECK(a.corner_positions[3 * c + x] == kTetra[kTetraFaces[f][k]][x]);
      CHECK(a.uv[0][2 * c] == Approx(0.05 + 0.07 * c).margin(1e-6));
      CHECK(a.uv[0][2 * c + 1] == Approx(1 - (0.9 - 0.06 * c)).margin(1e-6));
    }
  REQUIRE(a.has_material);
  CHECK(a.material.name == "painted");
  CHECK(a.material.base_color[0] == Approx(0.8).margin(1e-6));
  CHECK(a.material.base_color[1] == Approx(0.4).margin(1e-6));
  CHECK(a.material.base_color[2] == Approx(0.2).margin(1e-6));
  CHECK(a.material.base_color[3] == Approx(0.5).margin(1e-6));
  CHECK(a.material.texture_path == (std::filesystem::absolute(dir) / "tex.png").lexically_normal().string());
  CHECK(a.material.texture_bytes.empty());
  CHECK(a.material.texture_uv_set == 0);
  CHECK(a.materials_dropped == 0);
  require_geometry_as_before(dir / "tetra.obj");

  const ToolRun info = run_tool("info " + (dir / "tetra.obj").string() + " --json");
  REQUIRE(info.exit_code == 0);
  const auto j = nlohmann::json::parse(info.out);
  CHECK(j["uv_sets"] == 1);
  CHECK(j["vertex_colors"] == false);
  CHECK(j["material"]["name"] == "painted");
  CHECK(j["material"]["texture"] == a.material.texture_path);
  CHECK(j["material"]["texture_exists"] == true);
}

TEST_CASE("a texture the OBJ names but the folder lacks is kept, and info says it is missing",
          "[io][attributes]") {
  const auto dir = scratch_folder("attributes-missing");
  write_text(dir / "tetra.mtl", "newmtl plain\nKd 1 1 1\nmap_Kd textures/absent.png\n");
  write_text(dir / "tetra.obj", tetra_obj("mtllib tetra.mtl\nusemtl plain\n"));
  const io::ImportedMesh in = read_both_ways(dir / "tetra.obj");
  REQUIRE(in.attributes.has_material);
  CHECK(in.attributes.material.texture_path ==
        (std::filesystem::absolute(dir) / "textures" / "absent.png").lexically_normal().string());
  const ToolRun json = run_tool("info " + (dir / "tetra.obj").string() + " --json");
  REQUIRE(json.exit_code == 0);
  CHECK(nlohmann::json::parse(json.out)["material"]["texture_exists"] == false);
  const ToolRun text = run_tool("info " + (dir / "tetra.obj").string());
  REQUIRE(text.exit_code == 0);
  CHECK_THAT(text.out, Catch::Contains("absent.png (missing)"));
  CHECK_THAT(text.out, Catch::Contains("uv sets            1"));
}

TEST_CASE("a multi-material OBJ: the first material carried, the others counted, faces in their old order",
          "[io][attributes]") {
  const auto dir = scratch_folder("attributes-materials");
  write_text(dir / "two.mtl", "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n");
  // Faces red, blue, red, blue: grouping faces by material would reorder them.
  write_text(dir / "two.obj", tetra_obj("mtllib two.mtl\n",
                                        {"usemtl red\n", "usemtl blue\n", "usemtl red\n", "usemtl blue\n"}));
  const io::ImportedMesh in = read_both_ways(dir / "two.obj");
  REQUIRE(in.attributes.has_material);
  CHECK(in.attributes.material.name == "red");
  CHECK(in.attributes.material.base_color == std::array<double, 4>{1, 0, 0, 1});
  CHECK_FALSE(in.attributes.material.has_texture());
  CHECK(in.attributes.materials_dropped == 1);
  require_corners_on_mesh(in);
  require_geometry_as_before(dir / "two.obj");
  // The check above can fail: importing with the materials does regroup this file's faces.
  CHECK(reference_scene(dir / "two.obj", /*keep_materials=*/true).positions !=
        reference_scene(dir / "two.obj").positions);
}

TEST_CASE("a PLY with vertex colours: each corner has its vertex's colour in [0, 1]", "[io][attributes]") {
  const auto dir = scratch_folder("attributes-ply");
  const int rgb[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {51, 102, 153}};
  std::string text =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 4\n"
      "property list uchar int vertex_indices\nend_header\n";
  for (int v = 0; v < 4; ++v)
    text += std::to_string(int(kTetra[v][0])) + " " + std::to_string(int(kTetra[v][1])) + " " +
            std::to_string(int(kTetra[v][2])) + " " + std::to_string(rgb[v][0]) + " " +
            std::to_string(rgb[v][1]) + " " + std::to_string(rgb[v][2]) + "\n";
  for (const auto& f : kTetraFaces)
    text += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
  write_text(dir / "colours.ply", text);
  const io::ImportedMesh in = read_both_ways(dir / "colours.ply");
  const SurfaceAttributes& a = in.attributes;
  REQUIRE(a.has_color());
  REQUIRE_FALSE(a.has_uv(0));
  REQUIRE_FALSE(a.has_material);
  REQUIRE(a.color.size() == 12 * std::size_t(in.mesh.num_faces()));
  require_corners_on_mesh(in);
  for (std::size_t c = 0; c < a.color.size() / 4; ++c) {
    int which = -1;
    for (int v = 0; v < 4; ++v)
      if (a.corner_positions[3 * c] == kTetra[v][0] && a.corner_positions[3 * c + 1] == kTetra[v][1] &&
          a.corner_positions[3 * c + 2] == kTetra[v][2])
        which = v;
    REQUIRE(which >= 0);
    for (int k = 0; k < 3; ++k) CHECK(a.color[4 * c + k] == Approx(rgb[which][k] / 255.0).margin(1e-6));
    CHECK(a.color[4 * c + 3] == 1.0);
  }
  require_geometry_as_before(dir / "colours.ply");
  const auto j = nlohmann::json::parse(run_tool("info " + (dir / "colours.ply").string() + " --json").out);
  CHECK(j["uv_sets"] == 0);
  CHECK(j["vertex_colors"] == true);
  CHECK_FALSE(j.contains("material"));
}

TEST_CASE("a GLB with TEXCOORD_0, COLOR_0 and an embedded image", "[io][attributes]") {
  const auto dir = scratch_folder("attributes-glb");
  // Per-corner vertices: 12, the tetrahedron's faces as in kTetraFaces.
  std::vector<float> positions, uv, color;
  std::vector<std::uint16_t> indices;
  for (int f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k) {
      const int c = 3 * f + k;
      for (int x = 0; x < 3; ++x) positions.push_back(float(kTetra[kTetraFaces[f][k]][x]));
      uv.insert(uv.end(), {0.125f * float(c % 8), 0.0625f * float(c)});
      color.insert(color.end(), {0.25f * float(f), 0.5f, 1.0f - 0.25f * float(k), 0.75f});
      indices.push_back(std::uint16_t(c));
    }
  std::string bin;
  put_values(bin, positions);
  put_values(bin, uv);
  put_values(bin, color);
  put_values(bin, indices);
  const std::size_t image_at = bin.size();
  put_values(bin, kPng);
  while (bin.size() % 4) bin.push_back('\0');
  const std::size_t p = positions.size() * 4, t = uv.size() * 4, c = color.size() * 4, i = indices.size() * 2;
  nlohmann::json j = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes",
       {{{"primitives",
          {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}, {"COLOR_0", 2}}},
            {"indices", 3},
            {"material", 0}}}}}}},
      {"materials",
       {{{"name", "glb paint"},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", {0.5, 0.25, 0.125, 1.0}}, {"baseColorTexture", {{"index", 0}}}}}}}},
      {"textures", {{{"source", 0}}}},
      {"images", {{{"bufferView", 4}, {"mimeType", "image/png"}}}},
      {"buffers", {{{"byteLength", bin.size()}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", p}},
        {{"buffer", 0}, {"byteOffset", p}, {"byteLength", t}},
        {{"buffer", 0}, {"byteOffset", p + t}, {"byteLength", c}},
        {{"buffer", 0}, {"byteOffset", p + t + c}, {"byteLength", i}},
        {{"buffer", 0}, {"byteOffset", image_at}, {"byteLength", kPng.size()}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 12},
         {"type", "VEC3"},
         {"min", {-1, -1, -1}},
         {"max", {1, 1, 1}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 12}, {"type", "VEC2"}},
        {{"bufferView", 2}, {"componentType", 5126}, {"count", 12}, {"type", "VEC4"}},
        {{"bufferView", 3}, {"componentType", 5123}, {"count", 12}, {"type", "SCALAR"}}}}};
  std::string json = j.dump();
  while (json.size() % 4) json.push_back(' ');
  std::string glb;
  put_u32(glb, 0x46546C67);
  put_u32(glb, 2);
  put_u32(glb, std::uint32_t(12 + 8 + json.size() + 8 + bin.size()));
  put_u32(glb, std::uint32_t(json.size()));
  put_u32(glb, 0x4E4F534A);
  glb += json;
  put_u32(glb, std::uint32_t(bin.size()));
  put_u32(glb, 0x004E4942);
  glb += bin;
  write_text(dir / "painted.glb", glb);

  const io::ImportedMesh in = read_both_ways(dir / "painted.glb");
  const SurfaceAttributes& a = in.attributes;
  REQUIRE(in.mesh.num_faces() == 4);
  REQUIRE(a.has_uv(0));
  REQUIRE_FALSE(a.has_uv(1));
  REQUIRE(a.has_color());
  require_corners_on_mesh(in);
  for (int corner = 0; corner < 12; ++corner) {
    INFO("corner " << corner);
    for (int x = 0; x < 3; ++x) CHECK(a.corner_positions[3 * corner + x] == positions[3 * corner + x]);
    // glTF's own v, back through Assimp's flip to OpenGL's and genusmap's flip to glTF's.
    CHECK(a.uv[0][2 * corner] == Approx(uv[2 * corner]).margin(1e-7));
    CHECK(a.uv[0][2 * corner + 1] == Approx(uv[2 * corner + 1]).margin(1e-7));
    for (int k = 0; k < 4; ++k) CHECK(a.color[4 * corner + k] == double(color[4 * corner + k]));
  }
  REQUIRE(a.has_material);
  CHECK(a.material.name == "glb paint");
  CHECK(a.material.base_color == std::array<double, 4>{0.5, 0.25, 0.125, 1.0});
  CHECK(a.material.texture_path.empty());
  CHECK(a.material.texture_bytes == kPng);
  CHECK(a.material.texture_mime == "image/png");
  CHECK(a.material.texture_uv_set == 0);
  require_geometry_as_before(dir / "painted.glb");

  const auto info = nlohmann::json::parse(run_tool("info " + (dir / "painted.glb").string() + " --json").out);
  CHECK(info["uv_sets"] == 1);
  CHECK(info["vertex_colors"] == true);
  CHECK(info["material"]["texture"] == "embedded");
  CHECK(info["material"]["texture_exists"] == true);
}

TEST_CASE("DAE and FBX written by Assimp with UVs and two materials: geometry as before, first material kept",
          "[io][attributes]") {
  const auto dir = scratch_folder("attributes-assimp");
  const Mesh tetra = tetrahedron();
  // Two meshes (faces 0-1 and 2-3) with materials "first" and "second", UVs per vertex.
  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mMaterials = new aiMaterial* [2] { new aiMaterial(), new aiMaterial() };
  scene.mNumMaterials = 2;
  const char* names[2] = {"first", "second"};
  for (int m = 0; m < 2; ++m) {
    aiString name(names[m]);
    scene.mMaterials[m]->AddProperty(&name, AI_MATKEY_NAME);
    const aiColor3D diffuse(0.2f + 0.6f * float(m), 0.3f, 0.4f);
    scene.mMaterials[m]->AddProperty(&diffuse, 1, AI_MATKEY_COLOR_DIFFUSE);
  }
  scene.mMeshes = new aiMesh* [2] { new aiMesh(), new aiMesh() };
  scene.mNumMeshes = 2;
  scene.mRootNode->mMeshes = new unsigned[2]{0, 1};
  scene.mRootNode->mNumMeshes = 2;
  for (unsigned m = 0; m < 2; ++m) {
    aiMesh* mesh = scene.mMeshes[m];
    mesh->mMaterialIndex = m;
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    mesh->mNumVertices = 4;
    mesh->mVertices = new aiVector3D[4];
    mesh->mTextureCoords[0] = new aiVector3D[4];
    mesh->mNumUVComponents[0] = 2;
    for (Index v = 0; v < 4; ++v) {
      mesh->mVertices[v] = aiVector3D(float(tetra.x()[v]), float(tetra.y()[v]), float(tetra.z()[v]));
      mesh->mTextureCoords[0][v] = aiVector3D(0.25f * float(v), 0.5f + 0.125f * float(m), 0);
    }
    mesh->mNumFaces = 2;
    mesh->mFaces = new aiFace[2];
    for (unsigned f = 0; f < 2; ++f) {
      const Index g = 2 * m + f;
      mesh->mFaces[f].mNumIndices = 3;
      mesh->mFaces[f].mIndices =
          new unsigned[3]{tetra.vertex(3 * g), tetra.vertex(3 * g + 1), tetra.vertex(3 * g + 2)};
    }
  }
  for (auto [format, ext] : {std::pair{"collada", "dae"}, {"fbxa", "fbx"}}) {
    const auto path = dir / (std::string("tetra.") + ext);
    Assimp::Exporter exporter;
    REQUIRE(exporter.Export(&scene, format, path.string()) == aiReturn_SUCCESS);
    INFO(path);
    const io::ImportedMesh in = read_both_ways(path);
    REQUIRE(in.mesh.num_faces() == 4);
    require_corners_on_mesh(in);
    REQUIRE(in.attributes.has_uv(0));
    for (std::size_t c = 0; c < in.attributes.uv[0].size() / 2; ++c) {
      const double v = in.attributes.uv[0][2 * c + 1];
      CHECK((v == Approx(0.5).margin(1e-6) || v == Approx(0.375).margin(1e-6)));  // 1 - 0.5, 1 - 0.625
    }
    REQUIRE(in.attributes.has_material);
    CHECK(in.attributes.material.name == "first");
    CHECK(in.attributes.material.base_color[0] == Approx(0.2).margin(1e-6));
    CHECK(in.attributes.materials_dropped == 1);
    require_geometry_as_before(path);
  }
}

TEST_CASE("files without UVs, colours or a material give no attributes", "[io][attributes]") {
  const auto dir = scratch_folder("attributes-none");
  std::string stl = "solid octa\n";
  const Mesh octa = octahedron();
  for (Index f = 0; f < octa.num_faces(); ++f) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = octa.position(octa.vertex(3 * f + k));
      stl += "vertex " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) +
             "\n";
    }
    stl += "endloop\nendfacet\n";
  }
  write_text(dir / "octa.stl", stl + "endsolid octa\n");
  for (const char* ext : {"obj", "off", "ply", "stl", "glb", "gltf"}) {
    const auto path = dir / (std::string("octa.") + ext);
    if (std::string(ext) != "stl") io::write_mesh(octa, path);
    const io::ImportedMesh in = read_both_ways(path);
    INFO(path);
    CHECK(in.attributes.empty());
    CHECK(in.attributes.corner_positions.empty());
    const ToolRun info = run_tool("info " + path.string() + " --json");
    REQUIRE(info.exit_code == 0);
    CHECK_FALSE(nlohmann::json::parse(info.out).contains("uv_sets"));
  }
}

TEST_CASE("a helper packet with malformed attributes is refused in one line", "[io][attributes]") {
  const auto dir = scratch_folder("attributes-packet");
  write_text(dir / "tri.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  const std::vector<double> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<Index> triangles = {0, 1, 2};
  // The packet of import_helper.cpp: start, ok, per_corner, skipped, positions, triangles, then the
  // attributes: any, uv0, uv1, colour, has_material, dropped, [material].
  auto packet = [&](const std::vector<float>& uv0, std::uint8_t has_material, const std::string& material) {
    std::string out;
    put_u32(out, 0x50414D02);
    out += '\1';
    out += '\0';
    put_u32(out, 0);
    const auto put_array = [&](const auto& values) {
      const std::uint64_t n = values.size();
      out.append(reinterpret_cast<const char*>(&n), 8);
      put_values(out, values);
    };
    put_array(positions);
    put_array(triangles);
    out += '\1';
    put_array(uv0);
    put_array(std::vector<float>{});
    put_array(std::vector<float>{});
    out += char(has_material);
    out.append(8, '\0');
    out += material;
    put_u32(out, 0x454E4F44);
    return out;
  };
  const auto refused = [&](const std::string& bytes) {
    write_text(dir / "packet.bin", bytes);
    write_text(dir / "helper.sh", "#!/bin/sh\ncat " + (dir / "packet.bin").string() + "\n");
    std::filesystem::permissions(dir / "helper.sh", std::filesystem::perms::owner_all);
    const HelperSetting helper((dir / "helper.sh").string());
    try {
      io::read_mesh(dir / "tri.off");
      return std::string();
    } catch (const IoError& e) {
      return std::string(e.what());
    }
  };
  // The well-formed packet is read: the test's packet matches the format.
  {
    write_text(dir / "packet.bin", packet({0.25f, 0.5f, 0.75f, 0.5f, 0, 1}, 0, ""));
    write_text(dir / "helper.sh", "#!/bin/sh\ncat " + (dir / "packet.bin").string() + "\n");
    std::filesystem::permissions(dir / "helper.sh", std::filesystem::perms::owner_all);
    const HelperSetting helper((dir / "helper.sh").string());
    const io::ImportedMesh in = io::read_mesh(dir / "tri.off");
    REQUIRE(in.attributes.has_uv(0));
    CHECK(in.attributes.uv[0] == std::vector<double>{0.25, 0.5, 0.75, 0.5, 0, 0});
  }
  std::string material_text;
  const std::uint64_t huge = std::uint64_t(1) << 40;
  material_text.append(reinterpret_cast<const char*>(&huge), 8);
  for (const std::string& bad :
       {packet({0.25f, 0.5f}, 0, ""),                  // 1 UV for 3 vertices
        packet({0, 0, 0, 0, 0, 0}, 2, ""),             // not a flag
        packet({0, 0, 0, 0, 0, 0}, 1, material_text),  // a name longer than the packet
        packet({0, 0, 0, 0, 0, 0}, 1, "")}) {          // the material cut off
    const std::string error = refused(bad);
    INFO(error);
    CHECK_THAT(error, Catch::Contains("tri.off: corrupt: the importer crashed"));
    CHECK(error.find('\n') == std::string::npos);
  }
}
