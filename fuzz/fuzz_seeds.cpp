// Writes the starting corpora of the fuzz targets into CORPUS/<target without fuzz_>/:
// procedural meshes in every format genusmap writes (plus a binary STL), each prefixed with the
// byte fuzz_import reads as its extension; loop-target inputs for each shape; landmark files of
// every kind of entry; and glTF files for the morph reader: animated morphs as genusmap writes
// them (GLB and glTF JSON, one refined), a mesh with one morph target and a static mesh.
// scripts/fuzz.sh runs it before the fuzzers.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <assimp/scene.h>
#include <assimp/Exporter.hpp>

#include "fuzz_inputs.h"
#include "gltf_morph_target_writer.h"

namespace gm = genusmap;

namespace {

void write_seed(const std::filesystem::path& path, std::uint8_t first, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.put(char(first));
  out << bytes;
}

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::uint8_t extension_byte(const std::string& ext) {
  for (std::size_t k = 0; k < gm::fuzz::kImportExtensions.size(); ++k)
    if (ext == gm::fuzz::kImportExtensions[k]) return std::uint8_t(k);
  return 0;
}

/// A binary STL: 80-byte header, triangle count, then per triangle a normal, three corners and
/// two attribute bytes.
std::string binary_stl(const gm::Mesh& mesh) {
  std::string out(80, '\0');
  auto put = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  const std::uint32_t n = mesh.num_faces();
  put(&n, 4);
  for (gm::Index f = 0; f < n; ++f) {
    const float normal[3] = {0, 0, 0};
    put(normal, sizeof normal);
    for (int k = 0; k < 3; ++k) {
      const gm::Index v = mesh.triangles()[3 * f + k];
      const float p[3] = {float(mesh.x()[v]), float(mesh.y()[v]), float(mesh.z()[v])};
      put(p, sizeof p);
    }
    out.append(2, '\0');
  }
  return out;
}

/// The mesh in a format genusmap reads but does not write (COLLADA, FBX, ASCII STL), through
/// Assimp's exporters. Empty when the export fails.
std::string assimp_export(const gm::Mesh& mesh, const char* format, const std::filesystem::path& file) {
  aiScene scene;  // its destructor frees everything below
  scene.mRootNode = new aiNode();
  scene.mRootNode->mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene.mNumMeshes = 1;
  scene.mMeshes = new aiMesh* [1] { new aiMesh() };
  aiMesh& out = *scene.mMeshes[0];
  out.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  out.mNumVertices = mesh.num_vertices();
  out.mVertices = new aiVector3D[mesh.num_vertices()];
  for (gm::Index v = 0; v < mesh.num_vertices(); ++v)
    out.mVertices[v] = aiVector3D(float(mesh.x()[v]), float(mesh.y()[v]), float(mesh.z()[v]));
  out.mNumFaces = mesh.num_faces();
  out.mFaces = new aiFace[mesh.num_faces()];
  for (gm::Index f = 0; f < mesh.num_faces(); ++f) {
    out.mFaces[f].mNumIndices = 3;
    out.mFaces[f].mIndices =
        new unsigned[3]{mesh.vertex(3 * f), mesh.vertex(3 * f + 1), mesh.vertex(3 * f + 2)};
  }
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, format, file.string()) != aiReturn_SUCCESS) return {};
  return read_all(file);
}

/// The faces `faces` of `mesh` as a morph part over keyframes first..last, its vertices numbered
/// anew; the target shape is the base moved by `offset` and scaled by `scale`.
gm::io::MorphPart morph_part(const gm::Mesh& mesh, const std::vector<gm::Index>& faces, double scale,
                             double offset, std::size_t first, std::size_t last) {
  gm::io::MorphPart part;
  part.first = first;
  part.last = last;
  std::vector<gm::Index> index(mesh.num_vertices(), gm::kInvalid);
  for (const gm::Index f : faces)
    for (int c = 0; c < 3; ++c) {
      const gm::Index v = mesh.vertex(3 * f + c);
      if (index[v] == gm::kInvalid) {
        index[v] = gm::Index(part.base.size() / 3);
        const double p[3] = {mesh.x()[v], mesh.y()[v], mesh.z()[v]};
        for (int k = 0; k < 3; ++k) {
          part.base.push_back(p[k]);
          part.target.push_back(scale * p[k] + offset);
        }
      }
      part.triangles.push_back(index[v]);
    }
  return part;
}

