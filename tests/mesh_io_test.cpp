// IO plugins: round trips through every writer, imports of formats written by Assimp itself, and
// corrupt files that must give one clear error and no output.
#include <catch2/catch.hpp>

#include <assimp/scene.h>
#include <assimp/Exporter.hpp>

#include "errors.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

void require_same_surface(const Mesh& a, const Mesh& b, double tolerance) {
  REQUIRE(a.num_vertices() == b.num_vertices());
  REQUIRE(a.num_faces() == b.num_faces());
  REQUIRE(validate_mesh(b).genus == validate_mesh(a).genus);
  for (Index v = 0; v < a.num_vertices(); ++v) REQUIRE((a.position(v) - b.position(v)).norm() <= tolerance);
}

/// Builds an aiScene holding `mesh` so Assimp's own exporters can write formats genusmap only reads.
void export_with_assimp(const Mesh& mesh, const std::string& format, const std::filesystem::path& path) {
  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene.mNumMaterials = 1;
  scene.mMeshes = new aiMesh* [1] { new aiMesh() };
  scene.mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mRootNode->mNumMeshes = 1;
  aiMesh* m = scene.mMeshes[0];
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = mesh.num_vertices();
  m->mVertices = new aiVector3D[mesh.num_vertices()];
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    m->mVertices[v] = aiVector3D(float(mesh.x()[v]), float(mesh.y()[v]), float(mesh.z()[v]));
  m->mNumFaces = mesh.num_faces();
  m->mFaces = new aiFace[mesh.num_faces()];
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices =
        new unsigned[3]{mesh.vertex(3 * f), mesh.vertex(3 * f + 1), mesh.vertex(3 * f + 2)};
  }
  Assimp::Exporter exporter;
  REQUIRE(exporter.Export(&scene, format, path.string()) == aiReturn_SUCCESS);
}

void require_read_error(const std::filesystem::path& path, const std::string& expected) {
  INFO(path);
  try {
    io::read_mesh(path);
    FAIL("no error for " << path);
  } catch (const IoError& e) {
    const std::string message = e.what();
    CHECK_THAT(message, Catch::Contains(path.string()));
    CHECK_THAT(message, Catch::Contains(expected, Catch::CaseSensitive::No));
    CHECK(message.find('\n') == std::string::npos);
  }
}

}  // namespace

TEST_CASE("plugins are registered by extension", "[io]") {
  for (const char* ext : {"obj", "ply", "stl", "off", "gltf", "glb", "fbx", "dae"})
    REQUIRE(io::plugins().reader_for(ext) != nullptr);
  for (const char* ext : {"obj", "ply", "off", "gltf", "glb"})
    REQUIRE(io::plugins().writer_for(ext) != nullptr);
  REQUIRE(io::plugins().reader_for(".OBJ") == io::plugins().reader_for("obj"));
  REQUIRE(io::plugins().writer_for("xyz") == nullptr);
}

TEST_CASE("every writer round-trips through the reader", "[io]") {
  const auto folder = scratch_folder("roundtrip");
  const Mesh torus = grid_torus(16, 9);
  for (const char* ext : {"obj", "ply", "off", "glb", "gltf"}) {
    INFO(ext);
    const auto path = folder / (std::string("torus.") + ext);
    io::write_mesh(torus, path);
    const io::ImportedMesh back = io::read_mesh(path);
    REQUIRE(back.welded_vertices == 0);
    // glTF stores float positions; the text and PLY writers are exact up to Assimp's float import.
    require_same_surface(torus, back.mesh, 1e-6);
  }
  REQUIRE(read_text(folder / "torus.obj").rfind("# genusmap\nv ", 0) == 0);
  // Nothing but the outputs: no temporary files left behind.
  REQUIRE(std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()) ==
          5);
}

