// KHR_mesh_quantization and EXT_meshopt_compression for the morph writer (see gltf_compression.h).
#include "gltf_compression.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include <meshoptimizer.h>
#include <tbb/parallel_for.h>
#include <nlohmann/json.hpp>

#include "errors.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

constexpr double kUnsignedShort = 65535.0, kShort = 32767.0, kByte = 127.0;

template <typename T>
T clamp_round(double x, double lo, double hi) {
  return T(std::clamp(std::nearbyint(x), lo, hi));
}

/// One encoded bufferView: where its bytes go in the new buffers[0], and the extension's fields.
struct EncodedView {
  std::vector<unsigned char> bytes;
  std::size_t stride = 0, count = 0;
  const char* mode = "ATTRIBUTES";
  bool octahedral = false;
};

/// The vertex codec over `count` elements of `stride` bytes. \throw IoError when it fails.
std::vector<unsigned char> encode_vertices(const unsigned char* data, std::size_t count, std::size_t stride,
                                           const std::string& path) {
  std::vector<unsigned char> out(meshopt_encodeVertexBufferBound(count, stride));
  const std::size_t size = meshopt_encodeVertexBuffer(out.data(), out.size(), data, count, stride);
  if (size == 0 && count > 0) throw IoError(file_message(path, "meshopt vertex encoding failed"));
  out.resize(size);
  return out;
}

/// BYTE normals (4 per vertex, the 4th unused) with the octahedral filter: the filter's input is
/// the unit vectors the integers stand for.
std::vector<unsigned char> octahedral_normals(const unsigned char* data, std::size_t count) {
  std::vector<float> unit(4 * count, 0.0f);
  for (std::size_t v = 0; v < count; ++v) {
    double n[3];
    for (int k = 0; k < 3; ++k) {
      std::int8_t q;
      std::memcpy(&q, data + 4 * v + std::size_t(k), 1);
      n[k] = std::max(double(q) / kByte, -1.0);
    }
    const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k) unit[4 * v + std::size_t(k)] = float(length > 0 ? n[k] / length : k == 2);
  }
  std::vector<unsigned char> filtered(4 * count);
  meshopt_encodeFilterOct(filtered.data(), count, 4, 8, unit.data());
  return filtered;
}

EncodedView encode_view(const tinygltf::Model& model, int index, const MeshoptViews& views,
                        const std::string& path) {
  const tinygltf::BufferView& view = model.bufferViews[std::size_t(index)];
  const unsigned char* data = model.buffers[0].data.data() + view.byteOffset;
  EncodedView encoded;
  if (views.triangles.count(index)) {
    // The accessor's component size: UNSIGNED_SHORT or UNSIGNED_INT indices.
    std::size_t size = 4;
    for (const tinygltf::Accessor& a : model.accessors)
      if (a.bufferView == index) size = a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2 : 4;
    encoded.stride = size;
    encoded.count = view.byteLength / size;
    std::vector<unsigned int> indices(encoded.count);
    for (std::size_t i = 0; i < encoded.count; ++i) {
      if (size == 2) {
        std::uint16_t x;
        std::memcpy(&x, data + 2 * i, 2);
        indices[i] = x;
      } else {
        std::memcpy(&indices[i], data + 4 * i, 4);
      }
    }
    const std::size_t vertices =
        indices.empty() ? 0 : std::size_t(*std::max_element(indices.begin(), indices.end())) + 1;
    encoded.bytes.resize(meshopt_encodeIndexBufferBound(encoded.count, vertices));
    const std::size_t bytes =
        meshopt_encodeIndexBuffer(encoded.bytes.data(), encoded.bytes.size(), indices.data(), encoded.count);
    if (bytes == 0 && encoded.count > 0) throw IoError(file_message(path, "meshopt index encoding failed"));
    encoded.bytes.resize(bytes);
    encoded.mode = "TRIANGLES";
    return encoded;
  }
  encoded.stride = view.byteStride;
  encoded.count = view.byteLength / view.byteStride;
  encoded.bytes = encode_vertices(data, encoded.count, encoded.stride, path);
  if (views.normals.count(index) && encoded.stride == 4) {
    const std::vector<unsigned char> filtered = octahedral_normals(data, encoded.count);
    std::vector<unsigned char> bytes = encode_vertices(filtered.data(), encoded.count, 4, path);
    if (bytes.size() < encoded.bytes.size()) {  // the filter pays
      encoded.bytes = std::move(bytes);
      encoded.octahedral = true;
    }
  }
  return encoded;
}

