// Spatial indices: point location in planar triangulations whose triangle sizes span many orders of
// magnitude (as Tutte embeddings do), and closest points on 3-D surfaces, each against brute force.
#include "spatial_index.h"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "fixtures.h"
#include "mesh.h"
#include "procedural.h"

using namespace genusmap;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kTolerance = 1e-12;  // locate()'s default, used by the brute-force oracle too
constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Triangulation {
  std::vector<Vector2d> vertices;
  std::vector<Index> triangles;  // 3 per triangle, counter-clockwise

  Index size() const { return static_cast<Index>(triangles.size() / 3); }
  Vector2d corner(Index t, int k) const { return vertices[triangles[3 * t + k]]; }
  std::vector<Vector2d> corner_uv() const {
    std::vector<Vector2d> uv;
    for (const Index v : triangles) uv.push_back(vertices[v]);
    return uv;
  }
};

double cross(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// An n x n grid over [-1, 1]^2 with every vertex moved by up to 0.2 cells, each cell cut along a
/// random diagonal; the triangles are shuffled and their corners rotated, so neighbouring
/// triangles have unrelated indices and a shared vertex is any corner.
Triangulation jittered_grid(int n, std::mt19937_64& rng) {
  Triangulation tri;
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  const double h = 2.0 / n;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      tri.vertices.emplace_back(-1 + h * (i + jitter(rng)), -1 + h * (j + jitter(rng)));
  const auto id = [&](int i, int j) { return Index(i * (n + 1) + j); };
  std::vector<std::array<Index, 3>> faces;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Index a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (rng() % 2) {
        faces.push_back({a, b, c});
        faces.push_back({a, c, d});
      } else {
        faces.push_back({a, b, d});
        faces.push_back({b, c, d});
      }
    }
  std::shuffle(faces.begin(), faces.end(), rng);
  for (const auto& f : faces) {
    const int r = int(rng() % 3);
    for (int k = 0; k < 3; ++k) tri.triangles.push_back(f[(k + r) % 3]);
  }
  return tri;
}

/// The unit disk as m concentric rings (6k vertices on ring k, each ring turned by a random angle
/// and moved radially by up to 0.1 rings), neighbouring rings zipped together by angle, then
/// compressed towards the centre like a Tutte embedding of a long patch: x -> x * 1e-9^(1 - |x|).
/// Triangles near the centre are 1e-10 across, those of the outer ring long slivers of 0.6;
/// shuffled and rotated like jittered_grid's.
Triangulation graded_disk(int m, std::mt19937_64& rng) {
  Triangulation tri;
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<double> offset(m + 1);
  std::vector<Index> first(m + 2);
  tri.vertices.emplace_back(0, 0);
  for (int k = 1; k <= m; ++k) {
    first[k] = Index(tri.vertices.size());
    offset[k] = 2 * std::numbers::pi * unit(rng);
    for (int a = 0; a < 6 * k; ++a) {
      const double r = (k + (k < m ? 0.2 * (unit(rng) - 0.5) : 0.0)) / m;
      const double angle = offset[k] + 2 * std::numbers::pi * a / (6 * k);
      tri.vertices.emplace_back(r * std::cos(angle), r * std::sin(angle));
    }
  }
  std::vector<std::array<Index, 3>> faces;
  for (Index a = 0; a < 6; ++a) faces.push_back({0, first[1] + a, first[1] + (a + 1) % 6});
  for (int k = 1; k < m; ++k) {
    // Unwrapped angles (in turns) of inner vertex i and outer vertex j, with the outer ring's
    // start b0 chosen so that outer(0) <= inner(0) < outer(1).
    const int ni = 6 * k, no = 6 * (k + 1);
    const double start = offset[k] / (2 * std::numbers::pi),
                 outer_offset = offset[k + 1] / (2 * std::numbers::pi);
    const int b0 = int(std::floor((start - outer_offset) * no));
    const auto inner_turn = [&](int i) { return start + double(i) / ni; };
    const auto outer_turn = [&](int j) { return outer_offset + double(b0 + j) / no; };
    const auto inner = [&](int i) { return first[k] + Index(i % ni); };
    const auto outer = [&](int j) { return first[k + 1] + Index((((b0 + j) % no) + no) % no); };
    for (int i = 0, j = 0; i < ni || j < no;) {
      if (j == no || (i < ni && inner_turn(i + 1) < outer_turn(j + 1))) {
        faces.push_back({inner(i), outer(j), inner(i + 1)});
        ++i;
      } else {
        faces.push_back({inner(i), outer(j), outer(j + 1)});
        ++j;
      }
    }
  }
  for (Vector2d& v : tri.vertices) v *= std::pow(1e-9, 1 - v.norm());
  std::shuffle(faces.begin(), faces.end(), rng);
  for (const auto& f : faces) {
    const int r = int(rng() % 3);
    for (int k = 0; k < 3; ++k) tri.triangles.push_back(f[(k + r) % 3]);
  }
  return tri;
}

