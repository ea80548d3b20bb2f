#pragma once
/// What a mesh file gives its surface besides positions: texture coordinates, vertex colours and a
/// material. They are kept per face corner, as the file has them, beside the welded `Mesh` (which
/// merges vertices by position, so a UV seam is one vertex there and two corners here). The map
/// carries them onto the metamesh by position (metamesh_attributes.h), so nothing here depends on
/// how the closed-surface gate renumbers or reorients the mesh.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace genusmap {

/// A material as the file names it: what a glTF pbrMetallicRoughness material needs of it.
struct SurfaceMaterial {
  std::string name;
  std::array<double, 4> base_color{1, 1, 1, 1};  ///< linear RGBA factor
  /// The base-colour (diffuse) texture: a path (absolute, resolved against the mesh file's folder)
  /// or, for a texture inside the file (GLB, FBX), its encoded bytes and MIME type. Both empty
  /// without a texture.
  std::string texture_path;
  std::vector<std::uint8_t> texture_bytes;
  std::string texture_mime;  ///< "image/png" or "image/jpeg"
  int texture_uv_set = 0;    ///< which of `uv` the texture reads
  bool has_texture() const { return !texture_path.empty() || !texture_bytes.empty(); }
};

/// The file's triangles as a soup, each corner with its own attributes. Arrays are per face corner
/// in the file's corner order (3 corners per face); an attribute the file does not have is empty.
struct SurfaceAttributes {
  std::vector<double> corner_positions;   ///< 9 per face: the corners' positions (the mesh's exact values)
  std::array<std::vector<double>, 2> uv;  ///< UV sets 0 and 1: 6 per face (u, v per corner), v as glTF
                                          ///< reads it (0 at the top of the image)
  std::vector<double> color;              ///< 12 per face: linear RGBA per corner, in [0, 1]
  bool has_material = false;
  SurfaceMaterial material;           ///< the first material of a face-bearing mesh of the file
  std::size_t materials_dropped = 0;  ///< further distinct materials the file has (not carried)

  std::size_t num_faces() const { return corner_positions.size() / 9; }
  bool has_uv(int set = 0) const { return !uv[set].empty(); }
  bool has_color() const { return !color.empty(); }
  /// Nothing to carry: no UVs, no colours, no material.
  bool empty() const { return uv[0].empty() && uv[1].empty() && color.empty() && !has_material; }
};

}  // namespace genusmap
