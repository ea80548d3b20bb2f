// Refinement of a morph part with UVs and colours (io/morph_refine.h): the part's seam vertices are
// welded for the topology, so the seam does not change the geometry; UVs and colours are refined as
// face-varying channels that keep the seams linear (creases in the UV channel); the refined part is
// split again only at seams, one vertex per side.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include <tbb/global_control.h>

#include "errors.h"
#include "morph_refine.h"
#include "test_helpers.h"

using namespace genusmap;
using genusmap::io::MorphPart;
using genusmap::test::shared_meshes;

namespace {

using Uv = std::array<double, 2>;
using Key = std::array<double, 6>;  // base xyz, target xyz

Key key_of(const MorphPart& part, std::size_t v) {
  return {part.base[3 * v],   part.base[3 * v + 1],   part.base[3 * v + 2],
          part.target[3 * v], part.target[3 * v + 1], part.target[3 * v + 2]};
}
Uv uv_of(const std::vector<double>& uv, std::size_t v) { return {uv[2 * v], uv[2 * v + 1]}; }

/// The morph's target shape of a base position: a stretched, moved copy.
std::array<double, 3> target_of(double x, double y, double z) { return {1.5 * x + 0.25, y - 0.5, 0.7 * z}; }

/// A part and the same surface without attributes (its seam vertices welded, numbered alike).
struct Fixture {
  MorphPart split, welded;
};

/// Adds a vertex of the given base position and source UVs to `part`, with the target UV, the colours
/// and the target shape that follow from the position.
void add_vertex(MorphPart& part, double x, double y, double z, double u, double v) {
  const auto t = target_of(x, y, z);
  part.base.insert(part.base.end(), {x, y, z});
  part.target.insert(part.target.end(), {t[0], t[1], t[2]});
  part.uv_source.insert(part.uv_source.end(), {u, v});
  part.uv_target.insert(part.uv_target.end(), {0.5 + 0.4 * x, 0.5 + 0.4 * y});  // no seam
  part.color_base.insert(part.color_base.end(), {0.5 + 0.5 * std::sin(3 * x), 0.5 + 0.5 * std::cos(2 * y),
                                                 0.5 + 0.5 * std::sin(z + 1), 1.0});
  part.color_target.insert(part.color_target.end(),
                           {0.5 - 0.5 * std::cos(z), 0.5 + 0.5 * std::sin(x), 0.25, 0.5});
}

/// The unit sphere with a longitude/latitude map: `lon` meridians, `lat` bands of uneven height (so
/// a smoothing rule along the seam would not happen to reproduce the linear one). The seam meridian
/// (u = 0 and u = 1) and the poles (one copy per band triangle, u at its middle) are split vertices;
/// the split copies come after all the welded vertices.
Fixture lat_long_sphere(int lon, int lat) {
  Fixture f;
  auto theta = [&](int i) {
    const double t = double(i) / lat;
    return std::numbers::pi * (t + 0.12 * std::sin(2 * std::numbers::pi * t));
  };
  // Welded vertices: north pole, rings 1..lat-1 (lon each), south pole.
  auto position = [&](int i, int j) {
    const double th = theta(i), ph = 2 * std::numbers::pi * j / lon;
    return std::array<double, 3>{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
  };
  const Index north = 0, south = Index(1 + (lat - 1) * lon);
  auto ring = [&](int i, int j) { return Index(1 + (i - 1) * lon + (j % lon)); };
  for (MorphPart* part : {&f.split, &f.welded}) {
    add_vertex(*part, 0, 0, 1, 0.5 / lon, 0);
    for (int i = 1; i < lat; ++i)
      for (int j = 0; j < lon; ++j) {
        const auto p = position(i, j);
        add_vertex(*part, p[0], p[1], p[2], double(j) / lon, theta(i) / std::numbers::pi);
      }
    add_vertex(*part, 0, 0, -1, 0.5 / lon, 1);
  }
  f.welded.uv_source.clear();
  f.welded.uv_target.clear();
  f.welded.color_base.clear();
  f.welded.color_target.clear();
  // Split copies: the seam meridian at u = 1, the poles per band triangle.
  std::vector<Index> seam(std::size_t(lat + 1));
  for (int i = 1; i < lat; ++i) {
    seam[i] = Index(f.split.base.size() / 3);
    const auto p = position(i, 0);
    add_vertex(f.split, p[0], p[1], p[2], 1.0, theta(i) / std::numbers::pi);
  }
  std::vector<Index> north_copy(lon, north), south_copy(lon, south);
  for (int j = 1; j < lon; ++j) {
    north_copy[j] = Index(f.split.base.size() / 3);
    add_vertex(f.split, 0, 0, 1, (j + 0.5) / lon, 0);
    south_copy[j] = Index(f.split.base.size() / 3);
    add_vertex(f.split, 0, 0, -1, (j + 0.5) / lon, 1);
  }
  // Triangles, outward: in the split part the last column (j = lon - 1 -> lon) uses the u = 1 copies.
  auto split_ring = [&](int i, int j) { return j == lon ? seam[i] : ring(i, j); };
  auto add = [&](Index a, Index b, Index c, Index wa, Index wb, Index wc) {
    f.split.triangles.insert(f.split.triangles.end(), {a, b, c});
    f.welded.triangles.insert(f.welded.triangles.end(), {wa, wb, wc});
  };
  for (int j = 0; j < lon; ++j) {
    add(north_copy[j], split_ring(1, j), split_ring(1, j + 1), north, ring(1, j), ring(1, j + 1));
    for (int i = 1; i + 1 < lat; ++i) {
      add(split_ring(i, j), split_ring(i + 1, j), split_ring(i + 1, j + 1), ring(i, j), ring(i + 1, j),
          ring(i + 1, j + 1));
      add(split_ring(i, j), split_ring(i + 1, j + 1), split_ring(i, j + 1), ring(i, j), ring(i + 1, j + 1),
          ring(i, j + 1));
    }
    add(south_copy[j], split_ring(lat - 1, j + 1), split_ring(lat - 1, j), south, ring(lat - 1, j + 1),
        ring(lat - 1, j));
  }
  return f;
}

/// spot.obj with its UVs: one vertex per (position, UV) pair as the file has them (its UV seams are
/// split vertices), and the welded surface numbered in the order of first use. Empty without the file.
Fixture spot_with_uvs() {
  Fixture f;
  if (shared_meshes().empty()) return f;
  std::ifstream in(shared_meshes() / "spot.obj");
  std::vector<std::array<double, 3>> positions;
  std::vector<Uv> uvs;
  std::map<std::pair<long, long>, Index> split_ids;
  std::map<long, Index> welded_ids;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      std::array<double, 3> p{};
      s >> p[0] >> p[1] >> p[2];
      positions.push_back(p);
    } else if (tag == "vt") {
      Uv uv{};
      s >> uv[0] >> uv[1];
      uvs.push_back({uv[0], 1 - uv[1]});  // as glTF reads v
    } else if (tag == "f") {
      std::string corner;
      for (int k = 0; k < 3 && s >> corner; ++k) {
        const std::size_t slash = corner.find('/');
        const long v = std::stol(corner.substr(0, slash)) - 1, t = std::stol(corner.substr(slash + 1)) - 1;
        const auto& p = positions.at(std::size_t(v));
        auto [it, inserted] = split_ids.emplace(std::make_pair(v, t), Index(f.split.base.size() / 3));
        if (inserted) {
          const Uv& uv = uvs.at(std::size_t(t));
          add_vertex(f.split, p[0], p[1], p[2], uv[0], uv[1]);
          auto [w, fresh] = welded_ids.emplace(v, Index(f.welded.base.size() / 3));
          if (fresh) {
            const auto q = target_of(p[0], p[1], p[2]);
            f.welded.base.insert(f.welded.base.end(), p.begin(), p.end());
            f.welded.target.insert(f.welded.target.end(), q.begin(), q.end());
          }
        }
        f.split.triangles.push_back(it->second);
        f.welded.triangles.push_back(welded_ids.at(v));
      }
    }
  }
  return f;
}