double signed_area(const Triangulation& tri, Index t) {
  return 0.5 * cross(tri.corner(t, 1) - tri.corner(t, 0), tri.corner(t, 2) - tri.corner(t, 0));
}

// ---- Brute force, written independently of the index (plain formulas, no canonical edges) -------

std::array<double, 3> brute_barycentrics(const Triangulation& tri, Index t, const Vector2d& p) {
  const Vector2d a = tri.corner(t, 0), b = tri.corner(t, 1), c = tri.corner(t, 2);
  const double area = cross(b - a, c - a);
  return {cross(c - b, p - b) / area, cross(a - c, p - c) / area, cross(b - a, p - a) / area};
}

struct BruteContaining {
  Index lowest = kInvalid;  ///< lowest triangle with every barycentric >= -tolerance
  std::size_t count = 0;    ///< triangles with every barycentric > margin
};

BruteContaining brute_containing(const Triangulation& tri, const Vector2d& p, double tolerance,
                                 double margin) {
  BruteContaining result;
  for (Index t = 0; t < tri.size(); ++t) {
    const auto l = brute_barycentrics(tri, t, p);
    if (result.lowest == kInvalid && l[0] >= -tolerance && l[1] >= -tolerance && l[2] >= -tolerance)
      result.lowest = t;
    result.count += l[0] > margin && l[1] > margin && l[2] > margin;
  }
  return result;
}

