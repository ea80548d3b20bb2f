// The contact-sheet rasterizer (io/preview.h): discs of the right size and shading, the view
// orientation respected, holes and open rims seen as they are, one camera for all tiles, no
// cracks, a PNG that decodes to the rendered pixels and is the same bytes on any number of
// threads, and bad input refused.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>

#include <tbb/global_control.h>

#include "errors.h"
#include "preview.h"
#include "procedural.h"
#include "test_helpers.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// Appends the mesh, placed by `placement`, to the frame's surface.
void append(io::PreviewFrame& frame, const Mesh& mesh,
            const Eigen::Affine3d& placement = Eigen::Affine3d::Identity()) {
  const Index first = Index(frame.positions.size() / 3);
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = placement * mesh.position(v);
    frame.positions.insert(frame.positions.end(), {p.x(), p.y(), p.z()});
  }
  for (Index c : mesh.triangles()) frame.triangles.push_back(first + c);
}

io::PreviewFrame frame_of(const Mesh& mesh, const Eigen::Affine3d& placement = Eigen::Affine3d::Identity(),
                          double time = 0) {
  io::PreviewFrame frame;
  append(frame, mesh, placement);
  frame.time = time;
  return frame;
}

Eigen::Affine3d moved(double x, double y, double z) { return Eigen::Affine3d(Eigen::Translation3d(x, y, z)); }

Eigen::Affine3d scaled(double x, double y, double z) { return Eigen::Affine3d(Eigen::Scaling(x, y, z)); }

io::Rgb pixel(const io::PreviewImage& image, int i, int j) {
  const std::size_t at = 3 * (std::size_t(j) * std::size_t(image.width) + std::size_t(i));
  return {image.rgb[at], image.rgb[at + 1], image.rgb[at + 2]};
}

int brightness(const io::Rgb& rgb) { return rgb[0] + rgb[1] + rgb[2]; }

// The default front colour is warm (red above blue at any light), the back colour violet.
bool is_front(const io::Rgb& rgb) { return rgb[0] > rgb[2]; }

/// What the surface covers in one tile: pixels differing from the background, `inset` pixels and
/// more from the tile's sides (in a sheet, the margins hold separators and the progress bar).
struct Coverage {
  int pixels = 0, front = 0, back = 0;
  int left = std::numeric_limits<int>::max(), right = -1, top = std::numeric_limits<int>::max(), bottom = -1;
  double mean_i = 0, mean_j = 0;
  int width() const { return right - left + 1; }
  int height() const { return bottom - top + 1; }
};

Coverage coverage(const io::PreviewImage& image, const io::PreviewOptions& options, int column = 0,
                  int row = 0, int inset = 0) {
  Coverage c;
  for (int j = inset; j < options.tile - inset; ++j)
    for (int i = inset; i < options.tile - inset; ++i) {
      const io::Rgb rgb = pixel(image, column * options.tile + i, row * options.tile + j);
      if (rgb == options.background) continue;
      ++c.pixels;
      ++(is_front(rgb) ? c.front : c.back);
      c.left = std::min(c.left, i), c.right = std::max(c.right, i);
      c.top = std::min(c.top, j), c.bottom = std::max(c.bottom, j);
      c.mean_i += i + 0.5, c.mean_j += j + 0.5;
    }
  if (c.pixels) c.mean_i /= c.pixels, c.mean_j /= c.pixels;
  return c;
}

/// Where preview.h's camera puts a point: tile pixel coordinates, y down.
Eigen::Vector2d tile_point(const io::PreviewCamera& camera, const io::PreviewOptions& options,
                           const Eigen::Vector3d& p) {
  const Eigen::Vector3d s = options.view.rotation * p;
  return {0.5 * options.tile + (s.x() - camera.centre_x) * camera.pixels_per_unit,
          0.5 * options.tile - (s.y() - camera.centre_y) * camera.pixels_per_unit};
}

io::Rgb pixel_at(const io::PreviewImage& image, const Eigen::Vector2d& p) {
  return pixel(image, int(std::floor(p.x())), int(std::floor(p.y())));
}