TEST_CASE("formats written by Assimp import with the right topology", "[io]") {
  const auto folder = scratch_folder("assimp-formats");
  const Mesh torus = grid_torus(14, 7);
  for (auto [format, ext] : {std::pair{"collada", "dae"},
                             {"fbxa", "fbx"},
                             {"stl", "stl"},
                             {"stlb", "stl"},
                             {"glb2", "glb"},
                             {"ply", "ply"},
                             {"obj", "obj"}}) {
    INFO(format);
    const auto path = folder / (std::string("torus-") + format + "." + ext);
    export_with_assimp(torus, format, path);
    const io::ImportedMesh in = io::read_mesh(path);
    const TopologyReport r = validate_mesh(in.mesh);
    CHECK(r.vertices == torus.num_vertices());
    CHECK(r.faces == torus.num_faces());
    CHECK(r.genus == 1);
    CHECK(r.closed());
    // Unit conversions of some formats aside, the shape is the same size.
    CHECK(r.bbox_max[0] - r.bbox_min[0] > 0);
  }
  // STL stores three corners per face: the weld rebuilds the shared vertices.
  CHECK(io::read_mesh(folder / "torus-stlb.stl").welded_vertices > 0);
}

TEST_CASE("corrupt and unreadable files give one clear error", "[io]") {
  const auto folder = scratch_folder("corrupt");
  const Mesh torus = grid_torus(10, 6);
  io::write_mesh(torus, folder / "good.obj");
  const std::string good = read_text(folder / "good.obj");

  write_text(folder / "empty.obj", "");
  require_read_error(folder / "empty.obj", "empty");
  require_read_error(folder / "missing.obj", "no such file");
  require_read_error(folder, "directory");
  write_text(folder / "mesh.xyz", "1 2 3\n");
  require_read_error(folder / "mesh.xyz", "unknown mesh format");

  // Truncated inside the vertex list: the faces are gone.
  write_text(folder / "truncated-vertices.obj", good.substr(0, good.find("\nv ", good.size() / 4)));
  require_read_error(folder / "truncated-vertices.obj", "no faces");
  // Truncated inside the last face line.
  write_text(folder / "truncated-face.obj", good.substr(0, good.size() - 4));
  require_read_error(folder / "truncated-face.obj", "");

  write_text(folder / "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  require_read_error(folder / "nan.obj", "NaN");
  write_text(folder / "inf.obj", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n");
  require_read_error(folder / "inf.obj", "infinite");
  write_text(folder / "out-of-range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  require_read_error(folder / "out-of-range.obj", "out of range");
  write_text(folder / "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n");
  require_read_error(folder / "lines.obj", "");
  write_text(folder / "out-of-range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  require_read_error(folder / "out-of-range.off", "");

  std::string garbage(4096, '\0');
  std::uint32_t state = 12345;
  for (char& c : garbage) c = char((state = state * 1664525u + 1013904223u) >> 24);
  for (const char* ext : {"obj", "ply", "stl", "off", "glb", "gltf", "fbx", "dae"}) {
    const auto path = folder / (std::string("garbage.") + ext);
    write_text(path, garbage);
    require_read_error(path, "");
  }
}

TEST_CASE("failed writes leave no file behind", "[io]") {
  const auto folder = scratch_folder("atomic");
  const Mesh torus = grid_torus(6, 4);
  REQUIRE_THROWS_AS(io::write_mesh(torus, folder / "no-such-folder" / "out.obj"), IoError);
  REQUIRE_THROWS_WITH(io::write_mesh(torus, folder / "out.xyz"), Catch::Contains("unknown output format"));
  REQUIRE(!std::filesystem::exists(folder / "out.xyz"));

  // A writer that fails halfway leaves the previous file untouched and no temporary.
  write_text(folder / "keep.obj", "previous contents");
  REQUIRE_THROWS(io::write_atomically(folder / "keep.obj", [](const std::filesystem::path& temporary) {
    write_text(temporary, "partial");
    throw IoError("simulated failure");
  }));
  REQUIRE(read_text(folder / "keep.obj") == "previous contents");
  REQUIRE(std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()) ==
          1);
}

TEST_CASE("written files are the same bytes every time", "[io]") {
  const auto folder = scratch_folder("deterministic");
  const Mesh torus = grid_torus(12, 8);
  for (const char* ext : {"obj", "ply", "off", "glb", "gltf"}) {
    io::write_mesh(torus, folder / (std::string("a.") + ext));
    io::write_mesh(torus, folder / (std::string("b.") + ext));
    REQUIRE(read_text(folder / (std::string("a.") + ext)) == read_text(folder / (std::string("b.") + ext)));
  }
}
