// Reading glTF files from untrusted bytes (see gltf_loader.h).
#include "gltf_loader.h"

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "errors.h"
#include "files.h"
#include "mesh_io.h"

namespace genusmap::io {

[[noreturn]] void invalid_gltf(const std::filesystem::path& path, const std::string& defect) {
  throw IoError(file_message(path, "invalid glTF: " + defect));
}

tinygltf::Model load_gltf_model(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(file_message(path, "no such file"));
  if (!std::ifstream(path, std::ios::binary))
    throw IoError(file_message(path, std::string("cannot open: ") + std::strerror(errno)));
  const std::string bytes = file_bytes(path);
  if (bytes.empty()) throw IoError(file_message(path, "the file is empty"));

  tinygltf::TinyGLTF loader;
  // Images are kept as the file has them (bufferView or URI), not decoded: no reader of genusmap
  // needs pixels, and an undecodable image must not make the mesh unreadable.
  loader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int,
                           const unsigned char*, int, void*) { return true; },
                        nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = path.has_parent_path() ? path.parent_path().string() : std::string(".");
  // A GLB is told by its magic, whatever the extension says.
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  bool loaded = false;
  try {
    loaded = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                                  reinterpret_cast<const unsigned char*>(bytes.data()),
                                                  unsigned(bytes.size()), base_dir)
                    : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), unsigned(bytes.size()),
                                                 base_dir);
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!loaded) invalid_gltf(path, err.empty() ? "cannot parse" : err);
  return model;
}

std::vector<std::string> gltf_extensions_used(const std::filesystem::path& path) {
  const std::string bytes = file_bytes(path);
  std::string_view json = bytes;
  if (bytes.size() >= 20 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    std::uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);  // GLB is little-endian, as every supported host
    if (length > bytes.size() - 20) return {};
    json = std::string_view(bytes).substr(20, length);
  }
  std::vector<std::string> used;
  const nlohmann::json j = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("extensionsUsed") || !j["extensionsUsed"].is_array()) return used;
  for (const auto& e : j["extensionsUsed"])
    if (e.is_string()) used.push_back(e.get<std::string>());
  return used;
}

std::vector<double> read_gltf_accessor(const tinygltf::Model& model, int index,
                                       const std::filesystem::path& path) {
  if (index < 0 || std::size_t(index) >= model.accessors.size())
    invalid_gltf(path, "accessor index out of range");
  const tinygltf::Accessor& accessor = model.accessors[index];
  const std::string where = "accessor " + std::to_string(index);
  if (accessor.sparse.isSparse)
    throw IoError(file_message(path, where + " is sparse, which is not supported"));
  const int components = tinygltf::GetNumComponentsInType(uint32_t(accessor.type));
  const int component_bytes = tinygltf::GetComponentSizeInBytes(uint32_t(accessor.componentType));
  if (components <= 0 || component_bytes <= 0) invalid_gltf(path, where + " has an unknown type");
  // Zero-filled accessors (no bufferView) only make sense with sparse data, refused above.
  if (accessor.bufferView < 0)
    throw IoError(file_message(path, where + " has no bufferView, which is not supported"));
  if (std::size_t(accessor.bufferView) >= model.bufferViews.size())
    invalid_gltf(path, where + ": bufferView out of range");
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  if (view.buffer < 0 || std::size_t(view.buffer) >= model.buffers.size())
    invalid_gltf(path, where + ": buffer out of range");
  const auto& buffer = model.buffers[view.buffer].data;
  if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset)
    invalid_gltf(path, where + ": bufferView outside its buffer");
  const int stride = accessor.ByteStride(view);
  const std::size_t element = std::size_t(components) * component_bytes;
  if (stride <= 0) invalid_gltf(path, where + ": invalid byte stride");
  if (accessor.count > 0) {
    const std::size_t room = view.byteLength;
    if (accessor.byteOffset > room || element > room - accessor.byteOffset ||
        accessor.count - 1 > (room - accessor.byteOffset - element) / std::size_t(stride))
      invalid_gltf(path, where + " reaches outside its bufferView");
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
          invalid_gltf(path, where + " has an unknown component type");
      }
      values[i * components + c] = x;
    }
  return values;
}

}  // namespace genusmap::io
