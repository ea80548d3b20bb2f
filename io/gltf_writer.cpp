// glTF 2.0 writer through tinygltf: GLB for .glb, one self-contained .gltf (embedded buffer) for
// .gltf. A static mesh: float positions with exact min/max, unit normals, 32-bit indices; closed
// polylines as LINE_STRIP primitives sharing the positions.
#include <cstring>
#include <limits>

#include "tinygltf.h"

#include "geometry.h"
#include "gltf_buffer.h"
#include "mesh_io.h"
#include "text_output.h"

namespace genusmap::io {

namespace {

void write_gltf(const Mesh& mesh, Polylines polylines, const std::filesystem::path& temporary,
                const std::filesystem::path& target) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "genusmap";
  BufferBuilder builder(model);

  std::vector<float> positions(3 * std::size_t(mesh.num_vertices()));
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    positions[3 * v] = float(mesh.x()[v]);
    positions[3 * v + 1] = float(mesh.y()[v]);
    positions[3 * v + 2] = float(mesh.z()[v]);
  }
  const std::vector<double> normals_d = vertex_normals(mesh);
  std::vector<float> normals(normals_d.begin(), normals_d.end());

  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;  // tinygltf's default (-1) is not valid glTF
  primitive.attributes["POSITION"] = builder.add_vec3(positions, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  primitive.attributes["NORMAL"] = builder.add_vec3(normals, TINYGLTF_TARGET_ARRAY_BUFFER, false);
  primitive.indices = builder.add_indices(mesh.triangles());

  tinygltf::Mesh gltf_mesh;
  gltf_mesh.name = "genusmap";
  gltf_mesh.primitives.push_back(primitive);
  for (const auto& line : polylines) {
    std::vector<Index> strip(line.begin(), line.end());
    strip.push_back(line.front());  // closed
    tinygltf::Primitive lines;
    lines.mode = TINYGLTF_MODE_LINE_STRIP;
    lines.attributes["POSITION"] = primitive.attributes["POSITION"];
    lines.indices = builder.add_indices(strip);
    gltf_mesh.primitives.push_back(lines);
  }
  add_mesh_scene(model, std::move(gltf_mesh));
  const std::string ext = target.extension().string();
  write_gltf_model(model, temporary, target, ext != ".gltf" && ext != ".GLTF");
}

const RegisterPlugin kGltfWriter{MeshWriter{"gltf", {"glb", "gltf"}, true, write_gltf}};

}  // namespace

}  // namespace genusmap::io
