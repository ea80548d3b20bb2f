// Animated glTF export of a morph whose topology changes over time (see
// gltf_morph_animation_writer.h).
//
// Visibility of the keyframe parts is animated with STEP `scale` channels between (1,1,1) and
// (0,0,0): the core spec's "mechanism to animate visibility" (glTF 2.0, node transformations), read
// by three.js, Babylon, Blender and glTFast alike; KHR_node_visibility is not (../shared/notes/gltf.md).
#include "gltf_morph_animation_writer.h"

#include <algorithm>
#include <cmath>

#include <tiny_gltf.h>
#include <Eigen/Core>

#include "errors.h"
#include "files.h"
#include "geometry.h"
#include "gltf_buffer.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

bool all_finite(const std::vector<double>& values) {
  return std::all_of(values.begin(), values.end(), [](double x) { return std::isfinite(x); });
}

/// Throws IoError naming the file and the part when the part's arrays do not fit together.
void check_part(const MorphPart& part, const std::string& name, const std::filesystem::path& path) {
  auto fail = [&](const std::string& defect) {
    throw IoError(file_message(path, "morph part " + name + ": " + defect));
  };
  const std::size_t n = part.base.size() / 3;
  if (part.base.size() % 3) fail("base positions are not 3 per vertex");
  if (part.target.size() != part.base.size())
    fail("target positions do not match the base positions in number");
  if (!part.base_normals.empty() && part.base_normals.size() != part.base.size())
    fail("base normals do not match the vertices in number");
  if (!part.target_normals.empty() && part.target_normals.size() != part.base.size())
    fail("target normals do not match the vertices in number");
  if (part.triangles.size() % 3) fail("triangle indices are not 3 per face");
  for (Index i : part.triangles)
    if (i >= n) fail("a triangle refers to vertex " + std::to_string(i) + " of " + std::to_string(n));
  if (!all_finite(part.base) || !all_finite(part.target) || !all_finite(part.base_normals) ||
      !all_finite(part.target_normals))
    fail("NaN or infinite coordinates");
}

/// Unit normals as stored: `given` normalised, or area-weighted ones of `positions` when `given` is
/// empty. A vertex without a direction (no area around it, a zero normal given) gets (0, 0, 1): the
/// validator requires every NORMAL to be unit.
std::vector<float> unit_normals(const std::vector<double>& given, const std::vector<double>& positions,
                                const std::vector<Index>& triangles) {
  std::vector<double> normals = given.empty() ? vertex_normals(Mesh(positions, triangles)) : given;
  std::vector<float> out(normals.size());
  for (std::size_t v = 0; v < normals.size() / 3; ++v) {
    Eigen::Vector3d n(normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]);
    const double length = n.norm();
    n = length > 0 && std::isfinite(length) ? Eigen::Vector3d(n / length) : Eigen::Vector3d::UnitZ();
    for (int k = 0; k < 3; ++k) out[3 * v + k] = float(n[k]);
  }
  return out;
}

/// Adds the part as a mesh with one morph target (POSITION and NORMAL deltas) and returns its index.
int add_morph_mesh(tinygltf::Model& model, BufferBuilder& builder, const MorphPart& part,
                   const std::string& name, const std::string& target_name, double weight) {
  const std::size_t n = part.base.size() / 3;
  const std::vector<float> normals = unit_normals(part.base_normals, part.base, part.triangles);
  const std::vector<float> target_normals = unit_normals(part.target_normals, part.target, part.triangles);
  // As in gltf_morph_target_writer.cpp: positions are rounded to float once and deltas taken between the
  // rounded values, so base + delta is the rounded target and min/max are of what is stored.
  std::vector<float> positions(3 * n), delta(3 * n), normal_delta(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    positions[i] = float(part.base[i]);
    delta[i] = float(part.target[i]) - positions[i];
    normal_delta[i] = target_normals[i] - normals[i];
  }

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;  // tinygltf's default (-1) is not valid glTF
  primitive.attributes["POSITION"] = builder.add_vec3(positions, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  primitive.attributes["NORMAL"] = builder.add_vec3(normals, TINYGLTF_TARGET_ARRAY_BUFFER, false);
  primitive.indices = builder.add_indices(part.triangles);
  primitive.targets.push_back(
      {{"POSITION", builder.add_vec3(delta, TINYGLTF_TARGET_ARRAY_BUFFER, true)},
       {"NORMAL", builder.add_vec3(normal_delta, TINYGLTF_TARGET_ARRAY_BUFFER, false)}});

  tinygltf::Mesh mesh;
  mesh.name = name;
  mesh.primitives.push_back(primitive);
  mesh.weights = {weight};  // the rest pose, and the weight of clients that ignore node weights
  tinygltf::Value::Array names{tinygltf::Value(target_name)};
  tinygltf::Value::Object extras{{"targetNames", tinygltf::Value(names)}};
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(std::move(mesh));
  return int(model.meshes.size()) - 1;
}

}  // namespace

