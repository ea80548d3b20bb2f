// Animated glTF export of a morph whose topology changes over time (see
// gltf_morph_animation_writer.h).
//
// Visibility of the keyframe parts is animated with STEP `scale` channels between (1,1,1) and
// (0,0,0): the core spec's "mechanism to animate visibility" (glTF 2.0, node transformations), read
// by three.js, Babylon, Blender and glTFast alike; KHR_node_visibility is not (../shared/notes/gltf.md).
#include "gltf_morph_animation_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>

#include <tiny_gltf.h>
#include <Eigen/Core>

#include "errors.h"
#include "files.h"
#include "geometry.h"
#include "gltf_buffer.h"
#include "gltf_compression.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

bool all_finite(const std::vector<double>& values) {
  return std::all_of(values.begin(), values.end(), [](double x) { return std::isfinite(x); });
}

/// "keyframe_K" or "keyframes_A_B": the node names the reader parses back.
std::string part_name(const MorphPart& part) {
  if (part.first == part.last) return "keyframe_" + std::to_string(part.first);
  std::string name = "keyframes_" + std::to_string(part.first);
  name += "_";
  name += std::to_string(part.last);
  return name;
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

/// The morph weights a part is shown at: the least and the largest of its keyframes' (all for the
/// fixed part). The error of a morphed vertex is convex in the weight: these two bound it.
struct WeightRange {
  double lo = 0, hi = 0;
};

/// The largest distance from (stored base + w stored delta) to (base + w (target - base)) over the
/// part's vertices and w at both ends of `range`; `stored(i, w)` gives coordinate i as a client
/// computes it.
template <typename Stored>
double largest_error(const MorphPart& part, WeightRange range, Stored stored) {
  double largest = 0;
  for (std::size_t v = 0; v < part.base.size() / 3; ++v)
    for (const double w : {range.lo, range.hi}) {
      double squared = 0;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::size_t i = 3 * v + k;
        const double exact = part.base[i] + w * (part.target[i] - part.base[i]);
        const double e = stored(i, w) - exact;
        squared += e * e;
      }
      largest = std::max(largest, std::sqrt(squared));
    }
  return largest;
}

/// Adds the part as a mesh with one morph target (POSITION and NORMAL deltas) and returns its index.
/// `error`: the largest position error of the stored floats over `range`.
int add_morph_mesh(tinygltf::Model& model, BufferBuilder& builder, const MorphPart& part,
                   const std::string& name, const std::string& target_name, double weight, WeightRange range,
                   double& error) {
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
  // As a client computes it, in float.
  error = largest_error(part, range,
                        [&](std::size_t i, double w) { return double(positions[i] + float(w) * delta[i]); });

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

/// Integer min/max of a quantized POSITION accessor (4 values per vertex, the 4th padding).
template <typename T>
void set_integer_bounds(tinygltf::Accessor& accessor, const std::vector<T>& values) {
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -lo[0]);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i % 4 == 3) continue;
    lo[i % 4] = std::min(lo[i % 4], double(values[i]));
    hi[i % 4] = std::max(hi[i % 4], double(values[i]));
  }
  accessor.minValues = lo;
  accessor.maxValues = hi;
}