/// A morph of `mesh` over `keys` keyframes: the first half of its faces fixed, the others shown
/// over runs of keyframes (one face group per keyframe, the last over two keyframes when it can).
gm::io::MorphAnimation morph_of(const gm::Mesh& mesh, std::size_t keys, bool with_fixed) {
  gm::io::MorphAnimation animation;
  animation.name = "seed";
  const gm::Index half = with_fixed ? mesh.num_faces() / 2 : 0;
  std::vector<gm::Index> fixed;
  for (gm::Index f = 0; f < half; ++f) fixed.push_back(f);
  animation.fixed = morph_part(mesh, fixed, 1.5, 0.25, 0, 0);
  const gm::Index rest = mesh.num_faces() - half;
  for (std::size_t k = 0; k < keys; ++k) {
    std::vector<gm::Index> faces;
    for (gm::Index f = half + gm::Index(k * rest / keys); f < half + gm::Index((k + 1) * rest / keys); ++f)
      faces.push_back(f);
    const std::size_t last = k + 2 == keys ? k + 1 : k;
    animation.parts.push_back(morph_part(mesh, faces, 1.5, 0.25, k, last));
    animation.times.push_back(0.5 * double(k));
    animation.weights.push_back(double(k) / double(keys - 1));
  }
  return animation;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds CORPUS\n");
    return 2;
  }
  const std::filesystem::path corpus = argv[1];
  const std::filesystem::path import_dir = corpus / "import", loops_dir = corpus / "loops",
                              landmark_dir = corpus / "landmark_file", morph_dir = corpus / "morph_gltf";
  for (const auto& dir : {import_dir, loops_dir, landmark_dir, morph_dir})
    std::filesystem::create_directories(dir);

  const std::vector<std::pair<std::string, gm::Mesh>> shapes = {
      {"tetrahedron", gm::Mesh(std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1},
                               std::vector<gm::Index>{0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3})},
      {"sphere", gm::make_sphere(1)},
      {"torus", gm::make_torus(1.0, 0.4, 8, 5)},
      {"genus2", gm::make_genus_surface(2, 750)},
  };
  const auto scratch = import_dir / "scratch";
  std::filesystem::create_directories(scratch);
  for (const auto& [name, mesh] : shapes) {
    for (const std::string ext : {"obj", "off", "ply", "glb", "gltf"}) {
      const auto file = scratch / ("mesh." + ext);
      gm::io::write_mesh(mesh, file);
      write_seed(import_dir / (name + "." + ext), extension_byte(ext), read_all(file));
    }
    write_seed(import_dir / (name + ".stl"), extension_byte("stl"), binary_stl(mesh));
    for (const auto& [format, ext] :
         {std::pair{"collada", "dae"}, {"fbx", "fbx"}, {"fbxa", "fbx"}, {"stl", "stl"}}) {
      const std::string bytes = assimp_export(mesh, format, scratch / (std::string("export.") + ext));
      if (!bytes.empty())
        write_seed(import_dir / (name + "-" + format + "." + ext), extension_byte(ext), bytes);
    }
  }
  // An OBJ with `l` lines, as `genusmap loops -o` writes it.
  {
    const gm::Mesh& torus = shapes[2].second;
    std::vector<std::vector<gm::Index>> loop = {{0, 5, 10, 15, 20, 25, 30, 35}};
    gm::io::write_mesh(torus, scratch / "loops.obj", loop);
    write_seed(import_dir / "torus-loops.obj", extension_byte("obj"), read_all(scratch / "loops.obj"));
  }
  std::filesystem::remove_all(scratch);

  // Loop target: shape byte (sphere, torus, genus-g plate, raw soup), two size bytes, flags, then
  // up and view (three signed bytes each) and edits of four bytes.
  const std::vector<std::vector<std::uint8_t>> loop_seeds = {
      {0, 1, 0, 0},
      {1, 5, 2, 0},
      {1, 0, 0, 1, 0, 1, 0, 0, 0, 0xff},
      {2, 0, 0, 0},
      {2, 1, 0, 1},
      {2, 2, 0, 0, 1, 1, 0, 1, 0, 1},
      {1, 3, 3, 0, 0, 0, 0, 0, 0, 0, 2, 7, 0, 1, 2, 9, 0, 2, 0, 3, 0, 40, 5, 12, 0, 3},
      {3, 0,  0, 0, 0, 0, 0, 16, 0, 0, 0, 16, 0, 0,
       0, 16, 0, 2, 1, 0, 1, 3,  1, 2, 3, 2,  0, 3},  // a tetrahedron
  };
  for (std::size_t k = 0; k < loop_seeds.size(); ++k) {
    std::ofstream out(loops_dir / ("seed-" + std::to_string(k)), std::ios::binary);
    out.write(reinterpret_cast<const char*>(loop_seeds[k].data()), std::streamsize(loop_seeds[k].size()));
  }

  // Landmark files: pairs by index and by point, silhouette pairs, tunnels by loop and by point
  // with and without corners, and a few of the refusals.
  const std::vector<std::string> landmark_seeds = {
      R"({"vertices": [{"src": 0, "dst": 3}, {"src": [0.1, 0.5, 0.2], "dst": [1, 0, 0]}]})",
      R"({"vertices": [{"src": 1, "dst": 40, "on_silhouette": true}, {"src": 2, "dst": [0, 1, 0],
          "on_silhouette": false}], "silhouette": true})",
      R"({"tunnels": [{"src": 0, "dst": 1}, {"src": [0.0, 1.2, 0.3], "dst": 0}]})",
      R"({"tunnels": [{"src": 0, "dst": [1, 0, 0], "src_corners": [[0, 0, 0], [1, 1, 1]],
          "dst_corners": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}], "vertices": [{"src": 3, "dst": 5}]})",
      R"({})",
      R"({"silhouette": false})",
      R"({"vertices": [{"src": -1, "dst": 4294967296}], "tunnels": {"src": 0}})",
      R"({"vertices": [{"src": [1e308, -1e308, 0], "dst": 7, "colour": "red"}]})",
  };
  for (std::size_t k = 0; k < landmark_seeds.size(); ++k)
    std::ofstream(landmark_dir / ("seed-" + std::to_string(k) + ".json"), std::ios::binary)
        << landmark_seeds[k];

  // glTF morphs, as `genusmap morph` and `genusmap refine` write them, in both encodings.
  const gm::Mesh& tetrahedron = shapes[0].second;
  const std::vector<std::pair<std::string, gm::io::MorphAnimation>> morphs = {
      {"tetrahedron-morph", morph_of(tetrahedron, 3, true)},
      {"sphere-morph", morph_of(gm::make_sphere(0), 4, true)},
      {"torus-morph-unfixed", morph_of(gm::make_torus(1.0, 0.4, 4, 3), 2, false)},
      {"tetrahedron-morph-refined", gm::io::refine_morph_animation(morph_of(tetrahedron, 3, true),
                                                                   {1, gm::SubdivisionScheme::loop, true})},
  };
  for (const auto& [name, animation] : morphs)
    for (const char* ext : {".glb", ".gltf"})
      gm::io::write_morph_animation_gltf(animation, morph_dir / (name + ext));
  std::vector<double> target(3 * tetrahedron.num_vertices());
  for (gm::Index v = 0; v < tetrahedron.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) target[3 * v + k] = 2 * tetrahedron.position(v)[k];
  for (const char* ext : {".glb", ".gltf"}) {
    gm::io::write_morph_target_gltf(tetrahedron, target,
                                    morph_dir / (std::string("tetrahedron-target") + ext), "target");
    gm::io::write_mesh(tetrahedron, morph_dir / (std::string("tetrahedron-static") + ext));
  }
  return 0;
}