MorphPart refine(const MorphPart& part, int level,
                 SubdivisionOptions::FaceVarying face_varying = SubdivisionOptions{}.face_varying) {
  io::MorphAnimation animation;
  animation.fixed = part;
  animation.times = {0, 1};
  animation.weights = {0, 1};
  SubdivisionOptions options;
  options.level = level;
  options.face_varying = face_varying;
  return io::refine_morph_animation(animation, options).fixed;
}

/// What a coarse part's seams are: the distinct UVs of every welded vertex, and every seam edge
/// (welded vertices a < b) with its two sides' UVs at a and at b.
struct Seams {
  std::map<Key, std::set<Uv>> vertex_uvs;
  std::vector<std::array<Uv, 4>> edges;  // side 1 at a, at b; side 2 at a, at b
  std::size_t extra_vertices(int level) const {
    std::size_t extra = edges.size() * ((std::size_t(1) << level) - 1);
    for (const auto& [key, uvs] : vertex_uvs) extra += uvs.size() - 1;
    return extra;
  }
};

Seams seams_of(const MorphPart& part) {
  Seams seams;
  const std::size_t n = part.base.size() / 3;
  for (std::size_t v = 0; v < n; ++v) seams.vertex_uvs[key_of(part, v)].insert(uv_of(part.uv_source, v));
  std::map<std::pair<Key, Key>, std::vector<std::array<Uv, 2>>> sides;
  for (std::size_t c = 0; c < part.triangles.size(); ++c) {
    const std::size_t a = part.triangles[c], b = part.triangles[c % 3 == 2 ? c - 2 : c + 1];
    const bool forward = key_of(part, a) < key_of(part, b);
    const std::size_t lo = forward ? a : b, hi = forward ? b : a;
    sides[{key_of(part, lo), key_of(part, hi)}].push_back(
        {uv_of(part.uv_source, lo), uv_of(part.uv_source, hi)});
  }
  for (const auto& [edge, uv] : sides) {
    REQUIRE(uv.size() == 2);  // closed and manifold
    if (uv[0] != uv[1]) seams.edges.push_back({uv[0][0], uv[0][1], uv[1][0], uv[1][1]});
  }
  return seams;
}