double segment_distance(const Vector2d& a, const Vector2d& b, const Vector2d& p) {
  const Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

double brute_distance(const Triangulation& tri, Index t, const Vector2d& p) {
  const auto l = brute_barycentrics(tri, t, p);
  if (l[0] >= 0 && l[1] >= 0 && l[2] >= 0) return 0;
  double d = kInfinity;
  for (int k = 0; k < 3; ++k)
    d = std::min(d, segment_distance(tri.corner(t, k), tri.corner(t, (k + 1) % 3), p));
  return d;
}

double diameter(const Triangulation& tri, Index t) {
  return std::max({(tri.corner(t, 0) - tri.corner(t, 1)).norm(), (tri.corner(t, 1) - tri.corner(t, 2)).norm(),
                   (tri.corner(t, 2) - tri.corner(t, 0)).norm()});
}

Vector2d point_of(const Triangulation& tri, Index t, const Vector3d& bary) {
  return bary[0] * tri.corner(t, 0) + bary[1] * tri.corner(t, 1) + bary[2] * tri.corner(t, 2);
}

/// Checks locate() and count_strictly_containing() at p against brute force; returns a description
/// of the first disagreement, or an empty string. `expected` (when valid) is a triangle index known
/// by construction, e.g. the lowest triangle at a vertex.
std::string check_point(const Triangulation& tri, const TriangleLocator2& locator, const Vector2d& p,
                        Index expected = kInvalid) {
  // The message is only put together on a failure: the checks run for thousands of points.
  const auto fail = [&](const std::string& what) {
    std::ostringstream out;
    out.precision(17);
    out << "p = (" << p.x() << ", " << p.y() << "): " << what;
    return out.str();
  };
  const TriangleLocator2::Hit hit = locator.locate(p);
  constexpr double kMargin = 1e-9;
  const BruteContaining containing = brute_containing(tri, p, kTolerance, kMargin);
  const Index brute = containing.lowest;
  if (expected != kInvalid && brute != expected) return fail("brute force disagrees with the construction");
  if (hit.triangle >= tri.size()) return fail("no triangle");
  if ((hit.bary.array() < 0).any() || (hit.bary.array() > 1).any() || std::abs(hit.bary.sum() - 1) > 1e-15)
    return fail("barycentrics outside [0, 1] or not summing to 1");
  if (brute != kInvalid) {
    if (hit.triangle != brute)
      return fail("located " + std::to_string(hit.triangle) + ", lowest containing " + std::to_string(brute));
    if (hit.distance != 0) return fail("nonzero distance inside");
    if ((point_of(tri, hit.triangle, hit.bary) - p).norm() > 1e-10 * diameter(tri, hit.triangle))
      return fail("barycentrics do not give p back");
  } else {
    double nearest = kInfinity;
    for (Index t = 0; t < tri.size(); ++t) nearest = std::min(nearest, brute_distance(tri, t, p));
    if (!(hit.distance > 0)) return fail("outside, but distance not positive");
    if (std::abs(hit.distance - nearest) > 1e-12 * nearest)
      return fail("distance " + std::to_string(hit.distance) + ", nearest " + std::to_string(nearest));
    if (std::abs(brute_distance(tri, hit.triangle, p) - nearest) > 1e-12 * nearest)
      return fail("the returned triangle is not a nearest one");
    if (std::abs((point_of(tri, hit.triangle, hit.bary) - p).norm() - hit.distance) > 1e-12 * nearest)
      return fail("barycentrics are not the closest point");
  }
  if (locator.count_strictly_containing(p, 0) > 1) return fail("strictly inside two triangles");
  if (locator.count_strictly_containing(p, kMargin) != containing.count)
    return fail("count_strictly_containing disagrees with brute force");
  return {};
}

/// Runs check_point over query points of every kind and reports the first disagreement.
void check_against_brute_force(const Triangulation& tri, double box, std::mt19937_64& rng) {
  double smallest_area = kInfinity;
  for (Index t = 0; t < tri.size(); ++t) smallest_area = std::min(smallest_area, signed_area(tri, t));
  REQUIRE(smallest_area > 0);
  const TriangleLocator2 locator(tri.corner_uv());
  REQUIRE(locator.size() == tri.size());
  std::size_t failures = 0, checked = 0;
  std::string first;
  const auto check = [&](const Vector2d& p, Index expected = kInvalid) {
    const std::string failure = check_point(tri, locator, p, expected);
    ++checked;
    if (failure.empty()) return;
    if (failures++ == 0) first = failure;
  };
  std::uniform_real_distribution<double> unit(0, 1), coordinate(-box, box);

  // Anywhere in and around the domain.
  for (int i = 0; i < 1000; ++i) check({coordinate(rng), coordinate(rng)});
  // Inside random triangles, so that the tiny ones are hit as often as the large ones.
  for (int i = 0; i < 1000; ++i) {
    const Index t = Index(rng() % tri.size());
    const double r1 = std::sqrt(unit(rng)), r2 = unit(rng);
    const Vector3d bary(1 - r1, r1 * (1 - r2), r1 * r2);
    const Vector2d p = point_of(tri, t, bary);
    check(p);
    if (bary.minCoeff() > 0.01 && locator.count_strictly_containing(p, 0) != 1 && failures++ == 0)
      first = "a point well inside a triangle is not strictly inside exactly one";
  }
  // Exactly on vertices: the lowest triangle of the fan.
  std::vector<Index> lowest_at(tri.vertices.size(), kInvalid);
  for (Index c = 0; c < tri.triangles.size(); ++c)
    lowest_at[tri.triangles[c]] = std::min(lowest_at[tri.triangles[c]], c / 3);
  for (Index v = 0; v < tri.vertices.size(); v += 2) check(tri.vertices[v], lowest_at[v]);
  // On edges: the lower of the two triangles of an interior edge, the one triangle of a boundary
  // edge. a + t (b - a) is rounded off the line by far less than the tolerance.
  std::map<std::pair<Index, Index>, Index> lowest_on_edge;
  for (Index t = 0; t < tri.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Index a = tri.triangles[3 * t + k], b = tri.triangles[3 * t + (k + 1) % 3];
      const auto [it, inserted] = lowest_on_edge.emplace(std::pair{std::min(a, b), std::max(a, b)}, t);
      if (!inserted) it->second = std::min(it->second, t);
    }
  const std::vector<std::pair<std::pair<Index, Index>, Index>> edges(lowest_on_edge.begin(),
                                                                     lowest_on_edge.end());
  for (int i = 0; i < 1000; ++i) {
    const auto& [edge, lowest] = edges[rng() % edges.size()];
    const Vector2d a = tri.vertices[edge.first], b = tri.vertices[edge.second];
    check(a + (0.01 + 0.98 * unit(rng)) * (b - a), lowest);
  }
  // Far outside.
  for (int i = 0; i < 200; ++i) {
    const double angle = 2 * std::numbers::pi * unit(rng), radius = 1.5 + 3 * unit(rng);
    check({radius * std::cos(angle), radius * std::sin(angle)});
  }
  INFO(first);
  CHECK(checked > 3500);
  REQUIRE(failures == 0);
}

// ---- 3-D brute force -----------------------------------------------------------------------------

Vector3d segment_closest(const Vector3d& a, const Vector3d& b, const Vector3d& p) {
  const Vector3d d = b - a;
  return a + std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) * d;
}

