// Reader plugin for every format genusmap imports, through Assimp.
#include <algorithm>
#include <array>
#include <iterator>
#include <cmath>
#include <fstream>
#include <mutex>
#include <numeric>
#include <sstream>
#include <tuple>

#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <assimp/LogStream.hpp>
#include <assimp/fast_atof.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "errors.h"
#include "mesh_io.h"
#include "weld.h"

namespace genusmap::io {

namespace {

// Some Assimp loaders repair corrupt data with only a log message (the OFF loader clamps vertex
// indices that are out of range). Errors logged while a file is read are collected for the thread
// reading it, so concurrent imports (batch jobs) never see each other's messages.
thread_local std::string* tls_errors = nullptr;

class ErrorCollector : public Assimp::LogStream {
public:
  void write(const char* message) override {
    // Only messages about repaired data; a missing material file, say, is no defect of the mesh.
    const std::string text = message;
    const bool repaired = text.find("out of range") != std::string::npos || text.find("overflow") != std::string::npos;
    if (repaired && tls_errors && tls_errors->empty()) *tls_errors = text;
  }
};

void install_error_collector() {
  static std::once_flag once;
  std::call_once(once, [] {
    Assimp::DefaultLogger::create(nullptr, Assimp::Logger::NORMAL, 0);
    Assimp::DefaultLogger::get()->attachStream(new ErrorCollector, Assimp::Logger::Err);
  });
}

std::string strip_log_prefix(std::string message) {
  // "Error, T0: OFF: ..." -> "OFF: ..."
  if (const auto colon = message.find(": "); message.rfind("Error", 0) == 0 && colon != std::string::npos)
    message.erase(0, colon + 2);
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  return message;
}

/// Assimp's number parser throws a type whose constructor the shared library does not export.
struct NumberParseFailure : std::runtime_error {
  template <class... Parts>
  explicit NumberParseFailure(Parts&&...) : std::runtime_error("not a number") {}
};

float parse_like_assimp(const std::string& word) {
  return float(Assimp::fast_atof<NumberParseFailure>(word.c_str()));
}

/// The `v` lines of an OBJ file, parsed with the very function Assimp's OBJ parser uses, so that
/// positions compare bit for bit. Empty when a `v` line does not hold three numbers.
std::vector<std::array<float, 3>> obj_file_vertices(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::array<float, 3>> out;
  std::string word;
  for (std::size_t line = 0; line < text.size();) {
    std::size_t end = text.find('\n', line);
    if (end == std::string::npos) end = text.size();
    if (end - line > 2 && text[line] == 'v' && (text[line + 1] == ' ' || text[line + 1] == '\t')) {
      std::array<float, 3> p{};
      std::size_t at = line + 2;
      for (float& coordinate : p) {
        while (at < end && (text[at] == ' ' || text[at] == '\t')) ++at;
        const std::size_t start = at;
        while (at < end && text[at] != ' ' && text[at] != '\t' && text[at] != '\r') ++at;
        if (start == at) return {};
        word.assign(text, start, at - start);
        try {
          coordinate = parse_like_assimp(word);
        } catch (const std::exception&) {
          return {};
        }
      }
      out.push_back(p);
    }
    line = end + 1;
  }
  return out;
}

/// Assimp's OBJ loader numbers vertices in order of first use by a face. Puts them back in the
/// order of the file's `v` lines, so vertex indices mean what they mean in the file.
/// Returns how many of the file's `v` lines repeat an earlier position, or kInvalid when the
/// order could not be restored.
Index restore_obj_vertex_order(const std::filesystem::path& path, std::vector<double>& positions,
                               std::vector<Index>& triangles) {
  const auto file = obj_file_vertices(path);
  using Key = std::tuple<float, float, float, Index>;
  std::vector<Key> sorted;
  for (Index i = 0; i < file.size(); ++i) sorted.emplace_back(file[i][0], file[i][1], file[i][2], i);
  std::sort(sorted.begin(), sorted.end());
  Index repeated = 0;
  for (std::size_t i = 1; i < sorted.size(); ++i)
    repeated += std::get<0>(sorted[i]) == std::get<0>(sorted[i - 1]) &&
                std::get<1>(sorted[i]) == std::get<1>(sorted[i - 1]) &&
                std::get<2>(sorted[i]) == std::get<2>(sorted[i - 1]);
  const Index n = static_cast<Index>(positions.size() / 3);
  std::vector<Index> file_index(n);
  for (Index v = 0; v < n; ++v) {
    const Key probe{float(positions[3 * v]), float(positions[3 * v + 1]), float(positions[3 * v + 2]), 0};
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), probe);
    if (it == sorted.end() || std::get<0>(*it) != std::get<0>(probe) || std::get<1>(*it) != std::get<1>(probe) ||
        std::get<2>(*it) != std::get<2>(probe))
      return kInvalid;  // not a plain OBJ vertex list: keep Assimp's order
    file_index[v] = std::get<3>(*it);
  }
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return file_index[a] < file_index[b]; });
  std::vector<double> reordered(positions.size());
  std::vector<Index> new_index(n);
  for (Index k = 0; k < n; ++k) {
    new_index[order[k]] = k;
    for (int c = 0; c < 3; ++c) reordered[3 * k + c] = positions[3 * order[k] + c];
  }
  positions = std::move(reordered);
  for (Index& v : triangles) v = new_index[v];
  return repeated;
}

