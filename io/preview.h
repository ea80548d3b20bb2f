#pragma once
/// A contact sheet of morph keyframes (`genusmap morph --preview SHEET.png`): each keyframe drawn
/// into a square tile of one image by a small CPU rasterizer, so that a person or an asset browser
/// sees the morph without opening a viewer.
///
/// Every tile is seen through the same orthographic camera, looking along the view orientation and
/// fitted to the bounding box of all frames together, so tiles compare and motion shows. Triangles
/// are filled at pixel centres after snapping vertices to 1/256 pixel, with exact integer edge
/// functions and a top-left rule: triangles sharing an edge leave no crack and draw no pixel twice.
/// A depth buffer keeps the nearest surface; shading is Lambert with the light at the viewer plus
/// an ambient term, interpolated from area-weighted vertex normals. Faces seen from behind (inside
/// a clipped keyframe, through its rim) get their own darker colour. The image depends only on the
/// input, never on the number of threads.
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "mesh.h"
#include "orientation.h"
#include "surface_attributes.h"

namespace genusmap::io {

/// An image a frame is textured with: 8-bit RGB, rows top to bottom (glTF's v = 0 at the top).
struct PreviewTexture {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

/// The texture of a material (its file, or its bytes inside the mesh file), decoded (PNG, JPEG,
/// and the other formats stb_image reads). \throw IoError naming the file when it cannot be read
/// or decoded, or is larger than 16384 pixels a side.
PreviewTexture load_preview_texture(const SurfaceMaterial& material);

/// One tile of the sheet: a triangle surface, closed or open.
struct PreviewFrame {
  std::vector<double> positions;  ///< 3 per vertex, xyz, finite; vertices no triangle uses are
                                  ///< ignored (also by the camera fit)
  std::vector<Index> triangles;   ///< 3 per face, counter-clockwise seen from outside
  double time = 0;                ///< seconds, >= 0: the progress bar at the tile's bottom shows
                                  ///< time / (largest time of the sheet)
  /// Textures, when the options have them: faces seen from outside take (1 - blend) x the source
  /// texture at uv_source + blend x the target texture at uv_target (2 per vertex each; one of
  /// the two may be empty, its texture then counts as the plain front colour), times `colors`
  /// (4 per vertex, RGBA in [0, 1]) when given. Vertices at the same position share one normal.
  std::vector<double> uv_source, uv_target, colors;
  double blend = 0;
};

using Rgb = std::array<std::uint8_t, 3>;

struct PreviewOptions {
  /// Rows: screen x (right), screen y (up), depth (toward the viewer); the camera looks along -depth.
  Orientation view = Orientation::standard();
  int tile = 256;            ///< tile width and height in pixels, 16..4096
  int columns = 0;           ///< tiles per row; 0: all in one row up to 4 frames, else ceil(sqrt(#frames));
                             ///< more than #frames is taken as #frames
  bool separators = true;    ///< a 1-pixel line between neighbouring tiles
  bool progress_bar = true;  ///< drawn when some frame has time > 0
  Rgb background = {36, 40, 48};
  Rgb front = {222, 196, 160};  ///< faces seen from outside, at full light
  Rgb back = {118, 92, 170};    ///< faces seen from inside, at full light
  /// The two inputs' textures for frames with UVs (null: none); not owned.
  const PreviewTexture* source_texture = nullptr;
  const PreviewTexture* target_texture = nullptr;
};

/// The camera all tiles of a sheet share. Screen point (x, y) (the view's rows 0 and 1 applied to
/// a position) lands at tile pixel coordinates
///   (tile / 2 + (x - centre_x) * pixels_per_unit,  tile / 2 - (y - centre_y) * pixels_per_unit),
/// y down, pixel (i, j) covering [i, i + 1) x [j, j + 1) and sampled at its centre. The frames'
/// joint bounding box fills the tile less a margin of 6% (at least 2 pixels) on every side.
struct PreviewCamera {
  double centre_x = 0, centre_y = 0;    ///< middle of the joint bounding box in screen x, y
  double pixels_per_unit = 1;           ///< 1 when the box is a single point or there is no triangle
  double depth_min = 0, depth_max = 0;  ///< joint depth range (toward the viewer)
};

/// An 8-bit RGB image, rows top to bottom: pixel (i, j) at rgb[3 * (j * width + i)].
struct PreviewImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

/// The shared camera of render_preview_sheet() for these frames (only vertices that triangles use
/// count). \throw InvalidInput as render_preview_sheet().
PreviewCamera fit_preview_camera(std::span<const PreviewFrame> frames, const PreviewOptions& options);

/// Frame k in tile (k % columns, k / columns); width = columns * tile, height = rows * tile, cells
/// after the last frame left as background. Triangles with a zero-area projection or a repeated
/// vertex draw nothing.
/// \throw InvalidInput when there is no frame, a frame's arrays are not whole triples, a position
///        is not finite (or too large to rotate), an index is out of range, a time is negative or
///        not finite, the view rotation is not finite, tile lies outside 16..4096, columns < 0,
///        or the sheet would exceed 32768 pixels a side or 2^28 pixels in all.
PreviewImage render_preview_sheet(std::span<const PreviewFrame> frames, const PreviewOptions& options);

/// Renders the sheet and writes it as an 8-bit RGB PNG, atomically (a temporary file beside it,
/// renamed onto it); the same input gives the same bytes.
/// \throw InvalidInput as render_preview_sheet() (nothing is written then); IoError naming the
///        file when the extension is not .png or the file cannot be written (no file is left).
void write_preview_png(std::span<const PreviewFrame> frames, const PreviewOptions& options,
                       const std::filesystem::path& path);

}  // namespace genusmap::io