std::string glb_bytes(const std::string& json, const std::vector<unsigned char>& bin) {
  auto padded = [](std::size_t n) { return (n + 3) / 4 * 4; };
  auto put32 = [](std::string& out, std::uint32_t x) {
    for (int k = 0; k < 4; ++k) out.push_back(char((x >> (8 * k)) & 0xff));
  };
  std::string out = "glTF";
  put32(out, 2);
  put32(out, std::uint32_t(12 + 8 + padded(json.size()) + (bin.empty() ? 0 : 8 + padded(bin.size()))));
  put32(out, std::uint32_t(padded(json.size())));
  put32(out, 0x4E4F534A);  // JSON
  out += json;
  out.append(padded(json.size()) - json.size(), ' ');
  if (!bin.empty()) {
    put32(out, std::uint32_t(padded(bin.size())));
    put32(out, 0x004E4942);  // BIN
    out.append(reinterpret_cast<const char*>(bin.data()), bin.size());
    out.append(padded(bin.size()) - bin.size(), '\0');
  }
  return out;
}

}  // namespace

QuantizationGrid quantization_grid(const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  QuantizationGrid grid;
  grid.offset = lo;
  double extent = 0;
  for (int k = 0; k < 3; ++k) extent = std::max(extent, hi[std::size_t(k)] - lo[std::size_t(k)]);
  grid.scale = extent > 0 ? extent : 1;
  return grid;
}

std::vector<std::uint16_t> quantize_positions(std::span<const double> positions,
                                              const QuantizationGrid& grid) {
  const std::size_t n = positions.size() / 3;
  std::vector<std::uint16_t> out(4 * n, 0);
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t k = 0; k < 3; ++k)
      out[4 * v + k] = clamp_round<std::uint16_t>(
          (positions[3 * v + k] - grid.offset[k]) / grid.scale * kUnsignedShort, 0, kUnsignedShort);
  return out;
}

std::vector<std::int16_t> quantize_position_deltas(std::span<const double> target,
                                                   std::span<const std::uint16_t> base,
                                                   const QuantizationGrid& grid) {
  const std::size_t n = target.size() / 3;
  std::vector<std::int16_t> out(4 * n, 0);
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t k = 0; k < 3; ++k) {
      const double stored = dequantize(base[4 * v + k], grid.offset[k], grid.scale);
      out[4 * v + k] =
          clamp_round<std::int16_t>((target[3 * v + k] - stored) / grid.scale * kShort, -kShort, kShort);
    }
  return out;
}

std::vector<std::int8_t> quantize_normals(std::span<const float> unit_normals) {
  const std::size_t n = unit_normals.size() / 3;
  std::vector<std::int8_t> out(4 * n, 0);
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t k = 0; k < 3; ++k)
      out[4 * v + k] = clamp_round<std::int8_t>(double(unit_normals[3 * v + k]) * kByte, -kByte, kByte);
  return out;
}

