// Animated glTF export of a morph whose topology changes over time (see
// gltf_morph_animation_writer.h).
//
// Visibility of the keyframe parts is animated with STEP `scale` channels between (1,1,1) and
// (0,0,0): the core spec's "mechanism to animate visibility" (glTF 2.0, node transformations), read
// by three.js, Babylon, Blender and glTFast alike; KHR_node_visibility is not (../shared/notes/gltf.md).
#include "gltf_morph_animation_writer.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>

#include <Eigen/Core>

#include "errors.h"
#include "files.h"
#include "geometry.h"
#include "gltf_buffer.h"
#include "gltf_compression.h"
#include "mesh_io.h"
#include "tinygltf.h"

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
  if (!part.uv_source.empty() && part.uv_source.size() != 2 * n) fail("source UVs are not 2 per vertex");
  if (!part.uv_target.empty() && part.uv_target.size() != 2 * n) fail("target UVs are not 2 per vertex");
  if (!part.color_base.empty() && part.color_base.size() != 4 * n) fail("colours are not 4 per vertex");
  if (!part.color_target.empty() && part.color_target.size() != part.color_base.size())
    fail("target colours do not match the base colours in number");
  if (!all_finite(part.uv_source) || !all_finite(part.uv_target) || !all_finite(part.color_base) ||
      !all_finite(part.color_target))
    fail("NaN or infinite UVs or colours");
}

/// What the parts carry besides positions and normals (every part alike), and the material every
/// primitive uses.
struct SurfaceLayout {
  std::array<bool, 2> uv{false, false};        ///< TEXCOORD_0 (source), TEXCOORD_1 (target)
  std::array<bool, 2> uv_short{false, false};  ///< quantized layout: the set fits normalised 16-bit
  bool color = false, color_morph = false;     ///< COLOR_0, and its morph target
  int material = -1;                           ///< every primitive's (-1: none)
  bool variants = false;  ///< KHR_materials_variants: "source" -> material 0, "target" -> material 1
  /// quantized layout: the set is not within [0, 1] but within [-1, 1] (UVs a little past the
  /// image, as modelled assets have): normalised signed 16-bit
  std::array<bool, 2> uv_signed_short{false, false};
  /// The TEXCOORD_n of UV set `set`: glTF numbers the sets from 0 without a gap, so the target's
  /// set is TEXCOORD_0 when the source has none.
  int texcoord(int set) const { return set == 1 && !uv[0] ? 0 : set; }
};

/// A texture image as the file holds it: bytes in the buffer (embedded) or a URI.
struct TextureImage {
  std::vector<std::uint8_t> bytes;
  std::string mime, uri;
};

/// The parts that have vertices: the attribute arrays of every one are present or absent alike.
/// \throw IoError naming the file when they differ.
/// parts: each with its name for the message.
SurfaceLayout surface_layout(const std::vector<std::pair<const MorphPart*, std::string>>& named,
                             const MorphMaterials& m, const std::filesystem::path& path) {
  SurfaceLayout layout;
  bool seen = false;
  auto visit = [&](const MorphPart& part, const std::string& name) {
    if (part.base.empty()) return;
    const SurfaceLayout mine{{!part.uv_source.empty(), !part.uv_target.empty()},
                             {false, false},
                             !part.color_base.empty(),
                             !part.color_target.empty()};
    if (seen &&
        (mine.uv != layout.uv || mine.color != layout.color || mine.color_morph != layout.color_morph))
      throw IoError(file_message(
          path,
          "morph part " + name + ": UVs or colours present where other parts have none, or the reverse"));
    if (!seen) layout = mine;
    seen = true;
  };
  for (const auto& [part, name] : named) visit(*part, name);
  for (std::size_t set = 0; set < 2; ++set) {
    bool unit = layout.uv[set];
    for (const auto& [part, name] : named)
      unit = unit && within_unit_range(set == 0 ? part->uv_source : part->uv_target);
    layout.uv_short[set] = unit;
    bool signed_unit = layout.uv[set] && !unit;
    for (const auto& [part, name] : named)
      for (const double x : set == 0 ? part->uv_source : part->uv_target)
        signed_unit = signed_unit && x >= -1 && x <= 1;
    layout.uv_signed_short[set] = signed_unit;
  }
  if (m.has_source || m.has_target) layout.material = 0;
  layout.variants = m.has_source && m.has_target;
  return layout;
}