double distance(const Uv& a, const Uv& b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }
Uv lerp(const Uv& a, const Uv& b, double t) { return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])}; }

/// Whether the UVs of one refined place's copies are those of a coarse seam vertex, or the linear
/// blend at a dyadic point k / 2^level of a coarse seam edge, each side at its own side's blend.
bool on_coarse_seam(const std::vector<Uv>& copies, const Seams& seams, int level, double tolerance) {
  auto matches = [&](const std::vector<Uv>& expected) {
    if (expected.size() != copies.size()) return false;
    for (const Uv& uv : copies)
      if (std::none_of(expected.begin(), expected.end(),
                       [&](const Uv& e) { return distance(uv, e) <= tolerance; }))
        return false;
    return true;
  };
  for (const auto& [key, uvs] : seams.vertex_uvs)
    if (uvs.size() > 1 && matches(std::vector<Uv>(uvs.begin(), uvs.end()))) return true;
  const int steps = 1 << level;
  for (const auto& e : seams.edges)
    for (int k = 1; k < steps; ++k) {
      const double t = double(k) / steps;
      if (matches({lerp(e[0], e[1], t), lerp(e[2], e[3], t)})) return true;
    }
  return false;
}

/// The checks every refined part with attributes passes against its coarse part and the refinement
/// of the same surface without attributes.
void check_refined(const Fixture& coarse, int level) {
  INFO("level " << level);
  const MorphPart out = refine(coarse.split, level);
  const MorphPart plain = refine(coarse.welded, level);
  const std::size_t faces = coarse.split.triangles.size() / 3;
  // Face counts 4^N, and the geometry of refining the surface without its seams, bit for bit.
  REQUIRE(out.triangles.size() == 3 * faces * (std::size_t(1) << (2 * level)));
  REQUIRE(out.triangles.size() == plain.triangles.size());
  std::size_t differing = 0;
  for (std::size_t c = 0; c < out.triangles.size(); ++c) {
    const std::size_t a = out.triangles[c], p = plain.triangles[c];
    for (int k = 0; k < 3; ++k)
      differing += out.base[3 * a + k] != plain.base[3 * p + k] ||
                   out.target[3 * a + k] != plain.target[3 * p + k] ||
                   out.base_normals[3 * a + k] != plain.base_normals[3 * p + k] ||
                   out.target_normals[3 * a + k] != plain.target_normals[3 * p + k];
  }
  CHECK(differing == 0);
  const std::size_t n = out.base.size() / 3;
  REQUIRE(out.uv_source.size() == 2 * n);
  REQUIRE(out.uv_target.size() == 2 * n);
  REQUIRE(out.color_base.size() == 4 * n);
  REQUIRE(out.color_target.size() == 4 * n);
  REQUIRE(out.base_normals.size() == 3 * n);

  // Split only at seams: as many copies as the coarse seams make, every place with several copies on
  // a coarse seam with the linear blend of each side's UVs.
  const Seams seams = seams_of(coarse.split);
  CHECK(n == plain.base.size() / 3 + seams.extra_vertices(level));
  std::map<Key, std::vector<std::size_t>> places;
  for (std::size_t v = 0; v < n; ++v) places[key_of(out, v)].push_back(v);
  CHECK(places.size() == plain.base.size() / 3);
  std::size_t split_places = 0, off_seam = 0, target_uv_split = 0;
  for (const auto& [key, copies] : places) {
    if (copies.size() == 1) continue;
    ++split_places;
    std::vector<Uv> uvs;
    for (std::size_t v : copies) {
      uvs.push_back(uv_of(out.uv_source, v));
      // The target UVs and the colours have no seam: the copies carry the same values.
      target_uv_split +=
          uv_of(out.uv_target, v) != uv_of(out.uv_target, copies[0]) ||
          !std::equal(&out.color_base[4 * v], &out.color_base[4 * v + 4], &out.color_base[4 * copies[0]]);
    }
    off_seam += !on_coarse_seam(uvs, seams, level, 1e-12);
  }
  INFO(split_places << " split places, " << seams.edges.size() << " coarse seam edges");
  CHECK(split_places > 0);
  CHECK(off_seam == 0);
  CHECK(target_uv_split == 0);

  // Every UV within the coarse UVs' box, every colour in [0, 1].
  Uv low{1e300, 1e300}, high{-1e300, -1e300};
  for (std::size_t v = 0; v < coarse.split.base.size() / 3; ++v)
    for (int k = 0; k < 2; ++k) {
      low[k] = std::min(low[k], coarse.split.uv_source[2 * v + k]);
      high[k] = std::max(high[k], coarse.split.uv_source[2 * v + k]);
    }
  std::size_t outside = 0, bad_colors = 0;
  for (std::size_t v = 0; v < n; ++v) {
    for (int k = 0; k < 2; ++k)
      outside += out.uv_source[2 * v + k] < low[k] - 1e-12 || out.uv_source[2 * v + k] > high[k] + 1e-12;
    for (int k = 0; k < 4; ++k)
      bad_colors += !(out.color_base[4 * v + k] >= 0 && out.color_base[4 * v + k] <= 1 &&
                      out.color_target[4 * v + k] >= 0 && out.color_target[4 * v + k] <= 1);
  }
  CHECK(outside == 0);
  CHECK(bad_colors == 0);
}

