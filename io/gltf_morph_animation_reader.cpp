// Reading back an animated glTF morph (see gltf_morph_animation_reader.h).
#include "gltf_morph_animation_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>

#include "tinygltf.h"

#include "errors.h"
#include "gltf_loader.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

/// RFC 3986 percent-decoding of a URI path ("%20" -> ' '); a malformed escape is kept as it is.
std::string decoded_uri(const std::string& uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

/// A vertex attribute of the primitive (`width` per vertex; COLOR_0 may be VEC3, alpha 1 then),
/// empty when absent. \throw IoError when its count or type does not fit.
std::vector<double> read_attribute(const tinygltf::Model& model, const std::map<std::string, int>& attributes,
                                   const std::string& name, std::size_t width, std::size_t vertices,
                                   const std::filesystem::path& path) {
  const auto it = attributes.find(name);
  if (it == attributes.end()) return {};
  std::vector<double> values = read_gltf_accessor(model, it->second, path);
  const std::size_t components = std::size_t(
      tinygltf::GetNumComponentsInType(std::uint32_t(model.accessors[std::size_t(it->second)].type)));
  if (components * vertices != values.size() || (components != width && !(width == 4 && components == 3)))
    invalid_gltf(path, name + " does not match the vertices in number or type");
  if (components == 3) {
    std::vector<double> rgba(4 * vertices, 1.0);
    for (std::size_t v = 0; v < vertices; ++v)
      std::copy_n(values.begin() + std::ptrdiff_t(3 * v), 3, rgba.begin() + std::ptrdiff_t(4 * v));
    values = std::move(rgba);
  }
  if (!std::all_of(values.begin(), values.end(), [](double x) { return std::isfinite(x); }))
    invalid_gltf(path, name + " holds NaN or infinite values");
  return values;
}

/// Material `index` of the file as write_morph_animation_gltf() writes one: name, base colour
/// factor, base-colour texture (its bufferView's bytes, or its URI resolved against the file's
/// folder). `embedded` is set when the texture lies in the file.
SurfaceMaterial read_material(const tinygltf::Model& model, int index, const std::filesystem::path& path,
                              bool& embedded) {
  if (index < 0 || std::size_t(index) >= model.materials.size())
    invalid_gltf(path, "material index out of range");
  const tinygltf::Material& m = model.materials[std::size_t(index)];
  SurfaceMaterial material;
  material.name = m.name;
  const auto& factor = m.pbrMetallicRoughness.baseColorFactor;
  if (factor.size() == 4)
    for (std::size_t k = 0; k < 4; ++k) material.base_color[k] = factor[k];
  const int t = m.pbrMetallicRoughness.baseColorTexture.index;
  if (t < 0) return material;
  if (std::size_t(t) >= model.textures.size()) invalid_gltf(path, "texture index out of range");
  material.texture_uv_set = m.pbrMetallicRoughness.baseColorTexture.texCoord == 1 ? 1 : 0;
  const int source = model.textures[std::size_t(t)].source;
  if (source < 0 || std::size_t(source) >= model.images.size())
    invalid_gltf(path, "image index out of range");
  const tinygltf::Image& image = model.images[std::size_t(source)];
  if (image.bufferView >= 0) {
    if (std::size_t(image.bufferView) >= model.bufferViews.size())
      invalid_gltf(path, "bufferView out of range");
    const tinygltf::BufferView& view = model.bufferViews[std::size_t(image.bufferView)];
    if (view.buffer < 0 || std::size_t(view.buffer) >= model.buffers.size())
      invalid_gltf(path, "buffer out of range");
    const auto& buffer = model.buffers[std::size_t(view.buffer)].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset)
      invalid_gltf(path, "an image's bufferView lies outside its buffer");
    material.texture_bytes.assign(buffer.begin() + std::ptrdiff_t(view.byteOffset),
                                  buffer.begin() + std::ptrdiff_t(view.byteOffset + view.byteLength));
    material.texture_mime = image.mimeType;
    embedded = true;
  } else if (!image.uri.empty() && image.uri.rfind("data:", 0) != 0) {
    const std::filesystem::path folder =
        path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    material.texture_path =
        std::filesystem::absolute(folder / decoded_uri(image.uri)).lexically_normal().string();
  }
  return material;
}