std::vector<std::int8_t> quantize_normal_deltas(std::span<const std::int8_t> base,
                                                std::span<const float> target_normals) {
  const std::size_t n = target_normals.size() / 3;
  std::vector<std::int8_t> out(4 * n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    double b[3], t[3];
    for (std::size_t k = 0; k < 3; ++k) {
      b[k] = std::max(double(base[4 * v + k]) / kByte, -1.0);
      t[k] = target_normals[3 * v + k];
    }
    // |lambda t_k - b_k| <= 1 for every k: lambda t_k in [b_k - 1, b_k + 1], an interval holding 0.
    double lambda = 1;
    for (int k = 0; k < 3; ++k) {
      if (t[k] > 0) lambda = std::min(lambda, (b[k] + 1) / t[k]);
      if (t[k] < 0) lambda = std::min(lambda, (b[k] - 1) / t[k]);
    }
    // A base normal on an axis opposite the target leaves no room: the delta is clamped there.
    if (!(lambda > 0.05)) lambda = 1;
    for (std::size_t k = 0; k < 3; ++k)
      out[4 * v + k] = clamp_round<std::int8_t>((lambda * t[k] - b[k]) * kByte, -kByte, kByte);
  }
  return out;
}

bool within_unit_range(std::span<const double> values) {
  return std::all_of(values.begin(), values.end(), [](double x) { return x >= 0 && x <= 1; });
}

std::vector<std::uint16_t> quantize_uvs(std::span<const double> uvs) {
  std::vector<std::uint16_t> out(uvs.size());
  for (std::size_t i = 0; i < uvs.size(); ++i)
    out[i] = clamp_round<std::uint16_t>(uvs[i] * kUnsignedShort, 0, kUnsignedShort);
  return out;
}

std::vector<std::int16_t> quantize_signed_uvs(std::span<const double> uvs) {
  std::vector<std::int16_t> out(uvs.size());
  for (std::size_t i = 0; i < uvs.size(); ++i)
    out[i] = clamp_round<std::int16_t>(uvs[i] * kShort, -32767, 32767);
  return out;
}

std::vector<std::uint8_t> quantize_colors(std::span<const double> rgba) {
  std::vector<std::uint8_t> out(rgba.size());
  for (std::size_t i = 0; i < rgba.size(); ++i)
    out[i] = clamp_round<std::uint8_t>(std::clamp(rgba[i], 0.0, 1.0) * 255.0, 0, 255);
  return out;
}

std::vector<std::int16_t> quantize_color_deltas(std::span<const std::uint8_t> base,
                                                std::span<const double> target) {
  std::vector<std::int16_t> out(target.size());
  for (std::size_t i = 0; i < target.size(); ++i)
    out[i] = clamp_round<std::int16_t>((std::clamp(target[i], 0.0, 1.0) - double(base[i]) / 255.0) * kShort,
                                       -kShort, kShort);
  return out;
}

MorphPart codec_ordered(const MorphPart& part) {
  const std::size_t n = part.base.size() / 3;
  MorphPart out;
  out.first = part.first;
  out.last = part.last;
  std::vector<unsigned int> triangles(part.triangles.size());
  meshopt_optimizeVertexCache(triangles.data(), part.triangles.data(), part.triangles.size(), n);
  std::vector<unsigned int> remap(n);
  const std::size_t used =
      meshopt_optimizeVertexFetchRemap(remap.data(), triangles.data(), triangles.size(), n);
  out.triangles.resize(triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i) out.triangles[i] = remap[triangles[i]];
  // Vertices no triangle uses (remap ~0) are dropped: no client shows them.
  auto moved = [&](const std::vector<double>& values, std::size_t width = 3) {
    if (values.empty()) return values;
    std::vector<double> result(width * used);
    for (std::size_t v = 0; v < n; ++v)
      if (remap[v] != ~0u)
        for (std::size_t k = 0; k < width; ++k) result[width * remap[v] + k] = values[width * v + k];
    return result;
  };
  out.base = moved(part.base);
  out.target = moved(part.target);
  out.base_normals = moved(part.base_normals);
  out.target_normals = moved(part.target_normals);
  out.uv_source = moved(part.uv_source, 2);
  out.uv_target = moved(part.uv_target, 2);
  out.color_base = moved(part.color_base, 4);
  out.color_target = moved(part.color_target, 4);
  return out;
}

std::string serialize_gltf(tinygltf::Model& model, bool binary) {
  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  writer.SetImageWriter(nullptr, nullptr);  // images as the model has them (write_gltf_model())
  writer.WriteGltfSceneToStream(&model, stream, /*prettyPrint=*/!binary, /*writeBinary=*/binary);
  return stream.str();
}

