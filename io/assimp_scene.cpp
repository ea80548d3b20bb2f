// Assimp's import of a mesh file (see assimp_scene.h).
#include "assimp_scene.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include <assimp/BaseImporter.h>
#include <assimp/fast_atof.h>
#include <assimp/importerdesc.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/DefaultLogger.hpp>
#include <assimp/Importer.hpp>
#include <assimp/LogStream.hpp>

#include "errors.h"
#include "files.h"
#include "mesh_io.h"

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
    // The glTF loader drops faces with out-of-range indices with only a warning.
    const std::string text = message;
    const bool repaired = text.find("out of range") != std::string::npos ||
                          text.find("out-of-range") != std::string::npos ||
                          text.find("overflow") != std::string::npos;
    if (repaired && tls_errors && tls_errors->empty()) *tls_errors = text;
  }
};

void install_error_collector() {
  static std::once_flag once;
  std::call_once(once, [] {
    Assimp::DefaultLogger::create(nullptr, Assimp::Logger::NORMAL, 0);
    Assimp::DefaultLogger::get()->attachStream(new ErrorCollector,
                                               Assimp::Logger::Err | Assimp::Logger::Warn);
  });
}

std::string strip_log_prefix(std::string message) {
  // "Error, T0: OFF: ..." -> "OFF: ..."
  if (const auto colon = message.find(": ");
      (message.rfind("Error", 0) == 0 || message.rfind("Warn", 0) == 0) && colon != std::string::npos)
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

}  // namespace

std::vector<std::array<float, 3>> obj_file_vertices(const std::filesystem::path& path) {
  const std::string text = file_bytes(path);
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

namespace {

/// The defect of the scene's non-finite vertex `v`, under the name a user finds it by in the file:
/// Assimp numbers an OBJ's and an STL's vertices per face corner.
std::string nonfinite_vertex(const std::filesystem::path& path, std::size_t v) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") {
    const auto file = obj_file_vertices(path);
    for (std::size_t k = 0; k < file.size(); ++k)
      if (!std::isfinite(file[k][0]) || !std::isfinite(file[k][1]) || !std::isfinite(file[k][2]))
        return "vertex " + std::to_string(k + 1) +
               " (counting v lines from 1) has a NaN or infinite coordinate";
  }
  if (ext == ".stl") return "triangle " + std::to_string(v / 3) + " has a NaN or infinite coordinate";
  return "vertex " + std::to_string(v) + " has a NaN or infinite coordinate";
}

/// Leaves the importer only the loaders of this file's extension. Assimp otherwise offers a file
/// that its loader refuses to every other loader by content, so an .obj holding some other format's
/// bytes could reach any of Assimp's seventy loaders, most of which genusmap never means to run.
void keep_loaders_for(Assimp::Importer& importer, const std::string& extension) {
  std::vector<Assimp::BaseImporter*> others;
  for (std::size_t i = 0; i < importer.GetImporterCount(); ++i) {
    const aiImporterDesc* desc = importer.GetImporterInfo(i);
    std::istringstream names(desc && desc->mFileExtensions ? desc->mFileExtensions : "");
    bool ours = false;
    for (std::string name; names >> name;) ours = ours || name == extension;
    if (!ours) others.push_back(importer.GetImporter(i));
  }
  for (Assimp::BaseImporter* loader : others)
    if (importer.UnregisterLoader(loader) == aiReturn_SUCCESS)
      delete loader;  // unregistering does not free it
}

/// Assimp's reason for refusing a file, in the words of genusmap's other messages where Assimp
/// speaks of its own data structures.
std::string assimp_error(const std::filesystem::path& path, std::string error) {
  // Assimp catches its own allocation failures and reports only the exception's name.
  if (error.find("bad_alloc") != std::string::npos)
    return "cannot read: out of memory (the file declares more data than it holds, or more than this machine "
           "can load)";
  if (error.find("No suitable reader found") != std::string::npos)
    return "cannot read: not a valid " + path.extension().string() +
           " file (no reader recognises its contents)";
  if (error.find("contains no faces") != std::string::npos) return "has no faces";
  if (error.find("exceeds size of actual data") != std::string::npos)
    return "truncated: the glTF buffer declares more bytes than the file holds";
  // "Validation failed: aiMesh::mFaces[3]::mIndices[2] is out of range"
  if (const auto at = error.find("aiMesh::mFaces[");
      at != std::string::npos && error.find("out of range") != std::string::npos) {
    const auto end = error.find(']', at);
    return "corrupt: face " + error.substr(at + 15, end - at - 15) + " refers to a vertex index out of range";
  }
  while (!error.empty() && (error.back() == '\n' || error.back() == ' ')) error.pop_back();
  return "cannot read: " + error;
}