/// Triangles whose centroid has z below zero: a bowl open toward +z with a jagged rim.
io::PreviewFrame lower_half(const Mesh& mesh) {
  io::PreviewFrame frame;
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    frame.positions.insert(frame.positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
  const auto t = mesh.triangles();
  for (Index f = 0; f < mesh.num_faces(); ++f)
    if (mesh.z()[t[3 * f]] + mesh.z()[t[3 * f + 1]] + mesh.z()[t[3 * f + 2]] < 0)
      frame.triangles.insert(frame.triangles.end(), {t[3 * f], t[3 * f + 1], t[3 * f + 2]});
  return frame;
}

std::vector<io::PreviewFrame> growing_plates() {
  const Mesh plate = make_genus_surface(2, 4000);
  std::vector<io::PreviewFrame> frames;
  for (int k = 0; k < 4; ++k)
    frames.push_back(frame_of(plate, moved(0.2 * k, 0, 0) * scaled(1 + 0.2 * k, 1, 1 + k), 0.5 * k));
  return frames;
}

}  // namespace

TEST_CASE("a sphere fills its fitted disc and is brightest where it faces the viewer", "[preview]") {
  const io::PreviewOptions options;
  const std::vector<io::PreviewFrame> frames = {frame_of(make_sphere(5))};
  const io::PreviewImage image = io::render_preview_sheet(frames, options);
  REQUIRE(image.width == 256);
  REQUIRE(image.height == 256);
  REQUIRE(image.rgb.size() == 3u * 256 * 256);

  INFO("the box of the unit sphere, 2 wide, fills the tile less a 6% margin each side");
  const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
  const double radius = camera.pixels_per_unit;
  CHECK(radius == Approx((256 - 2 * 0.06 * 256) / 2).epsilon(0.002));
  CHECK(camera.centre_x == Approx(0).margin(1e-3));
  CHECK(camera.centre_y == Approx(0).margin(1e-3));

  const Coverage c = coverage(image, options);
  INFO("covered " << c.pixels << " pixels, disc " << std::numbers::pi * radius * radius);
  CHECK(c.pixels == Approx(std::numbers::pi * radius * radius).epsilon(0.015));
  CHECK(c.mean_i == Approx(128).margin(0.5));
  CHECK(c.mean_j == Approx(128).margin(0.5));
  CHECK(c.front == c.pixels);  // a closed surface shows no inside
  for (int corner : {0, 255})
    for (int other : {0, 255}) CHECK(pixel(image, corner, other) == options.background);

  INFO("Lambert with the light at the viewer: darker toward the silhouette along any radius");
  for (const Eigen::Vector2d& direction :
       {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, -1), Eigen::Vector2d(-0.6, 0.8)}) {
    int previous = std::numeric_limits<int>::max();
    for (double fraction : {0.0, 0.5, 0.8, 0.95}) {
      const io::Rgb rgb = pixel_at(image, Eigen::Vector2d(128, 128) + fraction * radius * direction);
      CHECK(is_front(rgb));
      CHECK(brightness(rgb) < previous);
      previous = brightness(rgb);
    }
  }
  INFO("the middle faces the light: full front colour");
  const io::Rgb middle = pixel(image, 128, 128);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(int(middle[k]) - int(options.front[k])) <= 2);
}

TEST_CASE("the view orientation decides which way is wide and which way is up", "[preview]") {
  // A unit sphere at the origin and a sphere of radius 0.5 at x = 3: 4.5 long along x, 2 across.
  io::PreviewFrame frame = frame_of(make_sphere(4));
  append(frame, make_sphere(4), moved(3, 0, 0) * scaled(0.5, 0.5, 0.5));
  const std::vector<io::PreviewFrame> frames = {frame};
  const auto pixels_in = [](const io::PreviewImage& image, const io::PreviewOptions& options, int i0, int j0,
                            int i1, int j1) {
    int n = 0;
    for (int j = j0; j < j1; ++j)
      for (int i = i0; i < i1; ++i) n += pixel(image, i, j) != options.background;
    return n;
  };

  io::PreviewOptions options;
  options.tile = 128;
  {
    INFO("standard view: x to the right, so the pair lies wide, the big sphere on the left");
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const Coverage c = coverage(image, options);
    CHECK(double(c.width()) / c.height() == Approx(2.25).epsilon(0.05));
    CHECK(pixels_in(image, options, 0, 0, 64, 128) > 2 * pixels_in(image, options, 64, 0, 128, 128));
    const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
    const Eigen::Vector2d small = tile_point(camera, options, {3, 0, 0});
    CHECK(small.x() > 96);
    CHECK(small.y() == Approx(64).margin(1));
    CHECK(pixel_at(image, small) != options.background);
  }
  {
    INFO("up = +X: the pair stands tall, the small sphere on top");
    options.view = Orientation::from_up_view({1, 0, 0}, {0, 0, -1});
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const Coverage c = coverage(image, options);
    CHECK(double(c.height()) / c.width() == Approx(2.25).epsilon(0.05));
    CHECK(pixels_in(image, options, 0, 64, 128, 128) > 2 * pixels_in(image, options, 0, 0, 128, 64));
    const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
    const Eigen::Vector2d small = tile_point(camera, options, {3, 0, 0});
    CHECK(small.y() < 32);
    CHECK(pixel_at(image, small) != options.background);
  }
}

