// Object File Format (OFF) writer.
#include "mesh_io.h"
#include "text_output.h"

namespace genusmap::io {

namespace {

void write_off(const Mesh& mesh, Polylines, const std::filesystem::path& temporary,
               const std::filesystem::path& target) {
  std::string out = "OFF\n";
  detail::append_number(out, mesh.num_vertices());
  out += ' ';
  detail::append_number(out, mesh.num_faces());
  out += " 0\n";
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    detail::append_number(out, mesh.x()[v]);
    out += ' ';
    detail::append_number(out, mesh.y()[v]);
    out += ' ';
    detail::append_number(out, mesh.z()[v]);
    out += '\n';
  }
  const auto tri = mesh.triangles();
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    out += '3';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      detail::append_number(out, tri[3 * f + k]);
    }
    out += '\n';
  }
  detail::write_bytes(temporary, target, out);
}

const RegisterPlugin kOffWriter{MeshWriter{"off", {"off"}, false, write_off}};

}  // namespace

}  // namespace genusmap::io