/// "image/png" or "image/jpeg" by the bytes' signature; "" for anything else (glTF 2.0's base
/// colour textures are PNG or JPEG).
std::string image_mime(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return "image/jpeg";
  return "";
}

/// RFC 3986 percent-encoding of a relative path: unreserved characters and '/' as they are.
std::string uri_path(const std::string& path) {
  static const char* const hex = "0123456789ABCDEF";
  std::string out;
  for (const char c : path) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += c;
    } else {
      out += '%';
      out += hex[u >> 4];
      out += hex[u & 15];
    }
  }
  return out;
}

/// The image of a material's texture: its bytes when embedded (always for a texture inside the
/// input file), else the URI of texture_path relative to the output's folder. The file is read
/// either way, so that no reference to a missing or unusable image is ever written.
/// \throw IoError naming the texture when it is missing, unreadable, or neither PNG nor JPEG.
TextureImage texture_image(const SurfaceMaterial& material, bool embed, const std::filesystem::path& path) {
  TextureImage image;
  if (material.texture_path.empty()) {
    image.bytes = material.texture_bytes;
    image.mime = material.texture_mime.empty() ? image_mime(image.bytes) : material.texture_mime;
    if (image.mime != "image/png" && image.mime != "image/jpeg")
      throw IoError(file_message(
          path, "the texture of material '" + material.name + "' is neither PNG nor JPEG, which glTF needs"));
    return image;
  }
  const std::filesystem::path texture = material.texture_path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(texture, ec))
    throw IoError(file_message(path, "texture " + texture.string() + " not found"));
  const std::string bytes = file_bytes(texture);
  image.bytes.assign(bytes.begin(), bytes.end());
  image.mime = image_mime(image.bytes);
  if (image.mime.empty())
    throw IoError(
        file_message(path, "texture " + texture.string() + " is neither PNG nor JPEG, which glTF needs"));
  if (!embed) {
    const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
    std::filesystem::path relative =
        std::filesystem::relative(std::filesystem::absolute(texture), folder, ec);
    if (ec || relative.empty()) relative = std::filesystem::absolute(texture);
    image.uri = uri_path(relative.generic_string());
    image.bytes.clear();
  }
  return image;
}

/// Both inputs' texture images, read once before anything is written.
std::array<std::optional<TextureImage>, 2> texture_images(const MorphMaterials& materials,
                                                          const std::filesystem::path& path) {
  std::array<std::optional<TextureImage>, 2> images;
  if (materials.has_source && materials.source.has_texture())
    images[0] = texture_image(materials.source, materials.embed_textures, path);
  if (materials.has_target && materials.target.has_texture())
    images[1] = texture_image(materials.target, materials.embed_textures, path);
  return images;
}

/// Float copies of `values`, clamped to [0, 1] when `unit` (colours).
std::vector<float> floats(const std::vector<double>& values, bool unit = false) {
  std::vector<float> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i)
    out[i] = float(unit ? std::clamp(values[i], 0.0, 1.0) : values[i]);
  return out;
}

/// The primitive's material and, with both inputs' materials, its KHR_materials_variants mappings.
void set_material(tinygltf::Primitive& primitive, const SurfaceLayout& layout) {
  if (layout.material < 0) return;
  primitive.material = layout.material;
  if (!layout.variants) return;
  using tinygltf::Value;
  auto mapping = [](int material) {
    return Value(
        Value::Object{{"material", Value(material)}, {"variants", Value(Value::Array{Value(material)})}});
  };
  primitive.extensions["KHR_materials_variants"] =
      Value(Value::Object{{"mappings", Value(Value::Array{mapping(0), mapping(1)})}});
}

