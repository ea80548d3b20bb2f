// Animated glTF export of a morph whose topology changes over time, and a player that evaluates a
// glTF file's own animation at a time (see morph_animation.h).
//
// Visibility of the keyframe parts is animated with STEP `scale` channels between (1,1,1) and
// (0,0,0): the core spec's "mechanism to animate visibility" (glTF 2.0, node transformations), read
// by three.js, Babylon, Blender and glTFast alike; KHR_node_visibility is not (../shared/notes/gltf.md).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>

#include <tiny_gltf.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "errors.h"
#include "geometry.h"
#include "gltf_buffer.h"
#include "mesh_io.h"
#include "morph_animation.h"

namespace genusmap::io {

namespace {

// ------------------------------------------------------------------------------------------------
// Writer

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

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
  // As in gltf_morph_writer.cpp: positions are rounded to float once and deltas taken between the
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

// ------------------------------------------------------------------------------------------------
// Player

/// A file's defect, as the one-line error a user reads.
[[noreturn]] void corrupt(const std::filesystem::path& path, const std::string& defect) {
  throw IoError(file_message(path, "invalid glTF: " + defect));
}

tinygltf::Model load_model(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(file_message(path, "no such file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(file_message(path, std::string("cannot open: ") + std::strerror(errno)));
  const std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(in),
                                         std::istreambuf_iterator<char>()};
  if (bytes.empty()) throw IoError(file_message(path, "the file is empty"));

  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = path.has_parent_path() ? path.parent_path().string() : std::string(".");
  // A GLB is told by its magic, whatever the extension says.
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  bool loaded = false;
  try {
    loaded =
        binary
            ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(bytes.size()), base_dir)
            : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                         unsigned(bytes.size()), base_dir);
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!loaded) corrupt(path, err.empty() ? "cannot parse" : err);
  return model;
}

/// Reads an accessor as doubles, `count x components` of them; normalised integers are mapped to
/// [0, 1] or [-1, 1] as the spec says. Every offset is checked: the bytes are untrusted.
std::vector<double> read_accessor(const tinygltf::Model& model, int index,
                                  const std::filesystem::path& path) {
  if (index < 0 || std::size_t(index) >= model.accessors.size()) corrupt(path, "accessor index out of range");
  const tinygltf::Accessor& accessor = model.accessors[index];
  const std::string where = "accessor " + std::to_string(index);
  if (accessor.sparse.isSparse)
    throw IoError(file_message(path, where + " is sparse, which is not supported"));
  const int components = tinygltf::GetNumComponentsInType(uint32_t(accessor.type));
  const int component_bytes = tinygltf::GetComponentSizeInBytes(uint32_t(accessor.componentType));
  if (components <= 0 || component_bytes <= 0) corrupt(path, where + " has an unknown type");
  // Zero-filled accessors (no bufferView) only make sense with sparse data, refused above.
  if (accessor.bufferView < 0)
    throw IoError(file_message(path, where + " has no bufferView, which is not supported"));
  if (std::size_t(accessor.bufferView) >= model.bufferViews.size())
    corrupt(path, where + ": bufferView out of range");
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  if (view.buffer < 0 || std::size_t(view.buffer) >= model.buffers.size())
    corrupt(path, where + ": buffer out of range");
  const auto& buffer = model.buffers[view.buffer].data;
  if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset)
    corrupt(path, where + ": bufferView outside its buffer");
  const int stride = accessor.ByteStride(view);
  const std::size_t element = std::size_t(components) * component_bytes;
  if (stride <= 0) corrupt(path, where + ": invalid byte stride");
  if (accessor.count > 0) {
    const std::size_t room = view.byteLength;
    if (accessor.byteOffset > room || element > room - accessor.byteOffset ||
        accessor.count - 1 > (room - accessor.byteOffset - element) / std::size_t(stride))
      corrupt(path, where + " reaches outside its bufferView");
  }