/// The texture of `type` at slot 0 into `out` (path resolved against the mesh file's folder, or the
/// embedded image's bytes). False when the material has none of that type or Assimp's copy of it
/// cannot be carried (raw texels, an image neither PNG nor JPEG, a UV set beyond the second).
bool read_texture(const std::filesystem::path& path, const aiScene& scene, const aiMaterial& material,
                  aiTextureType type, SurfaceMaterial& out) {
  aiString file;
  if (material.GetTexture(type, 0, &file) != aiReturn_SUCCESS || file.length == 0) return false;
  int uv_set = 0;
  if (material.Get(AI_MATKEY_UVWSRC(type, 0), uv_set) != aiReturn_SUCCESS) uv_set = 0;
  if (uv_set < 0 || uv_set > 1) return false;
  const std::string name(file.data, file.length);
  // "*N" names scene.mTextures[N]; FBX matches embedded images by file name.
  if (const aiTexture* embedded = scene.GetEmbeddedTexture(name.c_str())) {
    if (embedded->mHeight != 0 || !embedded->pcData || embedded->mWidth < 4) return false;
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(embedded->pcData);
    // By the image's signature: the format hint is only a guess from a file name or MIME type.
    const bool png = bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G';
    const bool jpeg = bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
    if (!png && !jpeg) return false;
    out.texture_bytes.assign(bytes, bytes + embedded->mWidth);
    out.texture_mime = png ? "image/png" : "image/jpeg";
  } else if (name[0] == '*') {
    return false;  // refers to an embedded texture the file does not have
  } else {
    std::string relative = name;
    std::replace(relative.begin(), relative.end(), '\\', '/');  // paths written on Windows
    std::error_code ignored;
    const std::filesystem::path folder = std::filesystem::absolute(path, ignored).parent_path();
    out.texture_path = (folder / std::filesystem::path(relative)).lexically_normal().string();
  }
  out.texture_uv_set = uv_set;
  return true;
}

bool has_faces(const aiMesh& mesh) {
  for (unsigned f = 0; f < mesh.mNumFaces; ++f)
    if (mesh.mFaces[f].mNumIndices >= 3) return true;
  return false;
}

/// The material as genusmap carries it, or nothing for one of Assimp's stand-ins for a file
/// without materials: the one named AI_DEFAULT_MATERIAL_NAME (the OBJ, STL, FBX loaders, and Assimp
/// for a scene without materials), or an unnamed one without a texture (the OFF loader's grey, the
/// PLY loader's white). In glTF, where materials need no name, only the loader's default counts:
/// unnamed, white and untextured, it draws as no material at all.
std::optional<SurfaceMaterial> file_material(const std::filesystem::path& path, const aiScene& scene,
                                             const aiMaterial& material) {
  SurfaceMaterial to;
  aiString name;
  if (material.Get(AI_MATKEY_NAME, name) == aiReturn_SUCCESS) to.name.assign(name.data, name.length);
  if (to.name == AI_DEFAULT_MATERIAL_NAME) return std::nullopt;
  aiColor4D color(1, 1, 1, 1);
  if (material.Get(AI_MATKEY_BASE_COLOR, color) != aiReturn_SUCCESS &&
      material.Get(AI_MATKEY_COLOR_DIFFUSE, color) == aiReturn_SUCCESS) {
    // A diffuse colour is RGB (OBJ's Kd): its alpha is the material's opacity (OBJ's d).
    float opacity = 1;
    color.a = material.Get(AI_MATKEY_OPACITY, opacity) == aiReturn_SUCCESS ? opacity : 1.0f;
  }
  to.base_color = {double(color.r), double(color.g), double(color.b), double(color.a)};
  for (double& channel : to.base_color)
    channel = std::isfinite(channel) ? std::clamp(channel, 0.0, 1.0) : 1.0;
  if (!read_texture(path, scene, material, aiTextureType_BASE_COLOR, to))
    read_texture(path, scene, material, aiTextureType_DIFFUSE, to);
  const std::string ext = lower_extension(path);
  const bool gltf = ext == ".gltf" || ext == ".glb";
  if (to.name.empty() && !to.has_texture() && (!gltf || to.base_color == std::array<double, 4>{1, 1, 1, 1}))
    return std::nullopt;
  return to;
}

