// The contact-sheet rasterizer of preview.h and its PNG output (stb_image_write, compiled into
// this file only, with internal linkage so it cannot meet the copy inside libtinygltf).
#include "preview.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "errors.h"
#include "files.h"
#include "mesh_io.h"
#include "text_output.h"
#include "textured_obj.h"

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <stb/stb_image_write.h>
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

namespace genusmap::io {

namespace {

// Vertices snap to 1/256 pixel: at 4096-pixel tiles coordinates stay below 2^20 and edge functions
// below 2^42, exact in 64-bit integers (and in doubles, for the barycentric weights).
constexpr int kSubpixelBits = 8;
constexpr std::int64_t kSubpixel = std::int64_t{1} << kSubpixelBits;
constexpr std::int64_t kHalfPixel = kSubpixel / 2;

constexpr int kMinimumTile = 16, kMaximumTile = 4096;
constexpr std::int64_t kMaximumSide = 32768, kMaximumPixels = std::int64_t{1} << 28;
constexpr double kMarginFraction = 0.06, kMinimumMargin = 2;
constexpr double kAmbient = 0.25;  // light that reaches a face seen edge-on
constexpr Rgb kSeparator = {72, 78, 90};
constexpr Rgb kBarTrack = {58, 63, 74}, kBarFill = {190, 196, 210};

std::string frame_name(std::size_t k) { return "preview frame " + std::to_string(k); }

void check_input(std::span<const PreviewFrame> frames, const PreviewOptions& options) {
  if (frames.empty()) throw InvalidInput("a preview needs at least one frame");
  if (options.tile < kMinimumTile || options.tile > kMaximumTile)
    throw InvalidInput("preview tile size " + std::to_string(options.tile) + " lies outside " +
                       std::to_string(kMinimumTile) + ".." + std::to_string(kMaximumTile) + " pixels");
  if (!options.view.rotation.allFinite())
    throw InvalidInput("the preview view rotation has a non-finite entry");
  if (options.columns < 0)
    throw InvalidInput("preview columns " + std::to_string(options.columns) + " is negative");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const PreviewFrame& frame = frames[k];
    if (frame.positions.size() % 3 != 0)
      throw InvalidInput(frame_name(k) + ": " + std::to_string(frame.positions.size()) +
                         " position values, not 3 per vertex");
    if (frame.triangles.size() % 3 != 0)
      throw InvalidInput(frame_name(k) + ": " + std::to_string(frame.triangles.size()) +
                         " triangle indices, not 3 per face");
    for (std::size_t i = 0; i < frame.positions.size(); ++i)
      if (!std::isfinite(frame.positions[i]))
        throw InvalidInput(frame_name(k) + ": vertex " + std::to_string(i / 3) +
                           " has a non-finite coordinate");
    const std::size_t vertices = frame.positions.size() / 3;
    for (const auto& [values, width, what] :
         {std::tuple{&frame.uv_source, 2, "source UV"}, std::tuple{&frame.uv_target, 2, "target UV"},
          std::tuple{&frame.colors, 4, "colour"}}) {
      if (!values->empty() && values->size() != std::size_t(width) * vertices)
        throw InvalidInput(frame_name(k) + ": " + std::to_string(values->size()) + " " + what +
                           " values for " + std::to_string(vertices) + " vertices");
      for (const double x : *values)
        if (!std::isfinite(x))
          throw InvalidInput(frame_name(k) + ": a " + std::string(what) + " value is not finite");
    }
    if (!std::isfinite(frame.blend)) throw InvalidInput(frame_name(k) + ": the texture blend is not finite");
    for (std::size_t c = 0; c < frame.triangles.size(); ++c)
      if (frame.triangles[c] >= vertices)
        throw InvalidInput(frame_name(k) + ": face " + std::to_string(c / 3) + " refers to vertex " +
                           std::to_string(frame.triangles[c]) + " of " + std::to_string(vertices));
    if (!std::isfinite(frame.time) || frame.time < 0)
      throw InvalidInput(frame_name(k) + ": time " + std::to_string(frame.time) +
                         " is not a finite number of seconds >= 0");
  }
}

double margin_pixels(int tile) { return std::max(kMinimumMargin, kMarginFraction * tile); }

/// Vertex v in the view's frame: screen x, screen y (up), depth (toward the viewer). Both the
/// camera fit and the rasterizer go through here, so they see the same bits.
Eigen::Vector3d screen_point(const Eigen::Matrix3d& view, std::span<const double> positions, Index v) {
  const Eigen::Vector3d p(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
  return view * p;
}

PreviewCamera fit_camera(std::span<const PreviewFrame> frames, const PreviewOptions& options) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  Eigen::Vector3d low = Eigen::Vector3d::Constant(kInfinity), high = Eigen::Vector3d::Constant(-kInfinity);
  std::vector<char> used;
  for (const PreviewFrame& frame : frames) {
    used.assign(frame.positions.size() / 3, 0);
    for (Index v : frame.triangles) used[v] = 1;
    for (Index v = 0; v < used.size(); ++v)
      if (used[v]) {
        const Eigen::Vector3d s = screen_point(options.view.rotation, frame.positions, v);
        if (!s.allFinite())
          throw InvalidInput(
              "preview frame coordinates are too large to draw (beyond a double once rotated)");
        low = low.cwiseMin(s);
        high = high.cwiseMax(s);
      }
  }
  PreviewCamera camera;
  if (!(low.x() <= high.x())) return camera;  // no triangle in any frame
  const Eigen::Vector3d extent = high - low;
  if (!extent.allFinite())
    throw InvalidInput("preview frames span more than a double can hold: coordinates too large to draw");
  camera.centre_x = 0.5 * low.x() + 0.5 * high.x();
  camera.centre_y = 0.5 * low.y() + 0.5 * high.y();
  camera.depth_min = low.z();
  camera.depth_max = high.z();
  const double size = std::max(extent.x(), extent.y());
  // A box too small to scale up (a point, or a subnormal extent) draws nothing: all its
  // triangles are degenerate at any scale a double can hold.
  const double scale = (options.tile - 2 * margin_pixels(options.tile)) / size;
  if (size > 0 && std::isfinite(scale)) camera.pixels_per_unit = scale;
  return camera;
}

struct SheetLayout {
  int columns = 1, rows = 1;
};

SheetLayout sheet_layout(std::size_t frames, const PreviewOptions& options) {
  std::int64_t columns = options.columns;
  const std::int64_t n = std::int64_t(frames);
  if (columns == 0) {
    if (n <= 4) {
      columns = n;
    } else {
      columns = 1;
      while (columns * columns < n) ++columns;
    }
  }
  columns = std::min(columns, n);
  const std::int64_t rows = (n + columns - 1) / columns;
  const std::int64_t width = columns * options.tile, height = rows * options.tile;
  if (width > kMaximumSide || height > kMaximumSide || width * height > kMaximumPixels)
    throw InvalidInput("the preview sheet would be " + std::to_string(width) + " x " +
                       std::to_string(height) + " pixels, more than " + std::to_string(kMaximumSide) +
                       " a side or 2^28 in all");
  return {int(columns), int(rows)};
}

/// One edge p -> q of a triangle wound so that its interior lies where every edge function is
/// positive. value, at the current pixel centre, is twice the signed area of the triangle (p, q,
/// centre) in (1/256 pixel)^2: the unnormalised barycentric weight of the vertex across the edge.
struct Edge {
  std::int64_t value = 0;
  std::int64_t step_x = 0, step_y = 0;  // change per pixel to the right, per pixel down
  std::int64_t bias = 0;                // 0 on a top or left edge, else -1 (top-left fill rule)