ImportedMesh read_with_assimp(const std::filesystem::path& path) {
  install_error_collector();
  std::string logged_error;
  tls_errors = &logged_error;
  struct Reset {
    ~Reset() { tls_errors = nullptr; }
  } reset;

  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS | aiComponent_TEXTURES |
                                  aiComponent_LIGHTS | aiComponent_CAMERAS | aiComponent_MATERIALS);
  const unsigned flags = aiProcess_Triangulate | aiProcess_RemoveComponent | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (!scene) throw IoError(file_message(path, std::string("cannot read: ") + importer.GetErrorString()));
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) throw IoError(file_message(path, "cannot read: the file is incomplete"));
  if (!logged_error.empty()) throw IoError(file_message(path, "corrupt: " + strip_log_prefix(logged_error)));

  // Formats without a shared vertex list (OBJ as Assimp loads it, STL) come with one vertex per
  // corner; the exact-position weld below rebuilds the shared vertices.
  bool per_corner = scene->mNumMeshes > 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    per_corner = per_corner && scene->mMeshes[m]->mNumVertices == 3 * scene->mMeshes[m]->mNumFaces;

  std::vector<double> positions;
  std::vector<Index> triangles;
  std::size_t total_vertices = 0, total_faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    total_vertices += scene->mMeshes[m]->mNumVertices;
    total_faces += scene->mMeshes[m]->mNumFaces;
  }
  positions.reserve(3 * total_vertices);
  triangles.reserve(3 * total_faces);
  Index skipped_primitives = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const Index base = static_cast<Index>(positions.size() / 3);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw IoError(file_message(path, "vertex " + std::to_string(base + v) +
                                             " has a NaN or infinite coordinate"));
      positions.insert(positions.end(), {double(p.x), double(p.y), double(p.z)});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) {
        ++skipped_primitives;
        continue;
      }
      for (unsigned k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw IoError(file_message(path, "face " + std::to_string(f) + " refers to vertex " +
                                               std::to_string(face.mIndices[k]) + " of " +
                                               std::to_string(mesh->mNumVertices)));
        triangles.push_back(base + face.mIndices[k]);
      }
    }
  }
  if (triangles.empty())
    throw IoError(file_message(path, skipped_primitives ? "has only points or lines, no triangles" : "has no faces"));

  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  const Index repeated_obj_positions =
      ext == ".obj" && per_corner ? restore_obj_vertex_order(path, positions, triangles) : kInvalid;

  ImportedMesh out;
  // A file with its own vertex list may keep coincident vertices apart on purpose (a pinch); one
  // that came per corner cannot say so, and every coincident vertex is one.
  const Index merged = weld_exact_duplicates(positions, triangles, /*keep_pinches=*/!per_corner);
  // Per-corner loads merge every corner; what a user wants to know is how many of the file's own
  // vertices were duplicates (for OBJ, its repeated `v` positions; for STL every corner counts).
  out.welded_vertices = repeated_obj_positions != kInvalid ? repeated_obj_positions : merged;
  out.mesh = Mesh(positions, triangles);
  return out;
}

const RegisterPlugin kAssimpReader{
    MeshReader{"assimp", {"obj", "ply", "stl", "off", "gltf", "glb", "fbx", "dae"}, read_with_assimp}};

}  // namespace

}  // namespace genusmap::io
