#pragma once
/// A mesh with its attributes as a textured Wavefront OBJ, the way modelling tools hand assets on:
/// OBJ (`v` with the colour when there is one, `vt` per distinct corner UV, `f v/vt`), an MTL
/// beside it naming the base colour and its texture, and the texture image. `genusmap generate
/// --textured` writes its test and demo assets with it.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "mesh.h"
#include "surface_attributes.h"

namespace genusmap::io {

/// Writes OBJ + MTL (same name, `.mtl`); the MTL's `map_Kd` is `attributes.material.texture_path`
/// relative to the OBJ's folder when it has one. Every file is written atomically.
/// Without UV set 0 the faces are `f v` and the MTL has no texture.
/// \pre attributes per corner of `mesh`'s faces (same order).
/// \throw IoError when a file cannot be written.
void write_textured_obj(const Mesh& mesh, const SurfaceAttributes& attributes,
                        const std::filesystem::path& obj);

/// A generated texture for a 3 x 2 atlas (box_projected_attributes): each slot its own hue with a
/// checkerboard of `cells` x `cells` squares, so a render shows which slot and where in it a
/// pixel samples; `palette` (0..5) turns the hues round the slots, so two generated assets
/// differ. RGB, 8 bits, `size` x `size` pixels, as PNG bytes.
std::string checker_texture_png(int size = 256, int cells = 8, int palette = 0);

/// PNG bytes of an RGB (channels 3) or RGBA (4) image, rows top to bottom.
/// \throw IoError when encoding fails.
std::string encode_png(int width, int height, int channels, const std::uint8_t* pixels);

}  // namespace genusmap::io