  Edge(std::int64_t px, std::int64_t py, std::int64_t qx, std::int64_t qy, std::int64_t x, std::int64_t y)
      : value((qx - px) * (y - py) - (qy - py) * (x - px)),
        step_x(-(qy - py) * kSubpixel),
        step_y((qx - px) * kSubpixel),
        // In this winding (clockwise on the y-down raster) a left edge runs upward and a top edge
        // runs exactly horizontally to the right; a pixel centre on a shared edge belongs to the
        // triangle for which that edge is top or left, so it is drawn exactly once.
        bias((qy < py || (qy == py && qx > px)) ? 0 : -1) {}
  bool covers(std::int64_t w) const { return w + bias >= 0; }
};

/// Scratch arrays of one rendering task, reused from tile to tile.
struct TileScratch {
  std::vector<char> used;                       // per vertex: some triangle refers to it
  std::vector<double> screen;                   // 3 per vertex: screen x, y, depth
  std::vector<std::int64_t> x, y;               // snapped tile coordinates, 1/256 pixel, y down
  std::vector<double> depth;                    // 0 at the sheet's farthest point, 1 at its nearest
  std::vector<double> normal;                   // 3 per vertex: summed face normals (area-weighted)
  std::vector<double> front_light, back_light;  // Lambert factor seen from outside / inside
  std::vector<float> depth_buffer;
};

std::uint8_t shaded(std::uint8_t channel, double shade) {
  return std::uint8_t(std::min(255.0, channel * shade + 0.5));
}

class TileCanvas {
public:
  TileCanvas(PreviewImage& image, int column, int row, int tile)
      : image_(image), left_(column * tile), top_(row * tile), tile_(tile) {}