  std::vector<double> values(accessor.count * std::size_t(components));  // the count is checked now
  const unsigned char* data = buffer.data() + view.byteOffset + accessor.byteOffset;
  for (std::size_t i = 0; i < accessor.count; ++i)
    for (int c = 0; c < components; ++c) {
      const unsigned char* p = data + i * std::size_t(stride) + std::size_t(c) * component_bytes;
      auto get = [p]<typename T>(T) {
        T x;
        std::memcpy(&x, p, sizeof(T));
        return x;
      };
      double x = 0;
      switch (accessor.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
          x = get(float());
          break;
        case TINYGLTF_COMPONENT_TYPE_DOUBLE:
          x = get(double());
          break;
        case TINYGLTF_COMPONENT_TYPE_BYTE:
          x = accessor.normalized ? std::max(get(int8_t()) / 127.0, -1.0) : get(int8_t());
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
          x = get(uint8_t()) / (accessor.normalized ? 255.0 : 1.0);
          break;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
          x = accessor.normalized ? std::max(get(int16_t()) / 32767.0, -1.0) : get(int16_t());
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
          x = get(uint16_t()) / (accessor.normalized ? 65535.0 : 1.0);
          break;
        case TINYGLTF_COMPONENT_TYPE_INT:
          x = get(int32_t());
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
          x = get(uint32_t());
          break;
        default:
          corrupt(path, where + " has an unknown component type");
      }
      values[i * components + c] = x;
    }
  return values;
}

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
      corrupt(path, "animation channel node out of range");
    if (channel.sampler < 0 || std::size_t(channel.sampler) >= animation.samplers.size())
      corrupt(path, "animation channel sampler out of range");
    const tinygltf::AnimationSampler& sampler = animation.samplers[channel.sampler];
    if (sampler.interpolation == "CUBICSPLINE")
      throw IoError(file_message(path, "CUBICSPLINE animation is not supported (only LINEAR and STEP)"));
    if (sampler.interpolation != "LINEAR" && sampler.interpolation != "STEP")
      corrupt(path, "unknown animation interpolation '" + sampler.interpolation + "'");
    const std::vector<double> input = read_accessor(model, sampler.input, path);
    const std::vector<double> output = read_accessor(model, sampler.output, path);
    if (input.empty()) corrupt(path, "an animation sampler has no keyframes");
    for (std::size_t i = 1; i < input.size(); ++i)
      if (!(input[i] > input[i - 1])) corrupt(path, "animation keyframe times are not strictly increasing");
    const std::size_t width = target == "weights"    ? output.size() / input.size()
                              : target == "rotation" ? 4
                                                     : 3;
    if (width == 0 || output.size() != width * input.size())
      corrupt(path, "animation sampler output does not match its keyframes in number");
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
  std::vector<double> p = read_accessor(model, position->second, path);
  if (model.accessors[position->second].type != TINYGLTF_TYPE_VEC3) corrupt(path, "POSITION is not VEC3");
  for (std::size_t i = 0; i < primitive.targets.size() && i < weights.size(); ++i) {
    const auto delta = primitive.targets[i].find("POSITION");
    if (delta == primitive.targets[i].end() || weights[i] == 0) continue;
    const std::vector<double> d = read_accessor(model, delta->second, path);
    if (d.size() != p.size()) corrupt(path, "a morph target's POSITION does not match the base in number");
    for (std::size_t k = 0; k < p.size(); ++k) p[k] += weights[i] * d[k];
  }

  const std::size_t count = p.size() / 3;
  std::vector<Index> order;
  if (primitive.indices >= 0) {
    const std::vector<double> indices = read_accessor(model, primitive.indices, path);  // checks the index
    const tinygltf::Accessor& accessor = model.accessors[primitive.indices];
    if (accessor.type != TINYGLTF_TYPE_SCALAR || accessor.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
        accessor.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
      corrupt(path, "indices are not scalar integers");
    for (double i : indices) {
      if (i < 0 || i >= double(count)) corrupt(path, "a vertex index is out of range");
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

PlayedSurface play_gltf_animation(const std::filesystem::path& path, double time) {
  const tinygltf::Model model = load_model(path);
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
    if (n < 0 || std::size_t(n) >= model.nodes.size()) corrupt(path, "node index out of range");
    if (visited[n])
      corrupt(path, "node " + std::to_string(n) + " has more than one parent or is its own ancestor");
    visited[n] = 1;
    const tinygltf::Node& node = model.nodes[n];
    const Eigen::Matrix4d world = parent * local_transform(node, animated[n]);
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.emplace_back(*c, world);
    if (node.mesh < 0) continue;
    if (std::size_t(node.mesh) >= model.meshes.size()) corrupt(path, "mesh index out of range");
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

std::optional<MorphAnimation> read_morph_animation_gltf(const std::filesystem::path& path) {
  const tinygltf::Model model = load_model(path);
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
  animation.times = read_accessor(model, gltf_animation.samplers[0].input, path);
  animation.weights = read_accessor(model, gltf_animation.samplers[0].output, path);
  if (animation.times.empty() || animation.weights.size() != animation.times.size())
    not_ours("the weights curve has not one weight per keyframe");
  const std::size_t keys = animation.times.size();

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
    if (n < 0 || std::size_t(n) >= model.nodes.size()) corrupt(path, "node index out of range");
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
    part.base = read_accessor(model, position->second, path);
    const std::vector<double> d = read_accessor(model, delta->second, path);
    if (model.accessors[position->second].type != TINYGLTF_TYPE_VEC3 || d.size() != part.base.size())
      corrupt(path, "mesh '" + mesh.name + "': POSITION and its morph target do not match");
    part.target.resize(part.base.size());
    for (std::size_t i = 0; i < d.size(); ++i) part.target[i] = double(float(part.base[i]) + float(d[i]));
    const std::vector<double> indices = read_accessor(model, primitive.indices, path);
    if (indices.size() % 3) corrupt(path, "mesh '" + mesh.name + "': index count is not a multiple of 3");
    for (double i : indices) {
      if (!(i >= 0 && i < double(part.base.size() / 3))) corrupt(path, "a vertex index is out of range");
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
  return animation;
}

}  // namespace genusmap::io