/// The material of the scene's first face-bearing mesh, and how many other materials faces use,
/// read before the post-processing steps remove materials and merge meshes.
void read_material(const std::filesystem::path& path, const aiScene& scene, SceneArrays& out) {
  std::vector<unsigned> used;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[m];
    if (!has_faces(mesh) || mesh.mMaterialIndex >= scene.mNumMaterials) continue;
    if (std::find(used.begin(), used.end(), mesh.mMaterialIndex) == used.end())
      used.push_back(mesh.mMaterialIndex);
  }
  if (used.empty()) return;
  for (std::size_t k = 1; k < used.size(); ++k)
    out.materials_dropped += file_material(path, scene, *scene.mMaterials[used[k]]).has_value();
  if (auto material = file_material(path, scene, *scene.mMaterials[used[0]])) {
    out.has_material = true;
    out.material = std::move(*material);
  }
}

/// UV sets 0 and 1 and colour set 0 of every mesh, per vertex, in the order of `out.positions`.
void read_vertex_attributes(const aiScene& scene, SceneArrays& out) {
  const std::size_t n = out.positions.size() / 3;
  for (unsigned set = 0; set < 2; ++set) {
    bool any = false;
    for (unsigned m = 0; m < scene.mNumMeshes; ++m) any = any || scene.mMeshes[m]->HasTextureCoords(set);
    if (!any) continue;
    std::vector<float>& uv = out.uv[set];
    uv.reserve(2 * n);
    for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
      const aiMesh& mesh = *scene.mMeshes[m];
      for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
        const aiVector3D t = mesh.HasTextureCoords(set) ? mesh.mTextureCoords[set][v] : aiVector3D(0, 0, 0);
        uv.insert(uv.end(), {t.x, t.y});
      }
    }
  }
  bool any = false;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) any = any || scene.mMeshes[m]->HasVertexColors(0);
  if (!any) return;
  out.color.reserve(4 * n);
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[m];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiColor4D c = mesh.HasVertexColors(0) ? mesh.mColors[0][v] : aiColor4D(1, 1, 1, 1);
      out.color.insert(out.color.end(), {c.r, c.g, c.b, c.a});
    }
  }
}

}  // namespace

SceneArrays import_scene(const std::filesystem::path& path) {
  install_error_collector();
  std::string logged_error;
  tls_errors = &logged_error;
  struct Reset {
    ~Reset() { tls_errors = nullptr; }
  } reset;

  Assimp::Importer importer;
  keep_loaders_for(importer, lower_extension(path).substr(1));
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                                          aiComponent_TEXTURES | aiComponent_LIGHTS |
                                                          aiComponent_CAMERAS | aiComponent_MATERIALS);
  const unsigned flags = aiProcess_Triangulate | aiProcess_RemoveComponent | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure;
  // The file is loaded and validated first, its material read, and then the steps run exactly as
  // ReadFile(path, flags) would run them (Assimp's ReadFile validates, preprocesses and applies the
  // other steps in this order). They remove the materials, so that meshes merge as they always
  // have: keeping them would regroup a multi-material file's faces by material.
  SceneArrays out;
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_ValidateDataStructure);
  if (scene && !(scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    read_material(path, *scene, out);
    scene = importer.ApplyPostProcessing(flags & ~unsigned(aiProcess_ValidateDataStructure));
  }
  if (!scene) throw IoError(file_message(path, assimp_error(path, importer.GetErrorString())));
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)
    throw IoError(file_message(path, "cannot read: the file is incomplete"));
  if (!logged_error.empty()) {
    // "Some faces had out-of-range indices. Those faces were dropped." (glTF)
    const bool dropped = logged_error.find("out-of-range") != std::string::npos;
    throw IoError(file_message(path, dropped ? "corrupt: some faces refer to vertex indices out of range"
                                             : "corrupt: " + strip_log_prefix(logged_error)));
  }

  // Formats without a shared vertex list come with one vertex per corner; the exact-position weld
  // rebuilds the shared vertices.
  out.per_corner = scene->mNumMeshes > 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    out.per_corner = out.per_corner && scene->mMeshes[m]->mNumVertices == 3 * scene->mMeshes[m]->mNumFaces;

  std::vector<double>& positions = out.positions;
  std::vector<Index>& triangles = out.triangles;
  std::size_t total_vertices = 0, total_faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    total_vertices += scene->mMeshes[m]->mNumVertices;
    total_faces += scene->mMeshes[m]->mNumFaces;
  }
  positions.reserve(3 * total_vertices);
  triangles.reserve(3 * total_faces);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const Index base = static_cast<Index>(positions.size() / 3);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw IoError(file_message(path, nonfinite_vertex(path, base + v)));
      positions.insert(positions.end(), {double(p.x), double(p.y), double(p.z)});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) {
        ++out.skipped_primitives;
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
  read_vertex_attributes(*scene, out);
  return out;
}

}  // namespace genusmap::io