/// Distance from p to face f: by projection onto its plane when the foot is inside, else to the
/// nearest edge (not Ericson's region method, which the index uses).
double brute_distance(const Mesh& mesh, Index f, const Vector3d& p) {
  const Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                 c = mesh.position(mesh.vertex(3 * f + 2));
  const Vector3d n = (b - a).cross(c - a).normalized();
  const Vector3d foot = p - n.dot(p - a) * n;
  if ((b - a).cross(foot - a).dot(n) >= 0 && (c - b).cross(foot - b).dot(n) >= 0 &&
      (a - c).cross(foot - c).dot(n) >= 0)
    return std::abs(n.dot(p - a));
  double d = kInfinity;
  for (const auto& [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
    d = std::min(d, (segment_closest(u, v, p) - p).norm());
  return d;
}

std::vector<Vector3d> query_points_3d(const Mesh& mesh, std::mt19937_64& rng) {
  Vector3d lo = mesh.position(0), hi = lo;
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    lo = lo.cwiseMin(mesh.position(v));
    hi = hi.cwiseMax(mesh.position(v));
  }
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<Vector3d> points;
  for (int i = 0; i < 300; ++i) {
    const Vector3d r(unit(rng), unit(rng), unit(rng));
    points.push_back(lo - Vector3d::Ones() + (hi - lo + 2 * Vector3d::Ones()).cwiseProduct(r));
  }
  for (Index v = 0; v < mesh.num_vertices(); v += 7) points.push_back(mesh.position(v));
  // Just off random faces, both sides, and on them.
  for (int i = 0; i < 300; ++i) {
    const Index f = Index(rng() % mesh.num_faces());
    const Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                   c = mesh.position(mesh.vertex(3 * f + 2));
    const double r1 = std::sqrt(unit(rng)), r2 = unit(rng);
    const Vector3d q = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c;
    const Vector3d n = (b - a).cross(c - a).normalized();
    points.push_back(q + (unit(rng) - 0.5) * 1e-3 * n);
    points.push_back(q);
  }
  return points;
}

void check_closest(const Mesh& mesh, std::span<const Index> faces, std::mt19937_64& rng) {
  std::vector<Index> included(faces.begin(), faces.end());
  if (included.empty())
    for (Index f = 0; f < mesh.num_faces(); ++f) included.push_back(f);
  std::vector<char> is_included(mesh.num_faces(), 0);
  for (const Index f : included) is_included[f] = 1;
  const TriangleTree3 tree(mesh, faces);
  std::size_t failures = 0;
  std::string first;
  for (const Vector3d& p : query_points_3d(mesh, rng)) {
    const TriangleTree3::Hit hit = tree.closest(p);
    double nearest = kInfinity;
    for (const Index f : included) nearest = std::min(nearest, brute_distance(mesh, f, p));
    std::string failure;
    if (hit.face >= mesh.num_faces() || !is_included[hit.face])
      failure = "face not among the included";
    else if (std::abs(hit.distance - nearest) > 1e-12)
      failure = "distance " + std::to_string(hit.distance) + ", brute force " + std::to_string(nearest);
    else if (std::abs((hit.point - p).norm() - hit.distance) > 1e-14)
      failure = "distance is not that of the returned point";
    else if (brute_distance(mesh, hit.face, hit.point) > 1e-12)
      failure = "returned point is not on the returned face";
    if (!failure.empty() && failures++ == 0) first = failure;
  }
  INFO(first);
  REQUIRE(failures == 0);
}

bool same_hit(const TriangleLocator2::Hit& a, const TriangleLocator2::Hit& b) {
  return a.triangle == b.triangle &&
         std::bit_cast<std::uint64_t>(a.distance) == std::bit_cast<std::uint64_t>(b.distance) &&
         std::bit_cast<std::uint64_t>(a.bary[0]) == std::bit_cast<std::uint64_t>(b.bary[0]) &&
         std::bit_cast<std::uint64_t>(a.bary[1]) == std::bit_cast<std::uint64_t>(b.bary[1]) &&
         std::bit_cast<std::uint64_t>(a.bary[2]) == std::bit_cast<std::uint64_t>(b.bary[2]);
}

Mesh transformed(const Mesh& mesh, double scale, const Vector3d& shift) {
  std::vector<double> p;
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    const Vector3d q = scale * mesh.position(v) + shift;
    p.insert(p.end(), {q.x(), q.y(), q.z()});
  }
  return Mesh(p, mesh.triangles());
}

}  // namespace

TEST_CASE("locate on a single triangle: inside, outside, tolerance", "[spatial_index]") {
  const std::vector<Vector2d> uv = {{0, 0}, {1, 0}, {0, 1}};
  const TriangleLocator2 locator(uv);
  REQUIRE(locator.size() == 1);

  auto hit = locator.locate({0.25, 0.25});
  CHECK(hit.triangle == 0);
  CHECK(hit.distance == 0);
  CHECK((hit.bary - Vector3d(0.5, 0.25, 0.25)).norm() < 1e-15);

  hit = locator.locate({2, 2});  // nearest: the middle of the hypotenuse
  CHECK(hit.triangle == 0);
  CHECK(hit.distance == Approx(1.5 * std::sqrt(2.0)).epsilon(1e-14));
  CHECK((hit.bary - Vector3d(0, 0.5, 0.5)).norm() < 1e-15);

  hit = locator.locate({-1, -1});  // nearest: corner 0
  CHECK(hit.distance == Approx(std::sqrt(2.0)).epsilon(1e-14));
  CHECK(hit.bary == Vector3d(1, 0, 0));

  // Relative barycentric -1e-10 below edge 0-1: outside at the default tolerance, inside at 1e-9,
  // with the negative coordinate clamped.
  const Vector2d below(0.5, -1e-10);
  hit = locator.locate(below);
  CHECK(hit.distance == Approx(1e-10).epsilon(1e-6));
  hit = locator.locate(below, 1e-9);
  CHECK(hit.distance == 0);
  CHECK(hit.bary.minCoeff() == 0);
  CHECK(hit.bary.sum() == Approx(1).epsilon(1e-15));

  CHECK(locator.count_strictly_containing({0.25, 0.25}, 0) == 1);
  CHECK(locator.count_strictly_containing({0.25, 0.25}, 0.3) == 0);
  CHECK(locator.count_strictly_containing({0.5, 0}, 0) == 0);        // on an edge
  CHECK(locator.count_strictly_containing({0.5, -0.1}, -0.2) == 1);  // negative margin grows it
}

