// Writes the starting corpora of the fuzz targets: procedural meshes in every format genusmap
// writes (plus a binary STL), each prefixed with the byte fuzz_import reads as its extension, and
// loop-target inputs for each shape. scripts/fuzz.sh runs it before the fuzzers.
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

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: fuzz_seeds IMPORT_CORPUS LOOPS_CORPUS\n");
    return 2;
  }
  const std::filesystem::path import_dir = argv[1], loops_dir = argv[2];
  std::filesystem::create_directories(import_dir);
  std::filesystem::create_directories(loops_dir);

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
  return 0;
}