/// Root-mean-square distance of the refined sphere's UVs from the longitude/latitude of the refined
/// points (the map the coarse UVs sample), over the vertices off the seam and the poles.
double lat_long_error(const MorphPart& out) {
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t v = 0; v < out.base.size() / 3; ++v) {
    const double x = out.base[3 * v], y = out.base[3 * v + 1], z = out.base[3 * v + 2];
    const double radius = std::sqrt(x * x + y * y + z * z), rho = std::hypot(x, y);
    const double u = out.uv_source[2 * v], vv = out.uv_source[2 * v + 1];
    if (rho < 1e-9 * radius || u <= 0 || u >= 1) continue;
    double lon = std::atan2(y, x) / (2 * std::numbers::pi);
    if (lon < 0) lon += 1;
    const double lat = std::acos(std::clamp(z / radius, -1.0, 1.0)) / std::numbers::pi;
    const double du = std::remainder(u - lon, 1.0) * rho / radius;  // as a length on the sphere
    sum += du * du + (vv - lat) * (vv - lat);
    ++count;
  }
  return std::sqrt(sum / double(count));
}

}  // namespace

TEST_CASE("a part's UV seam is kept in the UVs and does not change the refined geometry",
          "[refine][attributes]") {
  const Fixture sphere = lat_long_sphere(12, 7);
  for (int level = 1; level <= 2; ++level) check_refined(sphere, level);
}