/// add_morph_mesh() in the KHR_mesh_quantization layout on `grid`; records the views for meshopt.
/// Vertices no triangle uses are not written.
int add_quantized_mesh(tinygltf::Model& model, BufferBuilder& builder, const MorphPart& part,
                       const QuantizationGrid& grid, const std::string& name, const std::string& target_name,
                       double weight, WeightRange range, double& error, MeshoptViews& views) {
  const std::size_t n = part.base.size() / 3;
  const std::vector<std::uint16_t> positions = quantize_positions(part.base, grid);
  const std::vector<std::int16_t> delta = quantize_position_deltas(part.target, positions, grid);
  const std::vector<std::int8_t> normals =
      quantize_normals(unit_normals(part.base_normals, part.base, part.triangles));
  const std::vector<std::int8_t> normal_delta =
      quantize_normal_deltas(normals, unit_normals(part.target_normals, part.target, part.triangles));
  // As a client computes it: the integers normalised, morphed, then the node transform.
  error = largest_error(part, range, [&](std::size_t i, double w) {
    const std::size_t v = i / 3, k = i % 3;
    return dequantize(positions[4 * v + k], grid.offset[k], grid.scale) +
           w * dequantize_delta(delta[4 * v + k], grid.scale);
  });

  auto record = [&](int accessor, std::set<int>& set) {
    set.insert(model.accessors[std::size_t(accessor)].bufferView);
  };
  tinygltf::Mesh mesh;
  // One primitive per run of triangles using fewer than 65535 vertices, so that every index is
  // 16-bit (half the bytes of 32-bit ones; 65535 is primitive restart). Vertices two runs share
  // are written in both, with the same integers: the seams between primitives are watertight.
  std::vector<Index> local(n, kInvalid);
  std::vector<Index> globals, triangles;
  auto flush = [&] {
    if (triangles.empty()) return;
    const std::size_t m = globals.size();
    auto gather = [&]<typename T>(const std::vector<T>& values) {
      std::vector<T> out(4 * m);
      for (std::size_t i = 0; i < m; ++i)
        std::copy_n(values.begin() + 4 * std::ptrdiff_t(globals[i]), 4, out.begin() + std::ptrdiff_t(4 * i));
      return out;
    };
    const std::vector<std::uint16_t> p = gather(positions);
    const std::vector<std::int16_t> d = gather(delta);
    tinygltf::Primitive primitive;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    const int position =
        builder.add_strided(p, TINYGLTF_TARGET_ARRAY_BUFFER, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                            TINYGLTF_TYPE_VEC3, m, 8, true);
    set_integer_bounds(model.accessors[std::size_t(position)], p);
    const int normal = builder.add_strided(gather(normals), TINYGLTF_TARGET_ARRAY_BUFFER,
                                           TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_TYPE_VEC3, m, 4, true);
    const int position_delta = builder.add_strided(
        d, TINYGLTF_TARGET_ARRAY_BUFFER, TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_TYPE_VEC3, m, 8, true);
    set_integer_bounds(model.accessors[std::size_t(position_delta)], d);
    const int normal_target =
        builder.add_strided(gather(normal_delta), TINYGLTF_TARGET_ARRAY_BUFFER, TINYGLTF_COMPONENT_TYPE_BYTE,
                            TINYGLTF_TYPE_VEC3, m, 4, true);
    for (int accessor : {position, normal, position_delta, normal_target}) record(accessor, views.attributes);
    record(normal, views.normals);
    primitive.attributes["POSITION"] = position;
    primitive.attributes["NORMAL"] = normal;
    primitive.indices = builder.add_short_indices(triangles);
    record(primitive.indices, views.triangles);
    primitive.targets.push_back({{"POSITION", position_delta}, {"NORMAL", normal_target}});
    mesh.primitives.push_back(primitive);
    for (Index g : globals) local[g] = kInvalid;
    globals.clear();
    triangles.clear();
  };
  for (std::size_t t = 0; t < part.triangles.size(); t += 3) {
    std::size_t fresh = 0;
    for (std::size_t c = 0; c < 3; ++c) fresh += local[part.triangles[t + c]] == kInvalid;
    if (globals.size() + fresh >= 65535) flush();
    for (std::size_t c = 0; c < 3; ++c) {
      const Index g = part.triangles[t + c];
      if (local[g] == kInvalid) {
        local[g] = Index(globals.size());
        globals.push_back(g);
      }
      triangles.push_back(local[g]);
    }
  }
  flush();

  mesh.name = name;
  mesh.weights = {weight};
  tinygltf::Value::Array names{tinygltf::Value(target_name)};
  tinygltf::Value::Object extras{{"targetNames", tinygltf::Value(names)}};
  mesh.extras = tinygltf::Value(extras);
  model.meshes.push_back(std::move(mesh));
  return int(model.meshes.size()) - 1;
}

/// The box of every position at weight 0 and 1 of every part.
std::pair<std::array<double, 3>, std::array<double, 3>> animation_box(const MorphAnimation& animation) {
  std::array<double, 3> lo, hi;
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  auto add = [&](const std::vector<double>& p) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], p[i]);
      hi[i % 3] = std::max(hi[i % 3], p[i]);
    }
  };
  add(animation.fixed.base);
  add(animation.fixed.target);
  for (const MorphPart& part : animation.parts) add(part.base), add(part.target);
  for (int k = 0; k < 3; ++k)
    if (!(lo[std::size_t(k)] <= hi[std::size_t(k)])) lo[std::size_t(k)] = hi[std::size_t(k)] = 0;
  return {lo, hi};
}