TEST_CASE("locate's tolerance is relative to the triangle's size", "[spatial_index]") {
  // The same triangle at 1e-12 of the size, far from the origin: the same answers.
  const Vector2d origin(0.3, -0.7);
  const double s = 1e-12;
  const std::vector<Vector2d> uv = {origin, origin + Vector2d(s, 0), origin + Vector2d(0, s)};
  const TriangleLocator2 locator(uv);
  const Vector2d near_edge = origin + Vector2d(0.5 * s, -1e-3 * s);  // relative -1e-3
  CHECK(locator.locate(near_edge).distance > 0);
  CHECK(locator.locate(near_edge, 1e-2).distance == 0);
  const auto hit = locator.locate(origin + Vector2d(0.25 * s, 0.25 * s));
  CHECK(hit.distance == 0);
  CHECK((hit.bary - Vector3d(0.5, 0.25, 0.25)).norm() < 1e-3);  // p itself is rounded at 1e-17
}

TEST_CASE("locate breaks ties by the lowest triangle index", "[spatial_index]") {
  // A square cut along its diagonal, listed both ways round.
  const Vector2d a(0, 0), b(1, 0), c(1, 1), d(0, 1);
  for (const bool swapped : {false, true}) {
    std::vector<Vector2d> uv = {a, b, c, a, c, d};
    if (swapped) std::rotate(uv.begin(), uv.begin() + 3, uv.end());
    const TriangleLocator2 locator(uv);
    CHECK(locator.locate({0.5, 0.5}).triangle == 0);  // on the shared diagonal
    CHECK(locator.locate(a).triangle == 0);           // a shared vertex
    CHECK(locator.locate(c).triangle == 0);
    CHECK(locator.locate({0.7, 0.2}).triangle == (swapped ? 1u : 0u));
    const auto outside = locator.locate({-1, -1});  // nearest to a, a corner of both
    CHECK(outside.triangle == 0);
    CHECK(outside.distance == Approx(std::sqrt(2.0)).epsilon(1e-14));
  }
  // Ten copies of one triangle, and a clockwise copy (it counts too).
  std::vector<Vector2d> uv;
  for (int i = 0; i < 10; ++i) uv.insert(uv.end(), {a, b, d});
  uv.insert(uv.end(), {a, d, b});
  const TriangleLocator2 copies(uv);
  CHECK(copies.locate({0.2, 0.2}).triangle == 0);
  CHECK(copies.count_strictly_containing({0.2, 0.2}, 0) == 11);
  // A zero-area triangle contains nothing, though it is the nearest.
  const std::vector<Vector2d> sliver = {a, b, Vector2d(2, 0), Vector2d(5, 5), Vector2d(6, 5), Vector2d(5, 6)};
  const auto hit = TriangleLocator2(sliver).locate({0.5, 0});
  CHECK(hit.triangle == 0);
  CHECK(hit.distance == 0);
}

TEST_CASE("nearest-point ties go to the lowest index across leaves", "[spatial_index]") {
  // A fan of 30 triangles around the corner (0, 0) of a quarter disk, and the same as a cone in 3-D:
  // a query beyond the apex is exactly equally far from every triangle, which fill several leaves.
  // The lowest index is moved through every fan position.
  constexpr int kFan = 30;
  const auto rim = [](int i) {
    const double angle = 0.5 * std::numbers::pi * i / kFan;
    return Vector2d(std::cos(angle), std::sin(angle));
  };
  const Mesh cone = [&] {
    std::vector<double> p = {0, 0, 1};
    std::vector<Index> t;
    for (int i = 0; i < kFan; ++i) {
      const double angle = 2 * std::numbers::pi * i / kFan;
      p.insert(p.end(), {std::cos(angle), std::sin(angle), 0});
      t.insert(t.end(), {0, Index(1 + i), Index(1 + (i + 1) % kFan)});
    }
    return Mesh(p, t);
  }();
  for (int lowest = 0; lowest < kFan; ++lowest) {
    std::vector<Vector2d> uv;
    for (int k = 0; k < kFan; ++k) {
      const int i = (k + lowest) % kFan;
      uv.insert(uv.end(), {Vector2d(0, 0), rim(i), rim(i + 1)});
    }
    const auto hit = TriangleLocator2(uv).locate({-1, -1});
    CHECK(hit.triangle == 0);
    CHECK(hit.distance == std::sqrt(2.0));
    CHECK(hit.bary == Vector3d(1, 0, 0));

    std::vector<Index> faces;
    for (int k = 0; k < kFan; ++k) faces.push_back(Index((k + lowest) % kFan));
    const auto closest = TriangleTree3(cone, faces).closest({0, 0, 3});
    CHECK(closest.face == 0);
    CHECK(closest.distance == 2);
  }
}