/// Materials 0 and 1 (the source's and the target's, or the one there is), their textures, images
/// and the one sampler; the variants at the root. The source's texture reads TEXCOORD_0, the
/// target's TEXCOORD_1; a texture whose UV set the parts lack is left out (its factor stays).
void add_materials(tinygltf::Model& model, BufferBuilder& builder, const MorphMaterials& materials,
                   const SurfaceLayout& layout, const std::array<std::optional<TextureImage>, 2>& images) {
  if (layout.material < 0) return;
  for (int which = 0; which < 2; ++which) {
    if (!(which == 0 ? materials.has_source : materials.has_target)) continue;
    const SurfaceMaterial& m = which == 0 ? materials.source : materials.target;
    tinygltf::Material material;
    material.name = m.name;
    material.pbrMetallicRoughness.baseColorFactor.clear();
    for (double c : m.base_color)
      material.pbrMetallicRoughness.baseColorFactor.push_back(std::isfinite(c) ? std::clamp(c, 0.0, 1.0)
                                                                               : 1.0);
    material.pbrMetallicRoughness.metallicFactor = 0;  // a mesh file's diffuse colour is a dielectric's
    material.pbrMetallicRoughness.roughnessFactor = 1;
    if (images[std::size_t(which)] && layout.uv[std::size_t(which)]) {
      const TextureImage& t = *images[std::size_t(which)];
      if (model.samplers.empty()) {
        tinygltf::Sampler sampler;
        sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
        sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
        sampler.wrapS = sampler.wrapT = TINYGLTF_TEXTURE_WRAP_REPEAT;
        model.samplers.push_back(sampler);
      }
      tinygltf::Image image;
      if (t.uri.empty()) {
        image.bufferView = builder.add_view(t.bytes);
        image.mimeType = t.mime;
      } else {
        image.uri = t.uri;
      }
      model.images.push_back(image);
      tinygltf::Texture texture;
      texture.sampler = 0;
      texture.source = int(model.images.size()) - 1;
      model.textures.push_back(texture);
      material.pbrMetallicRoughness.baseColorTexture.index = int(model.textures.size()) - 1;
      material.pbrMetallicRoughness.baseColorTexture.texCoord = layout.texcoord(which);
    }
    model.materials.push_back(material);
  }
  if (layout.variants) {
    using tinygltf::Value;
    const std::string name = "KHR_materials_variants";
    model.extensions[name] = Value(Value::Object{
        {"variants", Value(Value::Array{Value(Value::Object{{"name", Value(std::string("source"))}}),
                                        Value(Value::Object{{"name", Value(std::string("target"))}})})}});
    model.extensionsUsed.push_back(name);
  }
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
                   double& error, const SurfaceLayout& layout) {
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
  if (layout.uv[0])
    primitive.attributes["TEXCOORD_0"] =
        builder.add_floats(floats(part.uv_source), TINYGLTF_TYPE_VEC2, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (layout.uv[1])
    primitive.attributes["TEXCOORD_" + std::to_string(layout.texcoord(1))] =
        builder.add_floats(floats(part.uv_target), TINYGLTF_TYPE_VEC2, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (layout.color) {
    const std::vector<float> colors = floats(part.color_base, true);
    primitive.attributes["COLOR_0"] =
        builder.add_floats(colors, TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
    if (layout.color_morph) {
      std::vector<float> color_delta = floats(part.color_target, true);
      for (std::size_t i = 0; i < colors.size(); ++i) color_delta[i] -= colors[i];
      primitive.targets[0]["COLOR_0"] =
          builder.add_floats(color_delta, TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
    }
  }
  set_material(primitive, layout);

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
                       double weight, WeightRange range, double& error, MeshoptViews& views,
                       const SurfaceLayout& layout) {
  const std::size_t n = part.base.size() / 3;
  const std::vector<std::uint16_t> positions = quantize_positions(part.base, grid);
  const std::vector<std::int16_t> delta = quantize_position_deltas(part.target, positions, grid);
  const std::vector<std::int8_t> normals =
      quantize_normals(unit_normals(part.base_normals, part.base, part.triangles));
  const std::vector<std::int8_t> normal_delta =
      quantize_normal_deltas(normals, unit_normals(part.target_normals, part.target, part.triangles));
  const std::vector<std::uint8_t> colors = quantize_colors(part.color_base);
  const std::vector<std::int16_t> color_delta =
      layout.color_morph ? quantize_color_deltas(colors, part.color_target) : std::vector<std::int16_t>{};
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
    auto gather = [&]<typename T>(const std::vector<T>& values, std::ptrdiff_t width = 4) {
      std::vector<T> out(std::size_t(width) * m);
      for (std::size_t i = 0; i < m; ++i)
        std::copy_n(values.begin() + width * std::ptrdiff_t(globals[i]), width,
                    out.begin() + width * std::ptrdiff_t(i));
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
    for (std::size_t set = 0; set < 2; ++set) {
      if (!layout.uv[set]) continue;
      const std::vector<double>& uv = set == 0 ? part.uv_source : part.uv_target;
      const int accessor =
          layout.uv_signed_short[set]
              ? builder.add_strided(gather(quantize_signed_uvs(uv), 2), TINYGLTF_TARGET_ARRAY_BUFFER,
                                    TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_TYPE_VEC2, m, 4, true)
          : layout.uv_short[set]
              ? builder.add_strided(gather(quantize_uvs(uv), 2), TINYGLTF_TARGET_ARRAY_BUFFER,
                                    TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC2, m, 4, true)
              : builder.add_strided(gather(floats(uv), 2), TINYGLTF_TARGET_ARRAY_BUFFER,
                                    TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, m, 8, false);
      record(accessor, views.attributes);
      primitive.attributes["TEXCOORD_" + std::to_string(layout.texcoord(set))] = accessor;
    }
    if (layout.color) {
      const int color =
          builder.add_strided(gather(colors), TINYGLTF_TARGET_ARRAY_BUFFER,
                              TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4, m, 4, true);
      record(color, views.attributes);
      primitive.attributes["COLOR_0"] = color;
      if (layout.color_morph) {
        const int color_target =
            builder.add_strided(gather(color_delta), TINYGLTF_TARGET_ARRAY_BUFFER,
                                TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_TYPE_VEC4, m, 8, true);
        record(color_target, views.attributes);
        primitive.targets[0]["COLOR_0"] = color_target;
      }
    }
    set_material(primitive, layout);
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
                            double& error, MeshoptViews& views, const SurfaceLayout& layout,
                            const std::array<std::optional<TextureImage>, 2>& images) {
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
    node.mesh =
        grid ? add_quantized_mesh(model, builder, codec_order ? codec_ordered(part) : part, *grid, name,
                                  animation.name, animation.weights[0], range, part_error, views, layout)
             : add_morph_mesh(model, builder, part, name, animation.name, animation.weights[0], range,
                              part_error, layout);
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
  add_materials(model, builder, animation.materials, layout, images);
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
  std::vector<std::pair<const MorphPart*, std::string>> named{{&animation.fixed, "fixed"}};
  for (const MorphPart& part : animation.parts) named.emplace_back(&part, part_name(part));
  const SurfaceLayout layout = surface_layout(named, animation.materials, path);
  const std::array<std::optional<TextureImage>, 2> images = texture_images(animation.materials, path);

  const auto [lo, hi] = animation_box(animation);
  const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                    (hi[2] - lo[2]) * (hi[2] - lo[2]));
  auto relative = [&](double error) { return diagonal > 0 ? error / diagonal : error; };
  const bool binary = ext == ".glb";
  GltfMorphFigures figures;
  MeshoptViews views;
  double error = 0;
  tinygltf::Model model = morph_model(animation, times, nullptr, false, path, error, views, layout, images);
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
  model = morph_model(animation, times, &grid, compression.meshopt, path, error, views, layout, images);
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

void write_metamesh_gltf(const MorphPart& part, const MorphMaterials& materials,
                         const std::filesystem::path& path, const std::string& target_name, double weight) {
  const std::string ext = lower_extension(path);
  if (ext != ".glb" && ext != ".gltf")
    throw IoError(file_message(path, "a mesh with a morph target is written as glTF: use .glb or .gltf"));
  check_part(part, "metamesh", path);
  if (part.triangles.empty())
    throw IoError(file_message(path, "internal error: the metamesh has no triangles"));
  const SurfaceLayout layout = surface_layout({{&part, "metamesh"}}, materials, path);
  const std::array<std::optional<TextureImage>, 2> images = texture_images(materials, path);
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "genusmap";
  BufferBuilder builder(model);
  double error = 0;
  add_mesh_node_scene(model, add_morph_mesh(model, builder, part, "genusmap metamesh", target_name, weight,
                                            {weight, weight}, error, layout));
  add_materials(model, builder, materials, layout, images);
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    write_gltf_model(model, temporary, path, ext == ".glb");
  });
}

}  // namespace genusmap::io
