// The test suite's glTF animation player (see gltf_player.h).
#include "gltf_player.h"

#include <algorithm>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "errors.h"
#include "gltf_loader.h"
#include "mesh_io.h"
#include "tinygltf.h"

namespace genusmap::io {

namespace {

/// A channel's value at `time`: the first key's before the first key, the last one's after the last
/// key, STEP holds a key until the next, LINEAR interpolates (spherically for rotations).
std::vector<double> sample(const std::vector<double>& input, const std::vector<double>& output,
                           std::size_t width, const std::string& interpolation, bool rotation, double time) {
  const std::size_t keys = input.size();
  auto key = [&](std::size_t i) {
    return std::vector<double>(output.begin() + i * width, output.begin() + (i + 1) * width);
  };
  if (time <= input.front()) return key(0);
  if (time >= input.back()) return key(keys - 1);
  const std::size_t i = std::size_t(std::upper_bound(input.begin(), input.end(), time) - input.begin()) - 1;
  if (interpolation == "STEP") return key(i);
  const double u = (time - input[i]) / (input[i + 1] - input[i]);
  std::vector<double> a = key(i), b = key(i + 1);
  if (rotation) {
    // glTF stores x, y, z, w; Eigen's constructor takes w first.
    const Eigen::Quaterniond qa(a[3], a[0], a[1], a[2]), qb(b[3], b[0], b[1], b[2]);
    const Eigen::Quaterniond q = qa.normalized().slerp(u, qb.normalized()).normalized();
    return {q.x(), q.y(), q.z(), q.w()};
  }
  for (std::size_t k = 0; k < width; ++k) a[k] += u * (b[k] - a[k]);
  return a;
}

/// What animation 0 sets on one node at the time played.
struct AnimatedNode {
  std::optional<Eigen::Vector3d> translation, scale;
  std::optional<Eigen::Quaterniond> rotation;
  std::optional<std::vector<double>> weights;
};

std::vector<AnimatedNode> sample_animation(const tinygltf::Model& model, double time,
                                           const std::filesystem::path& path) {
  std::vector<AnimatedNode> nodes(model.nodes.size());
  if (model.animations.empty()) return nodes;
  const tinygltf::Animation& animation = model.animations[0];
  for (const tinygltf::AnimationChannel& channel : animation.channels) {
    const std::string& target = channel.target_path;
    if (target != "translation" && target != "rotation" && target != "scale" && target != "weights")
      continue;  // another extension's target (KHR_animation_pointer): nothing of the surface
    if (channel.target_node < 0) continue;
    if (std::size_t(channel.target_node) >= nodes.size())
      invalid_gltf(path, "animation channel node out of range");
    if (channel.sampler < 0 || std::size_t(channel.sampler) >= animation.samplers.size())
      invalid_gltf(path, "animation channel sampler out of range");
    const tinygltf::AnimationSampler& sampler = animation.samplers[channel.sampler];
    if (sampler.interpolation == "CUBICSPLINE")
      throw IoError(file_message(path, "CUBICSPLINE animation is not supported (only LINEAR and STEP)"));
    if (sampler.interpolation != "LINEAR" && sampler.interpolation != "STEP")
      invalid_gltf(path, "unknown animation interpolation '" + sampler.interpolation + "'");
    const std::vector<double> input = read_gltf_accessor(model, sampler.input, path);
    const std::vector<double> output = read_gltf_accessor(model, sampler.output, path);
    if (input.empty()) invalid_gltf(path, "an animation sampler has no keyframes");
    for (std::size_t i = 1; i < input.size(); ++i)
      if (!(input[i] > input[i - 1]))
        invalid_gltf(path, "animation keyframe times are not strictly increasing");
    const std::size_t width = target == "weights"    ? output.size() / input.size()
                              : target == "rotation" ? 4
                                                     : 3;
    if (width == 0 || output.size() != width * input.size())
      invalid_gltf(path, "animation sampler output does not match its keyframes in number");
    std::vector<double> v = sample(input, output, width, sampler.interpolation, target == "rotation", time);
    AnimatedNode& node = nodes[channel.target_node];
    if (target == "translation") node.translation = Eigen::Vector3d(v[0], v[1], v[2]);
    if (target == "scale") node.scale = Eigen::Vector3d(v[0], v[1], v[2]);
    if (target == "rotation") node.rotation = Eigen::Quaterniond(v[3], v[0], v[1], v[2]);
    if (target == "weights") node.weights = std::move(v);
  }
  return nodes;
}

/// The node's transform relative to its parent: its matrix, or T * R * S with animated values
/// taking the place of the stored ones.
Eigen::Matrix4d local_transform(const tinygltf::Node& node, const AnimatedNode& animated) {
  const bool animated_trs = animated.translation || animated.rotation || animated.scale;
  if (node.matrix.size() == 16 && !animated_trs) return Eigen::Map<const Eigen::Matrix4d>(node.matrix.data());
  auto vec3 = [](const std::vector<double>& v, double fallback) {
    return v.size() == 3 ? Eigen::Vector3d(v[0], v[1], v[2]) : Eigen::Vector3d::Constant(fallback);
  };
  const Eigen::Vector3d t = animated.translation.value_or(vec3(node.translation, 0));
  const Eigen::Vector3d s = animated.scale.value_or(vec3(node.scale, 1));
  Eigen::Quaterniond r = Eigen::Quaterniond::Identity();
  if (node.rotation.size() == 4)
    r = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
  if (animated.rotation) r = *animated.rotation;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r.normalized().toRotationMatrix() * s.asDiagonal();
  m.topRightCorner<3, 1>() = t;
  return m;
}

/// Appends a primitive's triangles, morphed by `weights` and moved by `world`, to the surface.
void append_primitive(const tinygltf::Model& model, const tinygltf::Primitive& primitive,
                      const std::vector<double>& weights, const Eigen::Matrix4d& world,
                      PlayedSurface& surface, const std::filesystem::path& path) {
  const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;  // absent: triangles
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
      mode != TINYGLTF_MODE_TRIANGLE_FAN)
    return;  // points and lines (genusmap's loops) are no part of the surface
  const auto position = primitive.attributes.find("POSITION");
  if (position == primitive.attributes.end()) return;
  std::vector<double> p = read_gltf_accessor(model, position->second, path);
  if (model.accessors[position->second].type != TINYGLTF_TYPE_VEC3)
    invalid_gltf(path, "POSITION is not VEC3");
  for (std::size_t i = 0; i < primitive.targets.size() && i < weights.size(); ++i) {
    const auto delta = primitive.targets[i].find("POSITION");
    if (delta == primitive.targets[i].end() || weights[i] == 0) continue;
    const std::vector<double> d = read_gltf_accessor(model, delta->second, path);
    if (d.size() != p.size())
      invalid_gltf(path, "a morph target's POSITION does not match the base in number");
    for (std::size_t k = 0; k < p.size(); ++k) p[k] += weights[i] * d[k];
  }