  void set(int i, int j, const Rgb& colour) {
    std::uint8_t* p =
        &image_.rgb[3 * (std::size_t(top_ + j) * std::size_t(image_.width) + std::size_t(left_ + i))];
    p[0] = colour[0], p[1] = colour[1], p[2] = colour[2];
  }
  void fill(int i0, int j0, int i1, int j1, const Rgb& colour) {
    for (int j = j0; j < j1; ++j)
      for (int i = i0; i < i1; ++i) set(i, j, colour);
  }
  int tile() const { return tile_; }

private:
  PreviewImage& image_;
  int left_, top_, tile_;
};

/// Projects, snaps and lights the frame's vertices (only those triangles use).
void prepare_vertices(const PreviewFrame& frame, const PreviewCamera& camera, const PreviewOptions& options,
                      TileScratch& s) {
  const Index n = Index(frame.positions.size() / 3);
  s.screen.assign(3 * std::size_t(n), 0);
  s.x.assign(n, 0);
  s.y.assign(n, 0);
  s.depth.assign(n, 0);
  s.normal.assign(3 * std::size_t(n), 0);
  s.front_light.assign(n, 0);
  s.back_light.assign(n, 0);
  s.used.assign(n, 0);
  for (Index v : frame.triangles) s.used[v] = 1;
  const double half = 0.5 * options.tile;
  const double depth_range = camera.depth_max - camera.depth_min;
  for (Index v = 0; v < n; ++v) {
    if (!s.used[v]) continue;
    const Eigen::Vector3d p = screen_point(options.view.rotation, frame.positions, v);
    s.screen[3 * v] = p.x(), s.screen[3 * v + 1] = p.y(), s.screen[3 * v + 2] = p.z();
    const double px = half + (p.x() - camera.centre_x) * camera.pixels_per_unit;
    const double py = half - (p.y() - camera.centre_y) * camera.pixels_per_unit;
    s.x[v] = std::llround(px * double(kSubpixel));
    s.y[v] = std::llround(py * double(kSubpixel));
    s.depth[v] = depth_range > 0 ? (p.z() - camera.depth_min) / depth_range : 0;
  }
  const auto& t = frame.triangles;
  for (std::size_t f = 0; f < t.size() / 3; ++f) {
    const Index a = t[3 * f], b = t[3 * f + 1], c = t[3 * f + 2];
    const Eigen::Vector3d pa(&s.screen[3 * a]), pb(&s.screen[3 * b]), pc(&s.screen[3 * c]);
    const Eigen::Vector3d n_f = (pb - pa).cross(pc - pa);
    for (Index v : {a, b, c})
      for (int k = 0; k < 3; ++k) s.normal[3 * v + k] += n_f[k];
  }
  // A textured frame's vertices are split at its UV seams: vertices at one position share a normal.
  if (!frame.uv_source.empty() || !frame.uv_target.empty()) {
    std::vector<Index> order;
    for (Index v = 0; v < n; ++v)
      if (s.used[v]) order.push_back(v);
    auto key = [&](Index v) { return std::tuple(s.screen[3 * v], s.screen[3 * v + 1], s.screen[3 * v + 2]); };
    std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return key(a) < key(b); });
    for (std::size_t i = 0; i < order.size();) {
      std::size_t j = i;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (; j < order.size() && key(order[j]) == key(order[i]); ++j)
        sum += Eigen::Vector3d(&s.normal[3 * order[j]]);
      for (std::size_t k = i; k < j; ++k)
        for (int d = 0; d < 3; ++d) s.normal[3 * order[k] + d] = sum[d];
      i = j;
    }
  }
  // The light sits at the viewer: a face's brightness is its normal's depth component, of the
  // outward normal seen from outside and of the inward one seen from inside.
  for (Index v = 0; v < n; ++v) {
    const Eigen::Vector3d n_v(&s.normal[3 * v]);
    const double length = n_v.norm();
    if (!(length > 0)) continue;
    s.front_light[v] = std::max(0.0, n_v.z() / length);
    s.back_light[v] = std::max(0.0, -n_v.z() / length);
  }
}