TEST_CASE("a torus shows its hole seen along its axis and none seen edge-on", "[preview]") {
  const std::vector<io::PreviewFrame> frames = {frame_of(make_torus(1, 0.4, 96, 48))};
  io::PreviewOptions options;
  options.tile = 200;
  {
    INFO("along the axis (z): background around the centre, surface on the ring");
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
    const double s = camera.pixels_per_unit;
    const Eigen::Vector2d centre(100, 100);
    CHECK(pixel_at(image, centre) == options.background);
    int hole_pixels = 0, covered_in_hole = 0;
    for (int j = 0; j < 200; ++j)
      for (int i = 0; i < 200; ++i)
        if ((Eigen::Vector2d(i + 0.5, j + 0.5) - centre).norm() < 0.5 * s) {
          ++hole_pixels;
          covered_in_hole += pixel(image, i, j) != options.background;
        }
    CHECK(hole_pixels > 1000);
    CHECK(covered_in_hole == 0);
    for (double angle = 0; angle < 6.28; angle += 0.5)
      CHECK(is_front(pixel_at(image, centre + s * Eigen::Vector2d(std::cos(angle), std::sin(angle)))));
  }
  {
    INFO("edge-on (view along +y, z up): a band 2.8 x 0.8 covering the centre");
    options.view = Orientation::from_up_view({0, 0, 1}, {0, 1, 0});
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    CHECK(is_front(pixel(image, 100, 100)));
    const Coverage c = coverage(image, options);
    CHECK(double(c.width()) / c.height() == Approx(3.5).epsilon(0.05));
    CHECK(c.front == c.pixels);
  }
}

TEST_CASE("an open surface shows its inside in the back-face colour through the rim", "[preview]") {
  const std::vector<io::PreviewFrame> frames = {lower_half(make_sphere(4))};
  io::PreviewOptions options;
  options.tile = 128;
  {
    INFO("from +z, looking into the bowl: the inside, lit from the viewer");
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const Coverage c = coverage(image, options);
    CHECK(c.pixels ==
          Approx(std::numbers::pi * 0.25 * (128 - 2 * 0.06 * 128) * (128 - 2 * 0.06 * 128)).epsilon(0.03));
    CHECK(c.back >= 0.98 * c.pixels);
    const io::Rgb middle = pixel(image, 64, 64);
    CHECK_FALSE(is_front(middle));
    for (int k = 0; k < 3; ++k) CHECK(std::abs(int(middle[k]) - int(options.back[k])) <= 2);
    CHECK(brightness(middle) > brightness(pixel(image, 64, 64 + 50)));
  }
  {
    INFO("from -z, the outside of the bowl: front colour only");
    options.view = Orientation::from_up_view({0, 1, 0}, {0, 0, 1});
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const Coverage c = coverage(image, options);
    CHECK(c.front >= 0.98 * c.pixels);
    CHECK(is_front(pixel(image, 64, 64)));
  }
}

