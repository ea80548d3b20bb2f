// glTF writer for a mesh with one morph target (see gltf_morph_target_writer.h).
#include "gltf_morph_target_writer.h"

#include <vector>

#include "tinygltf.h"

#include "errors.h"
#include "files.h"
#include "geometry.h"
#include "gltf_buffer.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

std::vector<float> as_floats(std::span<const double> values) { return {values.begin(), values.end()}; }

}  // namespace

void write_morph_target_gltf(const Mesh& base, std::span<const double> target_positions,
                             const std::filesystem::path& path, const std::string& target_name,
                             double weight) {
  const std::string ext = lower_extension(path);
  if (ext != ".glb" && ext != ".gltf")
    throw IoError(file_message(path, "a mesh with a morph target is written as glTF: use .glb or .gltf"));
  const std::size_t n = base.num_vertices();
  if (target_positions.size() != 3 * n)
    throw IoError(file_message(path, "internal error: morph target size does not match the mesh"));

  Mesh target_shape = base;
  for (Index v = 0; v < base.num_vertices(); ++v)
    target_shape.set_position(
        v, {target_positions[3 * v], target_positions[3 * v + 1], target_positions[3 * v + 2]});
  const std::vector<double> normals = vertex_normals(base), target_normals = vertex_normals(target_shape);

  // Float positions are rounded once; deltas are taken between the rounded values so that base +
  // delta reproduces the rounded target exactly, and min/max are of what is stored.
  std::vector<float> positions(3 * n), delta(3 * n), normal_delta(3 * n);
  for (std::size_t v = 0; v < n; ++v) {
    const double p[3] = {base.x()[v], base.y()[v], base.z()[v]};
    for (int k = 0; k < 3; ++k) {
      positions[3 * v + k] = float(p[k]);
      delta[3 * v + k] = float(target_positions[3 * v + k]) - positions[3 * v + k];
      normal_delta[3 * v + k] = float(target_normals[3 * v + k]) - float(normals[3 * v + k]);
    }
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "genusmap";
  BufferBuilder builder(model);
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = builder.add_vec3(positions, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  primitive.attributes["NORMAL"] = builder.add_vec3(as_floats(normals), TINYGLTF_TARGET_ARRAY_BUFFER, false);
  primitive.indices = builder.add_indices(base.triangles());
  primitive.targets.push_back(
      {{"POSITION", builder.add_vec3(delta, TINYGLTF_TARGET_ARRAY_BUFFER, true)},
       {"NORMAL", builder.add_vec3(normal_delta, TINYGLTF_TARGET_ARRAY_BUFFER, false)}});

  tinygltf::Mesh mesh;
  mesh.name = "genusmap metamesh";
  mesh.primitives.push_back(primitive);
  mesh.weights = {weight};
  tinygltf::Value::Array names{tinygltf::Value(target_name)};
  tinygltf::Value::Object extras{{"targetNames", tinygltf::Value(names)}};
  mesh.extras = tinygltf::Value(extras);
  add_mesh_scene(model, std::move(mesh));
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    write_gltf_model(model, temporary, path, ext == ".glb");
  });
}

}  // namespace genusmap::io