std::string serialize_meshopt_gltf(tinygltf::Model model, const MeshoptViews& views, bool binary,
                                   const std::string& path) {
  const std::size_t view_count = model.bufferViews.size();
  std::vector<EncodedView> encoded(view_count);
  std::vector<char> compress(view_count, 0);
  for (const std::set<int>* s : {&views.attributes, &views.triangles})
    for (int v : *s) compress[std::size_t(v)] = 1;
  // Each view is encoded on its own; the results are joined in view order below.
  tbb::parallel_for(std::size_t(0), view_count, [&](std::size_t v) {
    if (compress[v]) encoded[v] = encode_view(model, int(v), views, path);
  });

  // The new buffers[0]: encoded views and the other views' bytes, each 4-byte aligned, in view
  // order. The encoded views keep their offsets, now into the fallback buffer buffers[1].
  const std::vector<unsigned char> fallback = std::move(model.buffers[0].data);
  std::vector<unsigned char> packed;
  nlohmann::json extensions = nlohmann::json::array();
  for (std::size_t v = 0; v < view_count; ++v) {
    while (packed.size() % 4) packed.push_back(0);
    tinygltf::BufferView& view = model.bufferViews[v];
    if (!compress[v]) {
      packed.insert(packed.end(), fallback.begin() + std::ptrdiff_t(view.byteOffset),
                    fallback.begin() + std::ptrdiff_t(view.byteOffset + view.byteLength));
      view.byteOffset = packed.size() - view.byteLength;
      extensions.push_back(nullptr);
      continue;
    }
    const EncodedView& e = encoded[v];
    nlohmann::json extension = {{"buffer", 0},
                                {"byteOffset", packed.size()},
                                {"byteLength", e.bytes.size()},
                                {"byteStride", e.stride},
                                {"count", e.count},
                                {"mode", e.mode}};
    if (e.octahedral) extension["filter"] = "OCTAHEDRAL";
    extensions.push_back(extension);
    packed.insert(packed.end(), e.bytes.begin(), e.bytes.end());
    view.buffer = 1;
  }
  model.buffers[0].data = std::move(packed);
  const std::string name = "EXT_meshopt_compression";
  model.extensionsUsed.push_back(name);
  model.extensionsRequired.push_back(name);  // the fallback buffer holds no data

  // tinygltf 2.7 writes neither bufferView nor buffer extensions: they are added to its JSON.
  std::string text = serialize_gltf(model, binary);
  std::string json_text = text;
  std::vector<unsigned char> bin;
  if (binary) {
    auto get32 = [&](std::size_t at) {
      std::uint32_t x = 0;
      for (int k = 0; k < 4; ++k)
        x |= std::uint32_t(static_cast<unsigned char>(text[at + std::size_t(k)])) << (8 * k);
      return x;
    };
    const std::size_t json_length = get32(12);
    json_text = text.substr(20, json_length);
    const std::size_t bin_at = 20 + json_length;
    if (text.size() >= bin_at + 8) {
      const std::size_t bin_length = get32(bin_at);
      bin.assign(text.begin() + std::ptrdiff_t(bin_at + 8),
                 text.begin() + std::ptrdiff_t(bin_at + 8 + bin_length));
    }
  }
  nlohmann::json j = nlohmann::json::parse(json_text);
  for (std::size_t v = 0; v < view_count; ++v)
    if (!extensions[v].is_null()) j["bufferViews"][v]["extensions"][name] = extensions[v];
  j["buffers"].push_back({{"byteLength", fallback.size()}, {"extensions", {{name, {{"fallback", true}}}}}});
  if (!binary) return j.dump(2);
  // The BIN chunk is buffers[0] padded to 4 bytes; buffers[0].byteLength keeps the unpadded size.
  return glb_bytes(j.dump(), bin);
}

}  // namespace genusmap::io
