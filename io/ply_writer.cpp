// Binary little-endian PLY writer with double-precision positions (lossless).
#include <bit>
#include <cstring>

#include "mesh_io.h"
#include "text_output.h"

namespace genusmap::io {

namespace {

static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");

template <class T>
void append_raw(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

void write_ply(const Mesh& mesh, Polylines, const std::filesystem::path& temporary,
               const std::filesystem::path& target) {
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment genusmap\nelement vertex ";
  detail::append_number(out, mesh.num_vertices());
  out += "\nproperty double x\nproperty double y\nproperty double z\nelement face ";
  detail::append_number(out, mesh.num_faces());
  out += "\nproperty list uchar uint vertex_indices\nend_header\n";
  out.reserve(out.size() + std::size_t(mesh.num_vertices()) * 24 + std::size_t(mesh.num_faces()) * 13);
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    append_raw(out, mesh.x()[v]);
    append_raw(out, mesh.y()[v]);
    append_raw(out, mesh.z()[v]);
  }
  const auto tri = mesh.triangles();
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    append_raw(out, std::uint8_t{3});
    for (int k = 0; k < 3; ++k) append_raw(out, tri[3 * f + k]);
  }
  detail::write_bytes(temporary, target, out);
}

const RegisterPlugin kPlyWriter{MeshWriter{"ply", {"ply"}, false, write_ply}};

}  // namespace

}  // namespace genusmap::io