  const std::size_t count = p.size() / 3;
  std::vector<Index> order;
  if (primitive.indices >= 0) {
    const std::vector<double> indices =
        read_gltf_accessor(model, primitive.indices, path);  // checks the index
    const tinygltf::Accessor& accessor = model.accessors[primitive.indices];
    if (accessor.type != TINYGLTF_TYPE_SCALAR || accessor.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
        accessor.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
      invalid_gltf(path, "indices are not scalar integers");
    for (double i : indices) {
      if (i < 0 || i >= double(count)) invalid_gltf(path, "a vertex index is out of range");
      order.push_back(Index(i));
    }
  } else {
    order.resize(count);
    for (std::size_t i = 0; i < count; ++i) order[i] = Index(i);
  }

  const Index first = Index(surface.positions.size() / 3);
  for (std::size_t v = 0; v < count; ++v) {
    const Eigen::Vector3d w =
        world.topLeftCorner<3, 3>() * Eigen::Vector3d(p[3 * v], p[3 * v + 1], p[3 * v + 2]) +
        world.topRightCorner<3, 1>();
    surface.positions.insert(surface.positions.end(), {w.x(), w.y(), w.z()});
  }
  auto triangle = [&](Index a, Index b, Index c) {
    surface.triangles.insert(surface.triangles.end(), {first + a, first + b, first + c});
  };
  if (mode == TINYGLTF_MODE_TRIANGLES)
    for (std::size_t i = 0; i + 2 < order.size(); i += 3) triangle(order[i], order[i + 1], order[i + 2]);
  else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP)  // every other triangle flipped to keep the winding
    for (std::size_t i = 0; i + 2 < order.size(); ++i)
      i % 2 ? triangle(order[i + 1], order[i], order[i + 2]) : triangle(order[i], order[i + 1], order[i + 2]);
  else
    for (std::size_t i = 1; i + 1 < order.size(); ++i) triangle(order[0], order[i], order[i + 1]);
}

}  // namespace

PlayedSurface play_gltf_animation(const std::filesystem::path& path, double time) {
  const tinygltf::Model model = load_gltf_model(path);
  const std::vector<AnimatedNode> animated = sample_animation(model, time, path);

  // The scene's roots: the default scene's, else the first scene's, else every node nobody parents.
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int s = model.defaultScene >= 0 && std::size_t(model.defaultScene) < model.scenes.size()
                      ? model.defaultScene
                      : 0;
    roots = model.scenes[s].nodes;
  } else {
    std::vector<char> child(model.nodes.size(), 0);
    for (const auto& node : model.nodes)
      for (int c : node.children)
        if (c >= 0 && std::size_t(c) < child.size()) child[c] = 1;
    for (std::size_t n = 0; n < model.nodes.size(); ++n)
      if (!child[n]) roots.push_back(int(n));
  }

  PlayedSurface surface;
  std::vector<char> visited(model.nodes.size(), 0);
  std::vector<std::pair<int, Eigen::Matrix4d>> stack;  // depth first; reversed to keep the file's order
  for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.emplace_back(*r, Eigen::Matrix4d::Identity());
  while (!stack.empty()) {
    const auto [n, parent] = stack.back();
    stack.pop_back();
    if (n < 0 || std::size_t(n) >= model.nodes.size()) invalid_gltf(path, "node index out of range");
    if (visited[n])
      invalid_gltf(path, "node " + std::to_string(n) + " has more than one parent or is its own ancestor");
    visited[n] = 1;
    const tinygltf::Node& node = model.nodes[n];
    const Eigen::Matrix4d world = parent * local_transform(node, animated[n]);
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.emplace_back(*c, world);
    if (node.mesh < 0) continue;
    if (std::size_t(node.mesh) >= model.meshes.size()) invalid_gltf(path, "mesh index out of range");
    // A zero scale on some axis, here or on an ancestor, flattens the node: how glTF hides it.
    if (world.topLeftCorner<3, 3>().determinant() == 0) continue;
    const tinygltf::Mesh& mesh = model.meshes[node.mesh];
    const std::size_t targets = mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size();
    std::vector<double> weights = animated[n].weights     ? *animated[n].weights
                                  : !node.weights.empty() ? node.weights
                                                          : mesh.weights;
    weights.resize(targets, 0.0);
    for (const tinygltf::Primitive& primitive : mesh.primitives)
      append_primitive(model, primitive, weights, world, surface, path);
    ++surface.visible_nodes;
  }
  return surface;
}

}  // namespace genusmap::io