TEST_CASE("empty indices", "[spatial_index]") {
  const TriangleLocator2 locator(std::span<const Vector2d>{});
  CHECK(locator.size() == 0);
  CHECK(locator.locate({0, 0}).triangle == kInvalid);
  CHECK(locator.locate({0, 0}).distance == kInfinity);
  CHECK(locator.count_strictly_containing({0, 0}, 0) == 0);
  const TriangleTree3 tree{Mesh()};
  CHECK(tree.closest({0, 0, 0}).face == kInvalid);
  CHECK(tree.closest({0, 0, 0}).distance == kInfinity);
  CHECK(max_distance({}, tree) == 0);
}

TEST_CASE("locate agrees with brute force on a jittered grid", "[spatial_index]") {
  std::mt19937_64 rng(7);
  check_against_brute_force(jittered_grid(24, rng), 1.3, rng);
}

TEST_CASE("locate agrees with brute force on a strongly graded triangulation", "[spatial_index]") {
  std::mt19937_64 rng(11);
  const Triangulation tri = graded_disk(16, rng);
  REQUIRE(tri.size() == 6 * 16 * 16);
  double smallest = kInfinity, largest = 0;
  for (Index t = 0; t < tri.size(); ++t) {
    smallest = std::min(smallest, diameter(tri, t));
    largest = std::max(largest, diameter(tri, t));
  }
  REQUIRE(smallest < 1e-9);
  REQUIRE(largest > 0.5);
  check_against_brute_force(tri, 1.1, rng);
}

TEST_CASE("locate does not depend on the thread count", "[spatial_index]") {
  // Large enough for the parallel build; results compared bit for bit.
  std::mt19937_64 rng(3);
  const Triangulation tri = graded_disk(90, rng);
  const std::vector<Vector2d> uv = tri.corner_uv();
  std::vector<Vector2d> points;
  std::uniform_real_distribution<double> coordinate(-1.1, 1.1), unit(0, 1);
  for (int i = 0; i < 8000; ++i) {
    if (i % 2) {
      points.emplace_back(coordinate(rng), coordinate(rng));
    } else {  // inside a random triangle, mostly tiny ones
      const Index t = Index(rng() % tri.size());
      points.push_back(point_of(tri, t, Vector3d(unit(rng), unit(rng), unit(rng)).normalized().cwiseAbs2()));
    }
  }
  const auto run = [&](int threads) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const TriangleLocator2 locator(uv);
    std::vector<TriangleLocator2::Hit> hits(points.size());
    tbb::parallel_for(std::size_t{0}, points.size(),
                      [&](std::size_t i) { hits[i] = locator.locate(points[i]); });
    return hits;
  };
  const auto one = run(1), many = run(4);
  std::size_t different = 0;
  for (std::size_t i = 0; i < points.size(); ++i) different += !same_hit(one[i], many[i]);
  CHECK(different == 0);
  // Spot checks of the large tree against brute force.
  const TriangleLocator2 locator(uv);
  std::string first;
  for (std::size_t i = 0; i < points.size() && first.empty(); i += 211)
    first = check_point(tri, locator, points[i]);
  CHECK(first == "");
}

TEST_CASE("closest agrees with brute force on a sphere and a torus", "[spatial_index]") {
  std::mt19937_64 rng(5);
  SECTION("sphere") { check_closest(make_sphere(2), {}, rng); }
  SECTION("torus") { check_closest(make_torus(2.0, 0.7, 24, 12), {}, rng); }
  SECTION("a subset of the torus faces") {
    const Mesh torus = make_torus(2.0, 0.7, 24, 12);
    std::vector<Index> faces;
    for (Index f = torus.num_faces(); f-- > 0;)
      if (f % 3 != 0 && (f / 48) % 4 != 1) faces.push_back(f);  // descending, with whole bands missing
    check_closest(torus, faces, rng);
  }
}