/// The file's materials in MorphAnimation's terms: with KHR_materials_variants, the materials its
/// "source" and "target" variants map `primitive` to; without, the primitive's material, the
/// target's when its texture reads TEXCOORD_1 (a target-only file), else the source's.
MorphMaterials read_materials(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                              const std::filesystem::path& path) {
  MorphMaterials materials;
  bool embedded = false;
  const std::string name = "KHR_materials_variants";
  const auto root = model.extensions.find(name);
  const auto mine = primitive.extensions.find(name);
  if (root != model.extensions.end() && mine != primitive.extensions.end()) {
    const tinygltf::Value& variants = root->second.Get("variants");
    const tinygltf::Value& mappings = mine->second.Get("mappings");
    for (std::size_t i = 0; mappings.IsArray() && i < mappings.ArrayLen(); ++i) {
      const tinygltf::Value& mapping = mappings.Get(int(i));
      const int material = mapping.Get("material").IsInt() ? mapping.Get("material").Get<int>() : -1;
      const tinygltf::Value& list = mapping.Get("variants");
      for (std::size_t j = 0; list.IsArray() && j < list.ArrayLen(); ++j) {
        if (!list.Get(int(j)).IsInt()) continue;
        const int v = list.Get(int(j)).Get<int>();
        if (v < 0 || !variants.IsArray() || std::size_t(v) >= variants.ArrayLen()) continue;
        const tinygltf::Value& variant_name = variants.Get(v).Get("name");
        if (!variant_name.IsString()) continue;
        if (variant_name.Get<std::string>() == "source" && !materials.has_source) {
          materials.source = read_material(model, material, path, embedded);
          materials.has_source = true;
        } else if (variant_name.Get<std::string>() == "target" && !materials.has_target) {
          materials.target = read_material(model, material, path, embedded);
          materials.has_target = true;
        }
      }
    }
  } else if (primitive.material >= 0) {
    SurfaceMaterial material = read_material(model, primitive.material, path, embedded);
    if (material.has_texture() && material.texture_uv_set == 1) {
      materials.target = std::move(material);
      materials.has_target = true;
    } else {
      materials.source = std::move(material);
      materials.has_source = true;
    }
  }
  materials.embed_textures = embedded;
  return materials;
}

}  // namespace