/// Whether front faces of the frame are drawn from textures.
bool texture_frame(const PreviewFrame& frame, const PreviewOptions& options) {
  return (options.source_texture && !frame.uv_source.empty()) ||
         (options.target_texture && !frame.uv_target.empty());
}

/// The texel at uv (wrapping, as glTF's default REPEAT sampler), nearest, as doubles.
Eigen::Vector3d texel(const PreviewTexture& t, double u, double v) {
  const double x = (u - std::floor(u)) * t.width, y = (v - std::floor(v)) * t.height;
  const int i = std::clamp(int(x), 0, t.width - 1), j = std::clamp(int(y), 0, t.height - 1);
  const std::uint8_t* p = &t.rgb[3 * (std::size_t(j) * t.width + i)];
  return {double(p[0]), double(p[1]), double(p[2])};
}

/// A textured front pixel: the two textures blended by the frame's weight, times the vertex
/// colours; w: the barycentric weights of the triangle's vertices abc.
Rgb textured_colour(const PreviewFrame& frame, const PreviewOptions& options, std::array<Index, 3> abc,
                    const std::array<double, 3>& w) {
  auto at = [&](const std::vector<double>& values, int width, int i) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) sum += w[k] * values[std::size_t(width) * abc[k] + i];
    return sum;
  };
  const Eigen::Vector3d plain(options.front[0], options.front[1], options.front[2]);
  auto layer = [&](const PreviewTexture* texture, const std::vector<double>& uv) {
    return texture && !uv.empty() ? texel(*texture, at(uv, 2, 0), at(uv, 2, 1)) : plain;
  };
  Eigen::Vector3d colour = frame.blend <= 0 ? layer(options.source_texture, frame.uv_source)
                           : frame.blend >= 1
                               ? layer(options.target_texture, frame.uv_target)
                               : (1 - frame.blend) * layer(options.source_texture, frame.uv_source) +
                                     frame.blend * layer(options.target_texture, frame.uv_target);
  if (!frame.colors.empty())
    for (int d = 0; d < 3; ++d) colour[d] *= std::clamp(at(frame.colors, 4, d), 0.0, 1.0);
  return {std::uint8_t(std::clamp(colour[0], 0.0, 255.0)), std::uint8_t(std::clamp(colour[1], 0.0, 255.0)),
          std::uint8_t(std::clamp(colour[2], 0.0, 255.0))};
}

