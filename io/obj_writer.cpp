// Wavefront OBJ writer: positions, faces, and closed polylines as `l` lines; 1-based indices.
#include "mesh_io.h"
#include "text_output.h"

namespace genusmap::io {

namespace {

void write_obj(const Mesh& mesh, Polylines polylines, const std::filesystem::path& temporary,
               const std::filesystem::path& target) {
  std::string out = "# genusmap\n";
  out.reserve(std::size_t(mesh.num_vertices()) * 40 + std::size_t(mesh.num_faces()) * 24);
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    out += "v ";
    detail::append_number(out, mesh.x()[v]);
    out += ' ';
    detail::append_number(out, mesh.y()[v]);
    out += ' ';
    detail::append_number(out, mesh.z()[v]);
    out += '\n';
  }
  const auto tri = mesh.triangles();
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      detail::append_number(out, tri[3 * f + k] + 1);
    }
    out += '\n';
  }
  for (const auto& line : polylines) {
    out += 'l';
    for (std::size_t i = 0; i <= line.size(); ++i) {
      out += ' ';
      detail::append_number(out, line[i % line.size()] + 1);
    }
    out += '\n';
  }
  detail::write_bytes(temporary, target, out);
}

const RegisterPlugin kObjWriter{MeshWriter{"obj", {"obj"}, true, write_obj}};

}  // namespace

}  // namespace genusmap::io