TEST_CASE("spot's UV seams survive refinement, geometry as without UVs", "[refine][attributes][suite]") {
  const Fixture spot = spot_with_uvs();
  if (spot.split.triangles.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  INFO(spot.split.base.size() / 3 << " split vertices, " << spot.welded.base.size() / 3 << " welded");
  REQUIRE(spot.split.base.size() > spot.welded.base.size());
  for (int level = 1; level <= 2; ++level) check_refined(spot, level);
  // Triangles whose UVs turn the other way than the coarse surface's majority (a mirrored texture).
  auto flips = [](const MorphPart& part) {
    std::size_t negative = 0;
    for (std::size_t f = 0; f < part.triangles.size(); f += 3) {
      const Uv a = uv_of(part.uv_source, part.triangles[f]), b = uv_of(part.uv_source, part.triangles[f + 1]),
               c = uv_of(part.uv_source, part.triangles[f + 2]);
      negative += (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) < 0;
    }
    return std::min(negative, part.triangles.size() / 3 - negative);
  };
  const std::size_t coarse = flips(spot.split);
  for (int level = 1; level <= 2; ++level) {
    const std::size_t smooth = flips(refine(spot.split, level));
    const std::size_t linear = flips(refine(spot.split, level, SubdivisionOptions::FaceVarying::linear_all));
    WARN("spot level " << level << ": UV-flipped triangles, coarse " << coarse
                       << " (x 4^N = " << (coarse << (2 * level)) << "), linear_boundaries " << smooth
                       << ", linear_all " << linear);
    CHECK(linear == coarse << (2 * level));  // linear refined triangles lie inside their coarse one
  }
}

TEST_CASE("face-varying UVs smoothed inside a chart follow the refined surface better than linear ones",
          "[refine][attributes]") {
  // Loop moves the refined points along the surface; UVs refined by the same stencils inside a chart
  // move with them, linear UVs stay where the coarse triangles had them.
  const Fixture sphere = lat_long_sphere(12, 7);
  for (int level = 1; level <= 2; ++level) {
    const double smooth = lat_long_error(refine(sphere.split, level));
    const double linear =
        lat_long_error(refine(sphere.split, level, SubdivisionOptions::FaceVarying::linear_all));
    WARN("level " << level << ": UV error, linear_boundaries " << smooth << ", linear_all " << linear);
    CHECK(smooth < linear);
  }
}

TEST_CASE("refining parts with attributes gives the same bytes on 1 and all threads",
          "[refine][attributes]") {
  const Fixture sphere = lat_long_sphere(16, 9);
  io::MorphAnimation animation;
  animation.fixed = sphere.split;
  animation.parts = {sphere.split, sphere.welded, sphere.split};
  animation.times = {0, 1};
  animation.weights = {0, 1};
  SubdivisionOptions options;
  options.level = 2;
  io::MorphAnimation one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = io::refine_morph_animation(animation, options);
  }
  const io::MorphAnimation all = io::refine_morph_animation(animation, options);
  for (std::size_t p = 0; p <= animation.parts.size(); ++p) {
    const MorphPart& a = p == 0 ? one.fixed : one.parts[p - 1];
    const MorphPart& b = p == 0 ? all.fixed : all.parts[p - 1];
    CHECK(a.base == b.base);
    CHECK(a.target == b.target);
    CHECK(a.base_normals == b.base_normals);
    CHECK(a.triangles == b.triangles);
    CHECK(a.uv_source == b.uv_source);
    CHECK(a.uv_target == b.uv_target);
    CHECK(a.color_base == b.color_base);
    CHECK(a.color_target == b.color_target);
  }
  // The part without attributes stays without them.
  CHECK(all.parts[1].uv_source.empty());
  CHECK(all.parts[1].color_base.empty());
}

TEST_CASE("refine refuses attribute arrays of the wrong size", "[refine][attributes]") {
  io::MorphAnimation animation;
  animation.fixed = lat_long_sphere(6, 4).split;
  animation.times = {0};
  animation.weights = {0};
  animation.fixed.uv_target.pop_back();
  CHECK_THROWS_AS(io::refine_morph_animation(animation, SubdivisionOptions{}), InvalidInput);
  animation.fixed = lat_long_sphere(6, 4).split;
  animation.fixed.color_base.clear();
  CHECK_THROWS_AS(io::refine_morph_animation(animation, SubdivisionOptions{}), InvalidInput);
}