void draw_triangles(const PreviewFrame& frame, const PreviewOptions& options, TileScratch& s,
                    TileCanvas& canvas) {
  const int tile = canvas.tile();
  s.depth_buffer.assign(std::size_t(tile) * std::size_t(tile), -1.0f);
  const auto& t = frame.triangles;
  for (std::size_t f = 0; f < t.size() / 3; ++f) {
    Index a = t[3 * f], b = t[3 * f + 1], c = t[3 * f + 2];
    if (a == b || b == c || c == a) continue;
    {
      const Eigen::Vector3d pa(&s.screen[3 * a]), pb(&s.screen[3 * b]), pc(&s.screen[3 * c]);
      if ((pb - pa).cross(pc - pa).isZero(0)) continue;  // collinear in space
    }
    std::int64_t area = (s.x[b] - s.x[a]) * (s.y[c] - s.y[a]) - (s.y[b] - s.y[a]) * (s.x[c] - s.x[a]);
    if (area == 0) continue;
    // Counter-clockwise seen by the viewer is clockwise on the y-down raster: negative here.
    const bool front = area < 0;
    if (front) {
      std::swap(b, c);
      area = -area;
    }
    const std::int64_t x0 = std::min({s.x[a], s.x[b], s.x[c]}), x1 = std::max({s.x[a], s.x[b], s.x[c]});
    const std::int64_t y0 = std::min({s.y[a], s.y[b], s.y[c]}), y1 = std::max({s.y[a], s.y[b], s.y[c]});
    // Pixels whose centres (i + 1/2, j + 1/2) lie in the box, clamped to the tile.
    const std::int64_t i0 = std::max<std::int64_t>(0, -((kHalfPixel - x0) >> kSubpixelBits));
    const std::int64_t i1 = std::min<std::int64_t>(tile - 1, (x1 - kHalfPixel) >> kSubpixelBits);
    const std::int64_t j0 = std::max<std::int64_t>(0, -((kHalfPixel - y0) >> kSubpixelBits));
    const std::int64_t j1 = std::min<std::int64_t>(tile - 1, (y1 - kHalfPixel) >> kSubpixelBits);
    if (i0 > i1 || j0 > j1) continue;
    const std::int64_t cx = i0 * kSubpixel + kHalfPixel, cy = j0 * kSubpixel + kHalfPixel;
    // Each weight belongs to the vertex opposite its edge.
    Edge wa(s.x[b], s.y[b], s.x[c], s.y[c], cx, cy);
    Edge wb(s.x[c], s.y[c], s.x[a], s.y[a], cx, cy);
    Edge wc(s.x[a], s.y[a], s.x[b], s.y[b], cx, cy);
    const double inverse_area = 1 / double(area);
    const double da = s.depth[a] * inverse_area, db = s.depth[b] * inverse_area,
                 dc = s.depth[c] * inverse_area;
    const std::vector<double>& light = front ? s.front_light : s.back_light;
    const double la = light[a] * inverse_area, lb = light[b] * inverse_area, lc = light[c] * inverse_area;
    const Rgb& base = front ? options.front : options.back;
    const bool textured = front && texture_frame(frame, options);
    for (std::int64_t j = j0; j <= j1; ++j) {
      std::int64_t ea = wa.value, eb = wb.value, ec = wc.value;
      float* depth_row = &s.depth_buffer[std::size_t(j) * std::size_t(tile)];
      for (std::int64_t i = i0; i <= i1; ++i, ea += wa.step_x, eb += wb.step_x, ec += wc.step_x) {
        if (!wa.covers(ea) || !wb.covers(eb) || !wc.covers(ec)) continue;
        const double fa = double(ea), fb = double(eb), fc = double(ec);
        const float depth = float(fa * da + fb * db + fc * dc);
        if (!(depth > depth_row[i])) continue;  // the nearer surface (larger depth) stays
        depth_row[i] = depth;
        const double lit = std::clamp(fa * la + fb * lb + fc * lc, 0.0, 1.0);
        const double shade = kAmbient + (1 - kAmbient) * lit;
        if (textured) {
          const std::array<double, 3> w{fa * inverse_area, fb * inverse_area, fc * inverse_area};
          const Rgb texel = textured_colour(frame, options, {a, b, c}, w);
          canvas.set(int(i), int(j),
                     {shaded(texel[0], shade), shaded(texel[1], shade), shaded(texel[2], shade)});
          continue;
        }
        canvas.set(int(i), int(j), {shaded(base[0], shade), shaded(base[1], shade), shaded(base[2], shade)});
      }
      wa.value += wa.step_y, wb.value += wb.step_y, wc.value += wc.step_y;
    }
  }
}

/// The bar along the tile's bottom margin: a track, filled from the left in proportion to time.
void draw_progress_bar(double fraction, TileCanvas& canvas) {
  const int tile = canvas.tile();
  const int margin = int(margin_pixels(tile));
  const int height = std::max(1, tile / 128);
  const int top = tile - (margin + height) / 2;
  const int left = margin, right = tile - margin;
  const int filled = left + int(std::lround(fraction * (right - left)));
  canvas.fill(left, top, filled, top + height, kBarFill);
  canvas.fill(filled, top, right, top + height, kBarTrack);
}

}  // namespace