TEST_CASE("closest breaks ties by the lowest face index", "[spatial_index]") {
  const Mesh octahedron = test::octahedron();
  const TriangleTree3 tree(octahedron);
  const auto hit = tree.closest({0, 0, 3});  // the top vertex, shared by faces 0..3
  CHECK(hit.face == 0);
  CHECK(hit.distance == 2);
  CHECK(hit.point == Vector3d(0, 0, 1));
}

TEST_CASE("max_distance between a surface and copies of it", "[spatial_index]") {
  const Mesh sphere = make_sphere(3);
  const TriangleTree3 tree(sphere);
  const std::vector<double> own = surface_samples(sphere);
  CHECK(max_distance(own, tree) < 1e-15);
  // Scaled by 1.1 about the centre: the vertices are 0.1 from their originals, which are their
  // closest points (the sphere's polyhedron is convex and inscribed); every other sample is nearer.
  const std::vector<double> scaled = surface_samples(transformed(sphere, 1.1, Vector3d::Zero()));
  CHECK(max_distance(scaled, tree) == Approx(0.1).epsilon(1e-13));
  // A flat grid lifted by 0.5: every sample is right above the original.
  const Mesh grid = test::grid_disk(8);
  const std::vector<double> lifted = surface_samples(transformed(grid, 1, Vector3d(0, 0, 0.5)));
  CHECK(max_distance(lifted, TriangleTree3(grid)) == 0.5);
  // The same answer, bit for bit, on one thread and many.
  double one = 0;
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = max_distance(scaled, TriangleTree3(sphere));
  }
  CHECK(std::bit_cast<std::uint64_t>(one) == std::bit_cast<std::uint64_t>(max_distance(scaled, tree)));
}

TEST_CASE("surface_samples: vertices, centroids and each edge's midpoint once", "[spatial_index]") {
  const Mesh sphere = make_sphere(2);
  const std::vector<double> samples = surface_samples(sphere);
  const std::size_t nv = sphere.num_vertices(), nf = sphere.num_faces(), ne = 3 * nf / 2;
  REQUIRE(samples.size() == 3 * (nv + nf + ne));
  for (Index v = 0; v < nv; ++v)
    CHECK(Vector3d(samples[3 * v], samples[3 * v + 1], samples[3 * v + 2]) == sphere.position(v));
  // Face 0 is first: its centroid, then its three midpoints.
  const Vector3d a = sphere.position(sphere.vertex(0)), b = sphere.position(sphere.vertex(1)),
                 c = sphere.position(sphere.vertex(2));
  const auto sample = [&](std::size_t i) {
    return Vector3d(samples[3 * i], samples[3 * i + 1], samples[3 * i + 2]);
  };
  CHECK((sample(nv) - (a + b + c) / 3).norm() < 1e-15);
  CHECK((sample(nv + 1) - (a + b) / 2).norm() < 1e-15);
  CHECK((sample(nv + 2) - (b + c) / 2).norm() < 1e-15);
  CHECK((sample(nv + 3) - (c + a) / 2).norm() < 1e-15);
  // All points distinct.
  std::vector<std::array<double, 3>> points;
  for (std::size_t i = 0; i < samples.size() / 3; ++i)
    points.push_back({samples[3 * i], samples[3 * i + 1], samples[3 * i + 2]});
  std::sort(points.begin(), points.end());
  CHECK(std::adjacent_find(points.begin(), points.end()) == points.end());

  // Two adjacent faces of the octahedron, listed out of order: 4 vertices, 5 edges.
  const Mesh octahedron = test::octahedron();
  const std::vector<Index> faces = {1, 0};  // (1, 2, 4) and (0, 1, 4) share the edge 1-4
  const std::vector<double> two = surface_samples(octahedron, faces);
  REQUIRE(two.size() == 3 * (4 + 2 + 5));
  const std::vector<double> expected_vertices = {1, 0, 0, 0, 1, 0, -1, 0, 0, 0, 0, 1};  // 0, 1, 2, 4
  CHECK(std::vector<double>(two.begin(), two.begin() + 12) == expected_vertices);
  // Face 1 gives its centroid and 3 midpoints; face 0 its centroid and the midpoints of 0-1, 4-0.
  const Vector3d mid_01 = (octahedron.position(0) + octahedron.position(1)) / 2;
  const Vector3d mid_40 = (octahedron.position(4) + octahedron.position(0)) / 2;
  CHECK(Vector3d(two[27], two[28], two[29]) == mid_01);
  CHECK(Vector3d(two[30], two[31], two[32]) == mid_40);
}