TEST_CASE("a sheet has one tile per frame in rows, all seen through one camera", "[preview]") {
  const Mesh sphere = make_sphere(3);
  const auto spheres = [&](int n) {
    std::vector<io::PreviewFrame> frames;
    for (int k = 0; k < n; ++k) frames.push_back(frame_of(sphere, moved(0.5 * k, 0, 0), 0.25 * k));
    return frames;
  };
  io::PreviewOptions options;
  options.tile = 64;
  const auto size = [&](int n, int columns) {
    io::PreviewOptions o = options;
    o.columns = columns;
    const io::PreviewImage image = io::render_preview_sheet(spheres(n), o);
    CHECK(image.rgb.size() == 3 * std::size_t(image.width) * std::size_t(image.height));
    return std::pair(image.width, image.height);
  };
  CHECK(size(1, 0) == std::pair(64, 64));
  CHECK(size(3, 0) == std::pair(192, 64));  // up to 4 in one row
  CHECK(size(4, 0) == std::pair(256, 64));
  CHECK(size(5, 0) == std::pair(192, 128));  // then ceil(sqrt(n)) columns
  CHECK(size(10, 0) == std::pair(256, 192));
  CHECK(size(5, 2) == std::pair(128, 192));
  CHECK(size(5, 9) == std::pair(320, 64));  // no more columns than frames

  const std::vector<io::PreviewFrame> frames = spheres(5);
  const io::PreviewImage image = io::render_preview_sheet(frames, options);
  REQUIRE(image.width == 192);
  REQUIRE(image.height == 128);
  INFO("one camera: the same disc in every tile, moving right by 0.5 units a frame");
  const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
  const int inset = 4;  // the margin is 3.84 pixels
  const Coverage first = coverage(image, options, 0, 0, inset);
  REQUIRE(first.pixels > 100);
  for (int k = 1; k < 5; ++k) {
    INFO("frame " << k);
    const Coverage c = coverage(image, options, k % 3, k / 3, inset);
    CHECK(std::abs(c.pixels - first.pixels) <= 0.05 * first.pixels);
    CHECK(c.mean_i - first.mean_i == Approx(0.5 * k * camera.pixels_per_unit).margin(0.5));
    CHECK(c.mean_j == Approx(first.mean_j).margin(0.5));
  }
  INFO("the cell after the last frame is empty; separators between tiles only");
  for (int j = 1; j < 64; ++j)
    for (int i = 1; i < 64; ++i) REQUIRE(pixel(image, 128 + i, 64 + j) == options.background);
  CHECK(pixel(image, 64, 10) != options.background);
  CHECK(pixel(image, 10, 64) != options.background);
  CHECK(pixel(image, 0, 10) == options.background);
  CHECK(pixel(image, 10, 0) == options.background);

  INFO("the progress bar in the bottom margin: empty at time 0, half at 0.5, full at the last time");
  int bar_row = -1;
  for (int j = 64 - 4; j < 64; ++j)
    if (pixel(image, 32, j) != options.background) bar_row = j;
  REQUIRE(bar_row >= 0);
  const io::Rgb track = pixel(image, 10, bar_row), fill = pixel(image, 64 + 10, 64 + bar_row);
  CHECK(track != fill);
  CHECK(pixel(image, 54, bar_row) == track);       // frame 0, time 0
  CHECK(pixel(image, 128 + 10, bar_row) == fill);  // frame 2, time 0.5 of 1
  CHECK(pixel(image, 128 + 54, bar_row) == track);
  CHECK(pixel(image, 64 + 54, 64 + bar_row) == fill);                 // frame 4, time 1
  CHECK(pixel(image, 128 + 32, 64 + bar_row) == options.background);  // no frame, no bar

  options.separators = false;
  options.progress_bar = false;
  const io::PreviewImage plain = io::render_preview_sheet(frames, options);
  CHECK(pixel(plain, 64, 10) == options.background);
  CHECK(pixel(plain, 32, bar_row) == options.background);
}