/// The glTF model of a checked animation: the plain float layout, or the quantized one on `grid`.
/// `error`: the largest position error (absolute); `views`: the quantized mesh views; `codec_order`:
/// every part in the order meshoptimizer's codecs compress best (codec_ordered()).
tinygltf::Model morph_model(const MorphAnimation& animation, const std::vector<float>& times,
                            const QuantizationGrid* grid, bool codec_order, const std::filesystem::path& path,
                            double& error, MeshoptViews& views) {
  const std::size_t keys = times.size();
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
    WeightRange range;
    if (&part == &animation.fixed) {
      range = {*std::min_element(animation.weights.begin(), animation.weights.end()),
               *std::max_element(animation.weights.begin(), animation.weights.end())};
    } else {
      const auto first = animation.weights.begin() + std::ptrdiff_t(part.first);
      const auto last = animation.weights.begin() + std::ptrdiff_t(part.last) + 1;
      range = {*std::min_element(first, last), *std::max_element(first, last)};
    }
    double part_error = 0;
    node.mesh = grid
                    ? add_quantized_mesh(model, builder, codec_order ? codec_ordered(part) : part, *grid,
                                         name, animation.name, animation.weights[0], range, part_error, views)
                    : add_morph_mesh(model, builder, part, name, animation.name, animation.weights[0], range,
                                     part_error);
    error = std::max(error, part_error);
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
  const std::vector<int> part_node_list = scene.nodes;
  if (grid) {
    // KHR_mesh_quantization: the dequantization is one parent of every part node, so the parts'
    // own scale stays free for the visibility animation and every part gets the same transform.
    tinygltf::Node dequantization;
    dequantization.name = "dequantization";
    dequantization.translation = {grid->offset[0], grid->offset[1], grid->offset[2]};
    dequantization.scale = {grid->scale, grid->scale, grid->scale};
    dequantization.children = scene.nodes;
    model.nodes.push_back(dequantization);
    scene.nodes = {int(model.nodes.size()) - 1};
    model.extensionsUsed.push_back("KHR_mesh_quantization");
    model.extensionsRequired.push_back("KHR_mesh_quantization");
  }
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
  for (int node : part_node_list) {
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

  return model;
}

}  // namespace

GltfMorphFigures write_morph_animation_gltf(const MorphAnimation& animation,
                                            const std::filesystem::path& path,
                                            const GltfCompression& compression) {
  const std::string ext = lower_extension(path);
  if (ext != ".glb" && ext != ".gltf")
    throw IoError(file_message(path, "an animated morph is written as glTF: use .glb or .gltf"));
  const std::size_t keys = animation.times.size();
  if (keys == 0) throw IoError(file_message(path, "internal error: the morph has no keyframes"));
  if (animation.weights.size() != keys)
    throw IoError(file_message(path, "internal error: " + std::to_string(keys) + " times but " +
                                         std::to_string(animation.weights.size()) + " weights"));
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

  const auto [lo, hi] = animation_box(animation);
  const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                    (hi[2] - lo[2]) * (hi[2] - lo[2]));
  auto relative = [&](double error) { return diagonal > 0 ? error / diagonal : error; };
  const bool binary = ext == ".glb";
  GltfMorphFigures figures;
  MeshoptViews views;
  double error = 0;
  tinygltf::Model model = morph_model(animation, times, nullptr, false, path, error, views);
  if (!compression.quantize && !compression.meshopt) {
    write_atomically(path, [&](const std::filesystem::path& temporary) {
      write_gltf_model(model, temporary, path, binary);
    });
    figures.bytes = figures.bytes_uncompressed = std::filesystem::file_size(path);
    figures.max_position_error = relative(error);
    return figures;
  }
  figures.bytes_uncompressed = serialize_gltf(model, binary).size();
  model = {};
  const QuantizationGrid grid = quantization_grid(lo, hi);
  error = 0;
  model = morph_model(animation, times, &grid, compression.meshopt, path, error, views);
  figures.max_position_error = relative(error);
  if (!compression.meshopt) {
    write_atomically(path, [&](const std::filesystem::path& temporary) {
      write_gltf_model(model, temporary, path, binary);
    });
  } else {
    const std::string bytes = serialize_meshopt_gltf(std::move(model), views, binary, path.string());
    write_atomically(path, [&](const std::filesystem::path& temporary) {
      std::ofstream out(temporary, std::ios::binary);
      out.write(bytes.data(), std::streamsize(bytes.size()));
      if (!out.flush()) throw IoError(file_message(path, "cannot write glTF"));
    });
  }
  figures.bytes = std::filesystem::file_size(path);
  return figures;
}

}  // namespace genusmap::io