PreviewCamera fit_preview_camera(std::span<const PreviewFrame> frames, const PreviewOptions& options) {
  check_input(frames, options);
  return fit_camera(frames, options);
}

PreviewImage render_preview_sheet(std::span<const PreviewFrame> frames, const PreviewOptions& options) {
  check_input(frames, options);
  const SheetLayout layout = sheet_layout(frames.size(), options);
  const PreviewCamera camera = fit_camera(frames, options);
  double last_time = 0;
  for (const PreviewFrame& frame : frames) last_time = std::max(last_time, frame.time);

  PreviewImage image;
  image.width = layout.columns * options.tile;
  image.height = layout.rows * options.tile;
  image.rgb.resize(3 * std::size_t(image.width) * std::size_t(image.height));
  const std::size_t cells = std::size_t(layout.columns) * std::size_t(layout.rows);
  // Every cell is drawn by one task into its own pixels, serially inside: the image does not
  // depend on how TBB splits the range.
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, cells, 1), [&](const tbb::blocked_range<std::size_t>& range) {
        TileScratch scratch;
        for (std::size_t k = range.begin(); k != range.end(); ++k) {
          const int column = int(k % std::size_t(layout.columns)), row = int(k / std::size_t(layout.columns));
          TileCanvas canvas(image, column, row, options.tile);
          canvas.fill(0, 0, options.tile, options.tile, options.background);
          if (k < frames.size()) {
            prepare_vertices(frames[k], camera, options, scratch);
            draw_triangles(frames[k], options, scratch, canvas);
            if (options.progress_bar && last_time > 0) draw_progress_bar(frames[k].time / last_time, canvas);
          }
          if (options.separators) {
            if (column > 0) canvas.fill(0, 0, 1, options.tile, kSeparator);
            if (row > 0) canvas.fill(0, 0, options.tile, 1, kSeparator);
          }
        }
      });
  return image;
}

void write_preview_png(std::span<const PreviewFrame> frames, const PreviewOptions& options,
                       const std::filesystem::path& path) {
  if (lower_extension(path) != ".png")
    throw IoError(file_message(path, "a preview sheet is written as PNG: use .png"));
  const PreviewImage image = render_preview_sheet(frames, options);
  std::string bytes;
  try {
    bytes = encode_png(image.width, image.height, 3, image.rgb.data());
  } catch (const IoError&) {
    throw IoError(file_message(path, "cannot encode the PNG (out of memory)"));
  }
  write_atomically(
      path, [&](const std::filesystem::path& temporary) { detail::write_bytes(temporary, path, bytes); });
}

std::string encode_png(int width, int height, int channels, const std::uint8_t* pixels) {
  std::string bytes;
  const auto append = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), std::size_t(size));
  };
  if (!stbi_write_png_to_func(append, &bytes, width, height, channels, pixels, channels * width))
    throw IoError("cannot encode a PNG image (out of memory)");
  return bytes;
}

PreviewTexture load_preview_texture(const SurfaceMaterial& material) {
  const std::string name = material.texture_path.empty() ? "the embedded texture" : material.texture_path;
  std::string bytes;
  if (!material.texture_path.empty()) {
    std::ifstream in(material.texture_path, std::ios::binary);
    if (!in) throw IoError(file_message(name, "cannot read the texture"));
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  } else {
    bytes.assign(material.texture_bytes.begin(), material.texture_bytes.end());
  }
  int width = 0, height = 0, channels = 0;
  if (bytes.size() > std::size_t(std::numeric_limits<int>::max()) ||
      !stbi_info_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()), &width,
                             &height, &channels))
    throw IoError(file_message(name, "is not an image genusmap can decode"));
  if (width > 16384 || height > 16384)
    throw IoError(file_message(name, "is larger than 16384 pixels a side"));
  stbi_uc* pixels = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()),
                                          &width, &height, &channels, 3);
  if (!pixels) throw IoError(file_message(name, std::string("cannot be decoded: ") + stbi_failure_reason()));
  PreviewTexture out;
  out.width = width;
  out.height = height;
  out.rgb.assign(pixels, pixels + 3 * std::size_t(width) * std::size_t(height));
  stbi_image_free(pixels);
  return out;
}

}  // namespace genusmap::io