void write_morph_animation_gltf(const MorphAnimation& animation, const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".glb" && ext != ".gltf")
    throw IoError(file_message(path, "an animated morph is written as glTF: use .glb or .gltf"));
  const std::size_t keys = animation.times.size();
  if (keys == 0) throw IoError(file_message(path, "internal error: the morph has no keyframes"));
  if (animation.weights.size() != keys)
    throw IoError(file_message(path, "internal error: " + std::to_string(keys) + " times but " +
                                         std::to_string(animation.weights.size()) + " weights"));
  auto part_name = [](const MorphPart& part) {
    if (part.first == part.last) return "keyframe_" + std::to_string(part.first);
    std::string name = "keyframes_" + std::to_string(part.first);
    name += "_";
    name += std::to_string(part.last);
    return name;
  };
  for (const MorphPart& part : animation.parts)
    if (part.first > part.last || part.last >= keys)
      throw IoError(file_message(path, "internal error: " + part_name(part) + " lies outside the " +
                                           std::to_string(keys) + " keyframes"));
  // Checked on the stored floats: the validator requires strictly increasing, non-negative times.
  const std::vector<float> times(animation.times.begin(), animation.times.end());
  for (std::size_t k = 0; k < keys; ++k) {
    if (!std::isfinite(animation.times[k]) || times[k] < 0 || (k > 0 && !(times[k] > times[k - 1])))
      throw IoError(file_message(
          path, "internal error: keyframe times must be finite, non-negative and strictly increasing"));
    if (!(animation.weights[k] >= 0 && animation.weights[k] <= 1))
      throw IoError(file_message(path, "internal error: morph weights must lie in [0, 1]"));
  }
  check_part(animation.fixed, "fixed", path);
  for (const MorphPart& part : animation.parts) check_part(part, part_name(part), path);

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "genusmap";  // no version or date: the same morph gives the same bytes
  BufferBuilder builder(model);
  tinygltf::Scene scene;
  // Parts without triangles get no node: a mesh needs a non-empty POSITION accessor, and a node
  // showing nothing would only carry channels.
  auto add_node = [&](const MorphPart& part, const std::string& name) {
    tinygltf::Node node;
    node.name = name;
    node.mesh = add_morph_mesh(model, builder, part, name, animation.name, animation.weights[0]);
    model.nodes.push_back(node);
    scene.nodes.push_back(int(model.nodes.size()) - 1);
    return int(model.nodes.size()) - 1;
  };
  if (!animation.fixed.triangles.empty()) add_node(animation.fixed, "fixed");
  std::vector<std::pair<const MorphPart*, int>> part_nodes;  // (part, node)
  for (const MorphPart& part : animation.parts)
    if (!part.triangles.empty()) {
      const int node = add_node(part, part_name(part));
      if (part.first > 0) model.nodes[node].scale = {0, 0, 0};  // hidden at rest; (1,1,1) is the default
      part_nodes.emplace_back(&part, node);
    }
  if (scene.nodes.empty()) throw IoError(file_message(path, "internal error: the morph has no triangles"));
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  // One LINEAR weights sampler shared by every node's weights channel, so that all parts move
  // together; one STEP scale sampler per part node. Animation accessors get no bufferView
  // target (BUFFER_VIEW_TARGET_OVERRIDE otherwise).
  tinygltf::Animation gltf_animation;
  gltf_animation.name = animation.name;
  const int input = builder.add_scalars(times, /*with_bounds=*/true);  // input min/max are required
  tinygltf::AnimationSampler weights;
  weights.input = input;
  weights.output =
      builder.add_scalars(std::vector<float>(animation.weights.begin(), animation.weights.end()), false);
  weights.interpolation = "LINEAR";
  gltf_animation.samplers.push_back(weights);
  for (int node : scene.nodes) {
    tinygltf::AnimationChannel channel;
    channel.sampler = 0;
    channel.target_node = node;
    channel.target_path = "weights";
    gltf_animation.channels.push_back(channel);
  }
  for (const auto& [part, node] : part_nodes) {
    std::vector<float> scale(3 * keys, 0.0f);
    std::fill(scale.begin() + std::ptrdiff_t(3 * part->first),
              scale.begin() + std::ptrdiff_t(3 * part->last + 3), 1.0f);
    tinygltf::AnimationSampler step;
    step.input = input;
    step.output = builder.add_vec3(scale, /*target=*/0, /*with_bounds=*/false);
    step.interpolation = "STEP";
    gltf_animation.samplers.push_back(step);
    tinygltf::AnimationChannel channel;
    channel.sampler = int(gltf_animation.samplers.size()) - 1;
    channel.target_node = node;
    channel.target_path = "scale";
    gltf_animation.channels.push_back(channel);
  }
  model.animations.push_back(gltf_animation);

  write_atomically(path, [&](const std::filesystem::path& temporary) {
    write_gltf_model(model, temporary, path, ext == ".glb");
  });
}

}  // namespace genusmap::io