TEST_CASE("triangles sharing edges leave no cracks", "[preview]") {
  {
    INFO("a fine sphere from an oblique view: no background inside 0.9 of its disc");
    const std::vector<io::PreviewFrame> frames = {frame_of(make_sphere(6))};
    io::PreviewOptions options;
    options.tile = 512;
    options.view = Orientation::from_up_view({0.3, 1, 0.2}, {-0.4, -0.5, -1});
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
    const Eigen::Vector2d centre = tile_point(camera, options, {0, 0, 0});
    int inside = 0, holes = 0;
    for (int j = 0; j < 512; ++j)
      for (int i = 0; i < 512; ++i)
        if ((Eigen::Vector2d(i + 0.5, j + 0.5) - centre).norm() < 0.9 * camera.pixels_per_unit) {
          ++inside;
          holes += !is_front(pixel(image, i, j));
        }
    CHECK(inside > 120'000);
    CHECK(holes == 0);
  }
  {
    // An odd tile puts the fan's hub on a pixel centre, and the spokes along the axes run through
    // a row and a column of pixel centres: only a fill rule gives those pixels to a triangle.
    INFO("a fan of 1000 slivers: every pixel inside covered, the hub and axis spokes too");
    io::PreviewFrame fan;
    fan.positions = {0, 0, 0};
    const Index n = 1000;
    for (Index k = 0; k < n; ++k) {
      const double angle = 2 * std::numbers::pi * k / n;
      fan.positions.insert(fan.positions.end(), {std::cos(angle), std::sin(angle), 0});
      fan.triangles.insert(fan.triangles.end(), {0, 1 + k, 1 + (k + 1) % n});
    }
    const std::vector<io::PreviewFrame> frames = {fan};
    io::PreviewOptions options;
    options.tile = 257;
    const io::PreviewImage image = io::render_preview_sheet(frames, options);
    const io::PreviewCamera camera = io::fit_preview_camera(frames, options);
    const Eigen::Vector2d hub = tile_point(camera, options, {0, 0, 0});
    CHECK(hub.x() == Approx(128.5).margin(1e-9));
    CHECK(hub.y() == Approx(128.5).margin(1e-9));
    int holes = 0;
    for (int j = 0; j < 257; ++j)
      for (int i = 0; i < 257; ++i)
        if ((Eigen::Vector2d(i + 0.5, j + 0.5) - hub).norm() < 0.97 * camera.pixels_per_unit)
          holes += pixel(image, i, j) == options.background;
    CHECK(holes == 0);
    CHECK(is_front(pixel(image, 128, 128)));
  }
}

TEST_CASE("degenerate triangles draw nothing", "[preview]") {
  io::PreviewFrame frame = frame_of(make_sphere(3), moved(0, 0, -5));
  io::PreviewFrame with_degenerate = frame;
  // A repeated vertex, and three distinct collinear vertices spanning the disc in front of it.
  const Index v = Index(with_degenerate.positions.size() / 3);
  with_degenerate.positions.insert(with_degenerate.positions.end(), {-0.5, -0.5, 0, 0, 0, 0, 0.5, 0.5, 0});
  with_degenerate.triangles.insert(with_degenerate.triangles.end(),
                                   {v, v, v + 2, v, v + 1, v + 2, v + 2, v, v + 1});
  io::PreviewOptions options;
  options.tile = 100;
  // The same camera for both: the degenerate vertices lie inside the sphere's box.
  const std::vector<io::PreviewFrame> plain = {frame}, degenerate = {with_degenerate};
  REQUIRE(io::fit_preview_camera(plain, options).pixels_per_unit ==
          io::fit_preview_camera(degenerate, options).pixels_per_unit);
  CHECK(io::render_preview_sheet(degenerate, options).rgb == io::render_preview_sheet(plain, options).rgb);

  INFO("a surface too small to scale up (subnormal extent) draws nothing rather than garbage");
  const std::vector<io::PreviewFrame> tiny = {frame_of(make_sphere(2), scaled(1e-310, 1e-310, 1e-310))};
  const io::PreviewImage image = io::render_preview_sheet(tiny, options);
  CHECK(coverage(image, options).pixels == 0);
}

TEST_CASE("the PNG decodes to the rendered sheet and is the same bytes on any number of threads",
          "[preview]") {
  const auto folder = scratch_folder("preview");
  const std::vector<io::PreviewFrame> frames = growing_plates();
  io::PreviewOptions options;
  options.tile = 96;
  options.view = Orientation::from_up_view({0, 1, 0.3}, {0.2, -0.3, -1});

  const io::PreviewImage image = io::render_preview_sheet(frames, options);
  REQUIRE(image.width == 4 * 96);
  REQUIRE(image.height == 96);
  for (int k = 0; k < 4; ++k) CHECK(coverage(image, options, k, 0).pixels > 500);

  io::write_preview_png(frames, options, folder / "sheet.png");
  io::write_preview_png(frames, options, folder / "again.PNG");
  const std::string bytes = read_text(folder / "sheet.png");
  REQUIRE(bytes.size() > 8);
  CHECK(bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0);
  CHECK(read_text(folder / "again.PNG") == bytes);

  int width = 0, height = 0, channels = 0;
  stbi_uc* decoded = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), int(bytes.size()),
                                           &width, &height, &channels, 3);
  REQUIRE(decoded != nullptr);
  const std::vector<std::uint8_t> pixels(decoded, decoded + 3 * std::size_t(width) * std::size_t(height));
  stbi_image_free(decoded);
  CHECK(width == image.width);
  CHECK(height == image.height);
  CHECK(channels == 3);
  CHECK(pixels == image.rgb);

  std::vector<std::uint8_t> serial;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    serial = io::render_preview_sheet(frames, options).rgb;
    io::write_preview_png(frames, options, folder / "one-thread.png");
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    CHECK(io::render_preview_sheet(frames, options).rgb == serial);
    io::write_preview_png(frames, options, folder / "two-threads.png");
  }
  CHECK(serial == image.rgb);
  CHECK(read_text(folder / "one-thread.png") == bytes);
  CHECK(read_text(folder / "two-threads.png") == bytes);

  INFO("rewriting a sheet replaces it and leaves no temporary file behind");
  io::write_preview_png(frames, options, folder / "sheet.png");
  CHECK(read_text(folder / "sheet.png") == bytes);
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    (void)entry;
    ++files;
  }
  CHECK(files == 4);
  std::filesystem::remove_all(folder);
}

