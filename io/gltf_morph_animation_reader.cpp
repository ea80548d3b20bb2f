// Reading back an animated glTF morph (see gltf_morph_animation_reader.h).
#include "gltf_morph_animation_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include <tiny_gltf.h>

#include "errors.h"
#include "gltf_loader.h"
#include "mesh_io.h"

namespace genusmap::io {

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
  bool have_fixed = false;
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
