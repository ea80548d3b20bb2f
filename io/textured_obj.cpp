#include "textured_obj.h"

#include <array>
#include <cmath>
#include <map>

#include "errors.h"
#include "mesh_io.h"
#include "text_output.h"

namespace genusmap::io {

void write_textured_obj(const Mesh& mesh, const SurfaceAttributes& attributes,
                        const std::filesystem::path& obj) {
  std::filesystem::path mtl = obj;
  mtl.replace_extension(".mtl");
  const std::string material = attributes.material.name.empty() ? "material" : attributes.material.name;
  std::string out = "# genusmap\nmtllib " + mtl.filename().string() + "\n";
  // A vertex's colour: that of its first corner (a vertex colour is one per vertex in OBJ).
  std::vector<const double*> color(mesh.num_vertices(), nullptr);
  if (attributes.has_color())
    for (std::size_t c = 0; c < 3 * std::size_t(mesh.num_faces()); ++c)
      if (!color[mesh.vertex(Index(c))]) color[mesh.vertex(Index(c))] = &attributes.color[4 * c];
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    out += "v";
    for (int k = 0; k < 3; ++k) out += ' ', detail::append_number(out, mesh.position(v)[k]);
    if (color[v])
      for (int k = 0; k < 3; ++k) out += ' ', detail::append_number(out, color[v][k]);
    out += '\n';
  }
  // OBJ's v runs up the image; the attributes' v (glTF's) runs down.
  std::map<std::array<double, 2>, Index> uv_index;
  std::vector<Index> corner_uv(attributes.has_uv(0) ? 3 * std::size_t(mesh.num_faces()) : 0);
  for (std::size_t c = 0; c < corner_uv.size(); ++c) {
    const std::array<double, 2> uv{attributes.uv[0][2 * c], 1 - attributes.uv[0][2 * c + 1]};
    const auto [at, added] = uv_index.emplace(uv, Index(uv_index.size()));
    if (added) {
      out += "vt ";
      detail::append_number(out, uv[0]);
      out += ' ';
      detail::append_number(out, uv[1]);
      out += '\n';
    }
    corner_uv[c] = at->second;
  }
  out += "usemtl " + material + "\n";
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    out += 'f';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      detail::append_number(out, mesh.vertex(3 * f + k) + 1);
      if (corner_uv.empty()) continue;
      out += '/';
      detail::append_number(out, corner_uv[3 * f + k] + 1);
    }
    out += '\n';
  }
  std::string m = "# genusmap\nnewmtl " + material + "\nKd";
  for (int k = 0; k < 3; ++k) m += ' ', detail::append_number(m, attributes.material.base_color[k]);
  m += "\n";
  if (!attributes.material.texture_path.empty()) {
    const std::filesystem::path texture = attributes.material.texture_path;
    m += "map_Kd " +
         std::filesystem::path(texture)
             .lexically_relative(std::filesystem::absolute(obj).parent_path())
             .string() +
         "\n";
  }
  write_atomically(mtl,
                   [&](const std::filesystem::path& temporary) { detail::write_bytes(temporary, mtl, m); });
  write_atomically(obj,
                   [&](const std::filesystem::path& temporary) { detail::write_bytes(temporary, obj, out); });
}

std::string checker_texture_png(int size, int cells, int palette) {
  // One hue per atlas slot (3 across, 2 down), the checker's dark squares at 55% of it.
  static constexpr std::array<std::array<int, 3>, 6> kSlot{
      {{230, 60, 50}, {60, 170, 70}, {50, 90, 220}, {235, 190, 40}, {170, 70, 200}, {40, 190, 200}}};
  std::vector<std::uint8_t> rgb(3 * std::size_t(size) * size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int slot = (std::min(2, 3 * x / size) + 3 * std::min(1, 2 * y / size) + palette) % 6;
      const int cx = (3 * cells * x / size) % cells, cy = (2 * cells * y / size) % cells;
      const bool dark = (cx + cy) % 2 == 1;
      for (int k = 0; k < 3; ++k)
        rgb[3 * (std::size_t(y) * size + x) + k] =
            std::uint8_t(dark ? kSlot[slot][k] * 55 / 100 : kSlot[slot][k]);
    }
  return encode_png(size, size, 3, rgb.data());
}

}  // namespace genusmap::io