TEST_CASE("two open parts with attributes refine their shared boundary to the same UVs and colours",
          "[refine][attributes]") {
  // The sphere cut into a northern and a southern part, as a morph's keyframe parts meet.
  const MorphPart whole = lat_long_sphere(12, 7).split;
  auto half = [&](bool north) {
    MorphPart part;
    std::vector<Index> renumber(whole.base.size() / 3, kInvalid);
    for (std::size_t f = 0; f < whole.triangles.size(); f += 3) {
      double z = 0;
      for (int k = 0; k < 3; ++k) z += whole.base[3 * std::size_t(whole.triangles[f + k]) + 2];
      if ((z > 0) != north) continue;
      for (int k = 0; k < 3; ++k) {
        const std::size_t v = whole.triangles[f + k];
        if (renumber[v] == kInvalid) {
          renumber[v] = Index(part.base.size() / 3);
          part.base.insert(part.base.end(), &whole.base[3 * v], &whole.base[3 * v + 3]);
          part.target.insert(part.target.end(), &whole.target[3 * v], &whole.target[3 * v + 3]);
          part.uv_source.insert(part.uv_source.end(), &whole.uv_source[2 * v], &whole.uv_source[2 * v + 2]);
          part.uv_target.insert(part.uv_target.end(), &whole.uv_target[2 * v], &whole.uv_target[2 * v + 2]);
          part.color_base.insert(part.color_base.end(), &whole.color_base[4 * v],
                                 &whole.color_base[4 * v + 4]);
          part.color_target.insert(part.color_target.end(), &whole.color_target[4 * v],
                                   &whole.color_target[4 * v + 4]);
        }
        part.triangles.push_back(renumber[v]);
      }
    }
    return part;
  };
  io::MorphAnimation animation;
  animation.fixed = half(true);
  animation.parts = {half(false)};
  animation.parts[0].first = 0;
  animation.parts[0].last = 1;
  animation.times = {0, 1};
  animation.weights = {0, 1};
  for (int level = 1; level <= 2; ++level) {
    INFO("level " << level);
    SubdivisionOptions options;
    options.level = level;
    const io::MorphAnimation out = io::refine_morph_animation(animation, options);
    // Every attribute value at each place of the northern part.
    std::map<Key, std::set<std::vector<double>>> north;
    auto value = [](const MorphPart& p, std::size_t v) {
      std::vector<double> x(&p.uv_source[2 * v], &p.uv_source[2 * v + 2]);
      x.insert(x.end(), &p.uv_target[2 * v], &p.uv_target[2 * v + 2]);
      x.insert(x.end(), &p.color_base[4 * v], &p.color_base[4 * v + 4]);
      x.insert(x.end(), &p.color_target[4 * v], &p.color_target[4 * v + 4]);
      return x;
    };
    for (std::size_t v = 0; v < out.fixed.base.size() / 3; ++v)
      north[key_of(out.fixed, v)].insert(value(out.fixed, v));
    std::size_t shared = 0, unmatched = 0;
    const MorphPart& south = out.parts[0];
    for (std::size_t v = 0; v < south.base.size() / 3; ++v) {
      const auto it = north.find(key_of(south, v));
      if (it == north.end()) continue;
      ++shared;
      // Where the seam meridian meets the boundary, each part may hold the other side of it: u = 0
      // in one and u = 1 in the other, all else the same.
      const std::vector<double> x = value(south, v);
      unmatched += std::none_of(it->second.begin(), it->second.end(), [&](const std::vector<double>& y) {
        const bool other_side = (x[0] == 0 && y[0] == 1) || (x[0] == 1 && y[0] == 0);
        return (x[0] == y[0] || other_side) && std::equal(x.begin() + 1, x.end(), y.begin() + 1);
      });
    }
    INFO(shared << " southern vertices on the shared boundary");
    CHECK(shared >= std::size_t(12) << level);  // the boundary ring, split in 2^N per coarse edge
    CHECK(unmatched == 0);
  }
}

TEST_CASE("build_subdivision refuses broken face-varying channels", "[refine][attributes][subdivision]") {
  const std::vector<Index> triangles{0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2};  // a tetrahedron
  const std::vector<Index> good{0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2};
  const std::vector<Index> shared_by_two{0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 0};  // value 0 at vertices 0 and 2
  const std::vector<Index> short_channel{0, 1, 2};
  const SubdivisionOptions options;
  const FaceVaryingChannel ok{4, good};
  const Subdivision s = build_subdivision(triangles, 4, options, std::span(&ok, 1));
  CHECK(s.face_varying_channels() == 1);
  CHECK(s.corner_values(0).size() == s.triangles().size());
  // A channel without seams refines like the vertices.
  const std::vector<double> values{0, 1, 2, 3};
  CHECK(s.apply_face_varying(0, values, 1).size() == s.output_values(0));
  for (const FaceVaryingChannel& bad :
       {FaceVaryingChannel{4, shared_by_two}, FaceVaryingChannel{4, short_channel},
        FaceVaryingChannel{3, good}, FaceVaryingChannel{5, good}}) {
    CHECK_THROWS_AS(build_subdivision(triangles, 4, options, std::span(&bad, 1)), InvalidInput);
  }
  CHECK_THROWS_AS(s.apply_face_varying(1, values, 1), InvalidInput);
  CHECK_THROWS_AS(s.apply_face_varying(0, std::vector<double>(3), 1), InvalidInput);
}