namespace {

/// Splits the edge opposite corner k of triangle t at s (from corner k + 1), and its neighbour
/// across it when there is one, as the metamesh refines: each split triangle keeps its index for
/// one half, the other half is appended. Returns the triangles changed or added.
std::vector<Index> split_edge(Triangulation& tri, Index t, int k, double s) {
  const Index a = tri.triangles[3 * t + (k + 1) % 3], b = tri.triangles[3 * t + (k + 2) % 3];
  const Index v = Index(tri.vertices.size());
  tri.vertices.push_back((1 - s) * tri.vertices[a] + s * tri.vertices[b]);
  std::vector<Index> changed;
  auto halve = [&](Index u, Index from, Index to) {  // triangle u with edge from -> to
    int j = 0;
    while (!(tri.triangles[3 * u + (j + 1) % 3] == from && tri.triangles[3 * u + (j + 2) % 3] == to)) ++j;
    const Index apex = tri.triangles[3 * u + j];
    tri.triangles[3 * u] = apex, tri.triangles[3 * u + 1] = from, tri.triangles[3 * u + 2] = v;
    changed.push_back(u);
    changed.push_back(tri.size());
    for (Index w : {apex, v, to}) tri.triangles.push_back(w);
  };
  Index neighbour = kInvalid;
  for (Index u = 0; u < tri.size() && neighbour == kInvalid; ++u)
    for (int j = 0; j < 3; ++j)
      if (tri.triangles[3 * u + (j + 1) % 3] == b && tri.triangles[3 * u + (j + 2) % 3] == a) neighbour = u;
  halve(t, a, b);
  if (neighbour != kInvalid) halve(neighbour, b, a);
  return changed;
}

/// Splits triangle t at an interior point into three (t keeps one of them).
std::vector<Index> split_triangle(Triangulation& tri, Index t, const Vector3d& bary) {
  const Index v = Index(tri.vertices.size());
  tri.vertices.push_back(point_of(tri, t, bary));
  const Index a = tri.triangles[3 * t], b = tri.triangles[3 * t + 1], c = tri.triangles[3 * t + 2];
  tri.triangles[3 * t + 2] = v;
  std::vector<Index> changed{t, tri.size(), tri.size() + 1};
  for (Index w : {b, c, v, c, a, v}) tri.triangles.push_back(w);
  return changed;
}

}  // namespace

TEST_CASE("an updated locator answers as one built anew, after rounds of splits", "[spatial_index]") {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> unit(0, 1), coordinate(-1.2, 1.2);
  for (const bool graded : {false, true}) {
    CAPTURE(graded);
    Triangulation tri = graded ? graded_disk(12, rng) : jittered_grid(16, rng);
    TriangleLocator2 locator(tri.corner_uv());
    std::vector<Index> changed;  // since the full build, ascending
    for (int round = 0; round < 4; ++round) {
      CAPTURE(round);
      // Refinement concentrated in one corner of the domain, as in a distorted patch, plus a few
      // splits anywhere.
      for (int i = 0; i < 60; ++i) {
        Index t = Index(rng() % tri.size());
        if (i % 4 != 0)
          for (int tries = 0; tries < 50 && (tri.corner(t, 0).x() < 0 || tri.corner(t, 0).y() < 0); ++tries)
            t = Index(rng() % tri.size());
        const std::vector<Index> now =
            i % 5 == 0 ? split_triangle(tri, t, Vector3d(1, 1, 1) / 3)
                       : split_edge(tri, t, int(rng() % 3), i % 2 ? 0.5 : 0.2 + 0.6 * unit(rng));
        changed.insert(changed.end(), now.begin(), now.end());
      }
      std::sort(changed.begin(), changed.end());
      changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
      std::vector<Vector2d> uv;
      for (Index t : changed)
        for (int k = 0; k < 3; ++k) uv.push_back(tri.corner(t, k));
      locator.update(changed, uv, tri.size());
      REQUIRE(locator.size() == tri.size());
      const TriangleLocator2 fresh(tri.corner_uv());
      const TriangleLocator2 copy = locator;
      std::vector<Vector2d> points;
      for (int i = 0; i < 1500; ++i) points.emplace_back(coordinate(rng), coordinate(rng));  // also outside
      for (int i = 0; i < 1500; ++i) {
        const Index t = changed[rng() % changed.size()];  // mostly in changed triangles and on their edges
        Vector3d bary(unit(rng), unit(rng), unit(rng));
        if (i % 3 == 0) bary[i % 2] = 0;
        points.push_back(point_of(tri, t, bary / bary.sum()));
      }
      for (const Vector2d& v : tri.vertices) points.push_back(v);
      std::size_t different = 0, miscounted = 0;
      std::string first;
      for (const Vector2d& p : points) {
        different +=
            !same_hit(locator.locate(p), fresh.locate(p)) || !same_hit(copy.locate(p), fresh.locate(p));
        miscounted += locator.count_strictly_containing(p, 1e-9) != fresh.count_strictly_containing(p, 1e-9);
      }
      CHECK(different == 0);
      CHECK(miscounted == 0);
      for (std::size_t i = 0; i < points.size() && first.empty(); i += 97)
        first = check_point(tri, locator, points[i]);
      CHECK(first == "");
    }
  }
}