TEST_CASE("bad preview input is refused and nothing is written", "[preview]") {
  const auto folder = scratch_folder("preview-errors");
  const io::PreviewFrame good = frame_of(make_sphere(1));
  const auto refused = [&](const io::PreviewFrame& frame, const io::PreviewOptions& options,
                           const char* words) {
    const std::vector<io::PreviewFrame> frames = {good, frame};
    CHECK_THROWS_WITH(io::render_preview_sheet(frames, options), Catch::Contains(words));
    CHECK_THROWS_AS(io::fit_preview_camera(frames, options), InvalidInput);
    CHECK_THROWS_AS(io::write_preview_png(frames, options, folder / "bad.png"), InvalidInput);
    CHECK_FALSE(std::filesystem::exists(folder / "bad.png"));
  };
  const io::PreviewOptions options;

  CHECK_THROWS_AS(io::render_preview_sheet({}, options), InvalidInput);
  CHECK_THROWS_AS(io::write_preview_png({}, options, folder / "bad.png"), InvalidInput);

  io::PreviewFrame frame = good;
  frame.positions[7] = std::numeric_limits<double>::quiet_NaN();
  refused(frame, options, "frame 1: vertex 2 has a non-finite coordinate");
  frame = good;
  frame.positions[0] = std::numeric_limits<double>::infinity();
  refused(frame, options, "non-finite");
  frame = good;
  frame.positions[0] = 1.7e308, frame.positions[3] = -1.7e308;
  refused(frame, options, "too large");
  frame = good;
  frame.triangles[4] = Index(good.positions.size() / 3);
  refused(frame, options, "face 1 refers to vertex");
  frame = good;
  frame.triangles.pop_back();
  refused(frame, options, "not 3 per face");
  frame = good;
  frame.positions.pop_back();
  refused(frame, options, "not 3 per vertex");
  frame = good;
  frame.time = -1;
  refused(frame, options, "time");
  frame.time = std::numeric_limits<double>::quiet_NaN();
  refused(frame, options, "time");

  io::PreviewOptions bad = options;
  for (int tile : {0, 15, 4097}) {
    bad.tile = tile;
    refused(good, bad, "tile size");
  }
  bad = options;
  bad.columns = -1;
  refused(good, bad, "columns");
  bad = options;
  bad.tile = 4096;
  bad.columns = 9;  // 9 x 4096 pixels wide
  const std::vector<io::PreviewFrame> many(9, good);
  CHECK_THROWS_AS(io::render_preview_sheet(many, bad), InvalidInput);

  const std::vector<io::PreviewFrame> frames = {good};
  bad.tile = 16;
  bad.columns = 0;
  CHECK(io::render_preview_sheet(frames, bad).width == 16);

  INFO("an unwritable target: IoError naming it, no file left");
  const auto missing = folder / "no-such-folder" / "sheet.png";
  CHECK_THROWS_WITH(io::write_preview_png(frames, options, missing), Catch::Contains(missing.string()));
  CHECK_THROWS_AS(io::write_preview_png(frames, options, missing), IoError);
  CHECK_FALSE(std::filesystem::exists(missing.parent_path()));
  CHECK_THROWS_AS(io::write_preview_png(frames, options, folder / "sheet.jpg"), IoError);
  CHECK(std::filesystem::is_empty(folder));
  std::filesystem::remove_all(folder);
}