std::optional<MorphAnimation> read_morph_animation_gltf(const std::filesystem::path& path) {
  // `genusmap morph --quantize` / `--compress meshopt` files are for clients; refining one would
  // refine integers already rounded, so the plain file is asked for. Read before tinygltf, which
  // takes meshopt's fallback buffer for the GLB's binary chunk.
  for (const std::string& extension : gltf_extensions_used(path))
    if (extension == "KHR_mesh_quantization" || extension == "EXT_meshopt_compression")
      throw IoError(file_message(path, "a compact morph GLB (" + extension +
                                           ") is not refined: refine the file genusmap morph writes without "
                                           "--quantize and --compress"));
  const tinygltf::Model model = load_gltf_model(path);
  const bool morphs = std::any_of(model.meshes.begin(), model.meshes.end(), [](const tinygltf::Mesh& m) {
    return std::any_of(m.primitives.begin(), m.primitives.end(),
                       [](const tinygltf::Primitive& p) { return !p.targets.empty(); });
  });
  if (model.animations.empty() && !morphs) return std::nullopt;  // a static scene
  auto not_ours = [&](const std::string& defect) {
    throw IoError(file_message(path, "not a genusmap morph animation (" + defect +
                                         "); animated glTF is read only as genusmap morph writes it"));
  };
  if (model.animations.size() != 1) not_ours(std::to_string(model.animations.size()) + " animations");
  const tinygltf::Animation& gltf_animation = model.animations[0];
  if (gltf_animation.samplers.empty() || gltf_animation.samplers[0].interpolation != "LINEAR")
    not_ours("no LINEAR weights curve first");

  MorphAnimation animation;
  animation.name = gltf_animation.name.empty() ? "morph" : gltf_animation.name;
  animation.times = read_gltf_accessor(model, gltf_animation.samplers[0].input, path);
  animation.weights = read_gltf_accessor(model, gltf_animation.samplers[0].output, path);
  if (animation.times.empty() || animation.weights.size() != animation.times.size())
    not_ours("the weights curve has not one weight per keyframe");
  const std::size_t keys = animation.times.size();
  // What write_morph_animation_gltf() requires of a morph, refused here as a defect of this file:
  // `genusmap refine` writes what it read, and would otherwise blame the file it writes.
  for (std::size_t k = 0; k < keys; ++k)
    if (!std::isfinite(animation.times[k]) || animation.times[k] < 0 ||
        (k > 0 && !(animation.times[k] > animation.times[k - 1])))
      invalid_gltf(path, "animation keyframe times are not finite, non-negative and strictly increasing");
  for (const double weight : animation.weights)
    if (!(weight >= 0 && weight <= 1)) not_ours("a morph weight outside [0, 1]");

  // "fixed", "keyframe_K" or "keyframes_A_B", as write_morph_animation_gltf() names the parts.
  auto keyframes_of = [&](const std::string& name) -> std::optional<std::pair<std::size_t, std::size_t>> {
    unsigned long a = 0, b = 0;
    int used = 0;
    if (std::sscanf(name.c_str(), "keyframes_%lu_%lu%n", &a, &b, &used) == 2 &&
        std::size_t(used) == name.size())
      return std::make_pair(std::size_t(a), std::size_t(b));
    if (std::sscanf(name.c_str(), "keyframe_%lu%n", &a, &used) == 1 && std::size_t(used) == name.size())
      return std::make_pair(std::size_t(a), std::size_t(a));
    return std::nullopt;
  };
  if (model.scenes.empty()) not_ours("no scene");
  const int scene = model.defaultScene >= 0 && std::size_t(model.defaultScene) < model.scenes.size()
                        ? model.defaultScene
                        : 0;
  bool have_fixed = false, have_materials = false;
  for (int n : model.scenes[scene].nodes) {
    if (n < 0 || std::size_t(n) >= model.nodes.size()) invalid_gltf(path, "node index out of range");
    const tinygltf::Node& node = model.nodes[n];
    if (node.mesh < 0 || std::size_t(node.mesh) >= model.meshes.size())
      not_ours("node '" + node.name + "' has no mesh");
    if (!node.children.empty() || node.matrix.size() == 16 || !node.translation.empty() ||
        !node.rotation.empty())
      not_ours("node '" + node.name + "' is transformed");
    const tinygltf::Mesh& mesh = model.meshes[node.mesh];
    if (mesh.primitives.size() != 1) not_ours("mesh '" + mesh.name + "' has not one primitive");
    const tinygltf::Primitive& primitive = mesh.primitives[0];
    const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES || primitive.indices < 0 || primitive.targets.size() != 1)
      not_ours("mesh '" + mesh.name + "' is not indexed triangles with one morph target");
    const auto position = primitive.attributes.find("POSITION");
    const auto delta = primitive.targets[0].find("POSITION");
    if (position == primitive.attributes.end() || delta == primitive.targets[0].end())
      not_ours("mesh '" + mesh.name + "' has no POSITION or no POSITION target");

    MorphPart part;
    part.base = read_gltf_accessor(model, position->second, path);
    const std::vector<double> d = read_gltf_accessor(model, delta->second, path);
    if (model.accessors[position->second].type != TINYGLTF_TYPE_VEC3 || d.size() != part.base.size())
      invalid_gltf(path, "mesh '" + mesh.name + "': POSITION and its morph target do not match");
    part.target.resize(part.base.size());
    for (std::size_t i = 0; i < d.size(); ++i) part.target[i] = double(float(part.base[i]) + float(d[i]));
    auto finite = [](const std::vector<double>& values) {
      return std::all_of(values.begin(), values.end(), [](double x) { return std::isfinite(x); });
    };
    if (!finite(part.base) || !finite(part.target))
      invalid_gltf(path, "mesh '" + mesh.name + "': NaN or infinite positions at weight 0 or 1");
    const std::size_t count = part.base.size() / 3;
    part.uv_source = read_attribute(model, primitive.attributes, "TEXCOORD_0", 2, count, path);
    part.uv_target = read_attribute(model, primitive.attributes, "TEXCOORD_1", 2, count, path);
    part.color_base = read_attribute(model, primitive.attributes, "COLOR_0", 4, count, path);
    if (!part.color_base.empty()) {
      const std::vector<double> color_delta =
          read_attribute(model, primitive.targets[0], "COLOR_0", 4, count, path);
      if (!color_delta.empty()) {
        part.color_target.resize(color_delta.size());
        for (std::size_t i = 0; i < color_delta.size(); ++i)
          part.color_target[i] = double(float(part.color_base[i]) + float(color_delta[i]));
      }
    }
    if (!have_materials && primitive.material >= 0) {
      animation.materials = read_materials(model, primitive, path);
      have_materials = true;
    }
    const std::vector<double> indices = read_gltf_accessor(model, primitive.indices, path);
    if (indices.size() % 3)
      invalid_gltf(path, "mesh '" + mesh.name + "': index count is not a multiple of 3");
    const std::size_t vertices = part.base.size() / 3;
    for (double i : indices) {
      if (!(i >= 0 && i < double(vertices))) invalid_gltf(path, "a vertex index is out of range");
      part.triangles.push_back(Index(i));
    }
    if (node.name == "fixed" && !have_fixed) {
      animation.fixed = std::move(part);
      have_fixed = true;
    } else if (const auto k = keyframes_of(node.name); k && k->first <= k->second && k->second < keys) {
      part.first = k->first;
      part.last = k->second;
      animation.parts.push_back(std::move(part));
    } else {
      not_ours("node '" + node.name + "' is no morph part");
    }
  }
  const bool triangles = !animation.fixed.triangles.empty() ||
                         std::any_of(animation.parts.begin(), animation.parts.end(),
                                     [](const MorphPart& part) { return !part.triangles.empty(); });
  if (!triangles) not_ours("no triangles");
  return animation;
}

}  // namespace genusmap::io
