#pragma once
// Internal to the glTF plugins: packs typed arrays into the single buffer of a tinygltf model.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <span>
#include <vector>

#include "tinygltf.h"

#include "errors.h"
#include "mesh.h"
#include "mesh_io.h"

namespace genusmap::io {

/// Appends typed arrays to the model's single buffer (only buffers[0] goes into a GLB's BIN chunk)
/// and returns accessor indices.
class GENUSMAP_GLTF_INTERNAL BufferBuilder {
public:
  explicit BufferBuilder(tinygltf::Model& model) : model_(model) {
    if (model_.buffers.empty()) model_.buffers.emplace_back();
  }

  int add_vec3(const std::vector<float>& values, int target, bool with_bounds) {
    const int accessor = add_accessor(values.data(), values.size() * sizeof(float), target,
                                      TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, values.size() / 3);
    if (with_bounds) {
      std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -lo[0]);
      for (std::size_t i = 0; i < values.size(); ++i) {
        lo[i % 3] = std::min(lo[i % 3], double(values[i]));
        hi[i % 3] = std::max(hi[i % 3], double(values[i]));
      }
      model_.accessors[accessor].minValues = lo;
      model_.accessors[accessor].maxValues = hi;
    }
    return accessor;
  }

  int add_scalars(const std::vector<float>& values, bool with_bounds) {
    const int accessor = add_accessor(values.data(), values.size() * sizeof(float), 0,
                                      TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, values.size());
    if (with_bounds && !values.empty()) {
      double lo = values[0], hi = values[0];
      for (float x : values) lo = std::min(lo, double(x)), hi = std::max(hi, double(x));
      model_.accessors[accessor].minValues = {lo};
      model_.accessors[accessor].maxValues = {hi};
    }
    return accessor;
  }

  /// Float vertex attributes of `type` (TINYGLTF_TYPE_VEC2, VEC4...), tightly packed.
  int add_floats(const std::vector<float>& values, int type, int target) {
    const std::size_t components = std::size_t(tinygltf::GetNumComponentsInType(std::uint32_t(type)));
    return add_accessor(values.data(), values.size() * sizeof(float), target, TINYGLTF_COMPONENT_TYPE_FLOAT,
                        type, values.size() / components);
  }

  /// A bufferView of raw bytes without accessor and target (an image's), 4-byte aligned.
  int add_view(std::span<const std::uint8_t> bytes) {
    add_bytes(bytes.data(), bytes.size(), 0, 0);
    return int(model_.bufferViews.size()) - 1;
  }

  int add_indices(std::span<const Index> indices) {
    return add_accessor(indices.data(), indices.size() * sizeof(Index), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER,
                        TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());
  }

  /// Integer vertex attributes (KHR_mesh_quantization): `count` elements of `type` x `component`,
  /// each padded to `stride` bytes (a multiple of 4, as the extension requires of every element).
  /// \pre values.size() * sizeof(T) == count * stride.
  template <typename T>
  int add_strided(const std::vector<T>& values, int target, int component, int type, std::size_t count,
                  int stride, bool normalized) {
    const int accessor =
        add_accessor(values.data(), values.size() * sizeof(T), target, component, type, count, stride);
    model_.accessors[accessor].normalized = normalized;
    return accessor;
  }

  /// 16-bit indices, for a part of fewer than 65535 vertices (65535 would be primitive restart).
  int add_short_indices(std::span<const Index> indices) {
    std::vector<std::uint16_t> shorts(indices.begin(), indices.end());
    return add_accessor(shorts.data(), shorts.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER,
                        TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, shorts.size());
  }

private:
  void add_bytes(const void* data, std::size_t bytes, int target, int stride) {
    auto& buffer = model_.buffers[0].data;
    while (buffer.size() % 4) buffer.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buffer.size();
    view.byteLength = bytes;
    view.target = target;
    view.byteStride = std::size_t(stride);  // 0 (tightly packed) is not written
    buffer.resize(buffer.size() + bytes);
    std::memcpy(buffer.data() + view.byteOffset, data, bytes);
    model_.bufferViews.push_back(view);
  }

  int add_accessor(const void* data, std::size_t bytes, int target, int component, int type,
                   std::size_t count, int stride = 0) {
    add_bytes(data, bytes, target, stride);
    tinygltf::Accessor accessor;
    accessor.bufferView = int(model_.bufferViews.size()) - 1;
    accessor.componentType = component;
    accessor.type = type;
    accessor.count = count;
    model_.accessors.push_back(accessor);
    return int(model_.accessors.size()) - 1;
  }

  tinygltf::Model& model_;
};

/// One node showing model.meshes[mesh], named as it, in a scene that becomes the default one.
inline void add_mesh_node_scene(tinygltf::Model& model, int mesh) {
  tinygltf::Node node;
  node.mesh = mesh;
  node.name = model.meshes[std::size_t(mesh)].name;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(int(model.nodes.size()) - 1);
  model.scenes.push_back(scene);
  model.defaultScene = int(model.scenes.size()) - 1;
}

/// Adds `mesh` to the model with one node showing it, in the default scene.
inline void add_mesh_scene(tinygltf::Model& model, tinygltf::Mesh mesh) {
  model.meshes.push_back(std::move(mesh));
  add_mesh_node_scene(model, int(model.meshes.size()) - 1);
}

/// Writes the model as GLB (binary) or as one .gltf with the buffer embedded (pretty JSON).
inline void write_gltf_model(tinygltf::Model& model, const std::filesystem::path& temporary,
                             const std::filesystem::path& target, bool binary) {
  tinygltf::TinyGLTF writer;
  // Images are written as the model has them (a bufferView or a URI): tinygltf's own image writer
  // would re-encode pixel data the model does not hold.
  writer.SetImageWriter(nullptr, nullptr);
  if (!writer.WriteGltfSceneToFile(&model, temporary.string(), /*embedImages=*/true, /*embedBuffers=*/true,
                                   /*prettyPrint=*/!binary, /*writeBinary=*/binary))
    throw IoError(file_message(target, "cannot write glTF"));
}

}  // namespace genusmap::io
