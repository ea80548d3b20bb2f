#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include <tbb/task_arena.h>
#include <catch2/catch.hpp>

#include "errors.h"
#include "mesh.h"
#include "mesh_validation.h"
#include "procedural.h"

namespace {

using namespace genusmap;

// What make_genus_surface() promises in procedural.h; the measured worst cases over genus 0..32
// and sizes from the minimum up to 2M faces are 16.1 degrees, valence 8 and a 5.9% count error.
constexpr double kMinAngleDegrees = 15.0;
constexpr Index kMaxValence = 8;
constexpr double kFaceCountTolerance = 0.10;
// Adjacent faces of a fold or a flipped triangle differ by nearly 180 degrees; the coarsest
// half-round walls (three segments) turn by 60 degrees plus the bend.
constexpr double kMaxDihedralDegrees = 75.0;

Index min_faces(int genus) { return 250 * Index(genus + 1); }

Eigen::Vector3d face_normal(const Mesh& mesh, Index f) {
  const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                        c = mesh.position(mesh.vertex(3 * f + 2));
  return (b - a).cross(c - a);
}

double signed_volume(const Mesh& mesh) {
  double six_volume = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                          c = mesh.position(mesh.vertex(3 * f + 2));
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6;
}

double min_angle_degrees(const Mesh& mesh) {
  double smallest = 180;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    for (Index k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = mesh.position(mesh.vertex(3 * f + k));
      const Eigen::Vector3d u = (mesh.position(mesh.vertex(3 * f + (k + 1) % 3)) - p).normalized();
      const Eigen::Vector3d v = (mesh.position(mesh.vertex(3 * f + (k + 2) % 3)) - p).normalized();
      smallest = std::min(smallest, std::acos(std::clamp(u.dot(v), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  }
  return smallest;
}

Index max_valence(const Mesh& mesh) {
  std::vector<Index> faces_at(mesh.num_vertices(), 0);
  for (Index v : mesh.triangles()) ++faces_at[v];
  // On a closed manifold the number of faces at a vertex equals its number of edges.
  return *std::max_element(faces_at.begin(), faces_at.end());
}

/// The largest angle between the normals of two faces sharing an edge. \pre corner table built.
double max_dihedral_degrees(const Mesh& mesh) {
  double largest = 0;
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index o = mesh.opposite(c);
    if (o == kInvalid) return 180;
    const double cosine =
        face_normal(mesh, Mesh::face(c)).normalized().dot(face_normal(mesh, Mesh::face(o)).normalized());
    largest = std::max(largest, std::acos(std::clamp(cosine, -1.0, 1.0)) * 180 / std::numbers::pi);
  }
  return largest;
}

/// Number of vertices whose position equals another vertex's.
Index coincident_vertices(const Mesh& mesh) {
  std::vector<std::array<double, 3>> p(mesh.num_vertices());
  for (Index v = 0; v < mesh.num_vertices(); ++v) p[v] = {mesh.x()[v], mesh.y()[v], mesh.z()[v]};
  std::sort(p.begin(), p.end());
  Index count = 0;
  for (std::size_t i = 1; i < p.size(); ++i) count += p[i] == p[i - 1];
  return count;
}

/// Every property a closed-surface stage relies on, with the genus expected.
void require_closed_surface(Mesh& mesh, int genus) {
  const TopologyReport report = validate_mesh(mesh);
  INFO("defect: " << closed_surface_defect(report));
  CHECK(closed_surface_defect(report).empty());
  REQUIRE(report.genus.has_value());
  CHECK(*report.genus == genus);
  CHECK(report.components == 1);
  CHECK(report.closed());
  CHECK(report.boundary_edges == 0);
  CHECK(report.manifold());
  CHECK(report.orientable);
  CHECK(report.inconsistent_edges == 0);
  CHECK(report.degenerate_faces == 0);
  CHECK(report.zero_area_faces == 0);
  CHECK(report.nonfinite_vertices == 0);
  CHECK(report.unreferenced_vertices == 0);
  CHECK(report.euler_characteristic == 2 - 2 * genus);
  CHECK(coincident_vertices(mesh) == 0);
  CHECK(signed_volume(mesh) > 0);
  REQUIRE_NOTHROW(mesh.build_corner_table());
  CHECK(check_invariants(mesh).empty());
}

bool same_arrays(const Mesh& a, const Mesh& b) {
  return std::ranges::equal(a.x(), b.x()) && std::ranges::equal(a.y(), b.y()) &&
         std::ranges::equal(a.z(), b.z()) && std::ranges::equal(a.triangles(), b.triangles());
}

}  // namespace

TEST_CASE("make_sphere gives a closed unit icosphere with exact counts", "[procedural]") {
  for (int k = 0; k <= 4; ++k) {
    INFO("subdivisions = " << k);
    Mesh sphere = make_sphere(k);
    const Index scale = Index(1) << (2 * k);
    CHECK(sphere.num_faces() == 20 * scale);
    CHECK(sphere.num_vertices() == 10 * scale + 2);
    require_closed_surface(sphere, 0);
    double radius_error = 0;
    for (Index v = 0; v < sphere.num_vertices(); ++v)
      radius_error = std::max(radius_error, std::abs(sphere.position(v).norm() - 1));
    CHECK(radius_error < 1e-12);
    // Every face normal points away from the centre.
    for (Index f = 0; f < sphere.num_faces(); ++f)
      REQUIRE(face_normal(sphere, f).dot(sphere.position(sphere.vertex(3 * f))) > 0);
  }
  // The inscribed polyhedron approaches the ball's volume from below.
  const double volume = signed_volume(make_sphere(5));
  CHECK(volume < 4 * std::numbers::pi / 3);
  CHECK(volume > 0.995 * 4 * std::numbers::pi / 3);
}

TEST_CASE("make_sphere rejects subdivision levels out of range", "[procedural]") {
  CHECK_THROWS_AS(make_sphere(-1), InvalidInput);
  CHECK_THROWS_AS(make_sphere(11), InvalidInput);
}

TEST_CASE("make_torus gives a genus-1 surface with exact counts", "[procedural]") {
  const auto [nu, nv] = GENERATE(std::pair<Index, Index>{3, 3}, std::pair<Index, Index>{24, 12},
                                 std::pair<Index, Index>{64, 32});
  INFO("nu = " << nu << ", nv = " << nv);
  Mesh torus = make_torus(2.0, 0.5, nu, nv);
  CHECK(torus.num_faces() == 2 * nu * nv);
  CHECK(torus.num_vertices() == nu * nv);
  require_closed_surface(torus, 1);
  for (Index v = 0; v < torus.num_vertices(); ++v) {
    const Eigen::Vector3d p = torus.position(v);
    REQUIRE(std::hypot(std::hypot(p.x(), p.y()) - 2.0, p.z()) == Approx(0.5).epsilon(1e-12));
  }
  if (nu >= 64) {
    const double exact = 2 * std::numbers::pi * std::numbers::pi * 2.0 * 0.5 * 0.5;
    CHECK(signed_volume(torus) == Approx(exact).epsilon(0.02));
  }
}

TEST_CASE("make_torus rejects bad arguments", "[procedural]") {
  CHECK_THROWS_AS(make_torus(2, 0.5, 2, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(2, 0.5, 8, 2), InvalidInput);
  CHECK_THROWS_AS(make_torus(1, 1, 8, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(1, 2, 8, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(1, 0, 8, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(1, -0.5, 8, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(std::numeric_limits<double>::quiet_NaN(), 0.5, 8, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(std::numeric_limits<double>::infinity(), 0.5, 8, 8), InvalidInput);
  CHECK_THROWS_AS(make_torus(2, 0.5, 100000, 100000), InvalidInput);
}

TEST_CASE("make_genus_surface gives a clean closed surface of the requested genus", "[procedural]") {
  // The minimum size for every genus tested, and one moderate size each.
  const auto [genus, faces] = GENERATE(
      std::pair<int, Index>{0, 250}, std::pair<int, Index>{0, 3000}, std::pair<int, Index>{1, 500},
      std::pair<int, Index>{1, 4000}, std::pair<int, Index>{2, 750}, std::pair<int, Index>{2, 6000},
      std::pair<int, Index>{3, 1000}, std::pair<int, Index>{3, 2000}, std::pair<int, Index>{3, 12000},
      std::pair<int, Index>{5, 1500}, std::pair<int, Index>{5, 10000}, std::pair<int, Index>{8, 2250},
      std::pair<int, Index>{8, 16000}, std::pair<int, Index>{13, 3500}, std::pair<int, Index>{13, 26000},
      std::pair<int, Index>{32, 8250}, std::pair<int, Index>{32, 30000});
  INFO("genus = " << genus << ", faces requested = " << faces);
  Mesh mesh = make_genus_surface(genus, faces);
  CHECK(std::abs(double(mesh.num_faces()) - faces) <= kFaceCountTolerance * faces);
  require_closed_surface(mesh, genus);
  CHECK(min_angle_degrees(mesh) > kMinAngleDegrees);
  CHECK(max_valence(mesh) <= kMaxValence);
  CHECK(max_dihedral_degrees(mesh) < kMaxDihedralDegrees);

  // Centred, largest extent 2 along x, then y, thinnest along z.
  const TopologyReport report = validate_mesh(mesh);
  const double ex = report.bbox_max[0] - report.bbox_min[0];
  const double ey = report.bbox_max[1] - report.bbox_min[1];
  const double ez = report.bbox_max[2] - report.bbox_min[2];
  CHECK(ex == Approx(2.0).epsilon(1e-12));
  CHECK(ex > ey);
  CHECK(ey > ez);
  for (int k = 0; k < 3; ++k) CHECK(report.bbox_min[k] + report.bbox_max[k] == Approx(0.0).margin(1e-12));
}

TEST_CASE("make_genus_surface is smooth at a finer resolution", "[procedural]") {
  // Folds would show as large dihedral angles; a smooth surface's shrink with the edge length.
  Mesh mesh = make_genus_surface(3, 60000);
  require_closed_surface(mesh, 3);
  CHECK(max_dihedral_degrees(mesh) < 25.0);
  CHECK(min_angle_degrees(mesh) > 20.0);
}

TEST_CASE("make_genus_surface hits the requested face count", "[procedural]") {
  // Every 37% from the minimum; the upper ends keep the case quick in a sanitizer build, and the
  // [large] case covers two million faces.
  for (const auto& [genus, largest] :
       {std::pair{0, 30000.0}, std::pair{1, 30000.0}, std::pair{3, 60000.0}, std::pair{32, 40000.0}}) {
    for (double faces = min_faces(genus); faces <= largest; faces *= 1.37) {
      const Index request = Index(faces);
      INFO("genus = " << genus << ", faces requested = " << request);
      const Mesh mesh = make_genus_surface(genus, request);
      CHECK(std::abs(double(mesh.num_faces()) - request) <= kFaceCountTolerance * request);
    }
  }
}

TEST_CASE("make_genus_surface is deterministic", "[procedural]") {
  const Mesh first = make_genus_surface(5, 20000);
  const Mesh again = make_genus_surface(5, 20000);
  CHECK(same_arrays(first, again));
  // The arrays must not depend on how TBB schedules the work either.
  tbb::task_arena serial(1);
  const Mesh one_thread = serial.execute([] { return make_genus_surface(5, 20000); });
  CHECK(same_arrays(first, one_thread));
  tbb::task_arena serial_sphere(1);
  CHECK(same_arrays(make_sphere(3), serial_sphere.execute([] { return make_sphere(3); })));
}

TEST_CASE("make_genus_surface rejects bad arguments", "[procedural]") {
  CHECK_THROWS_AS(make_genus_surface(-1, 10000), InvalidInput);
  CHECK_THROWS_AS(make_genus_surface(33, 100000), InvalidInput);
  CHECK_THROWS_AS(make_genus_surface(0, 0), InvalidInput);
  CHECK_THROWS_AS(make_genus_surface(3, min_faces(3) - 1), InvalidInput);
  CHECK_THROWS_AS(make_genus_surface(32, 1000), InvalidInput);
  CHECK_THROWS_AS(make_genus_surface(1, 200'000'000), InvalidInput);
  CHECK_NOTHROW(make_genus_surface(32, min_faces(32)));
  try {
    make_genus_surface(32, 1000);
  } catch (const InvalidInput& e) {
    CHECK_THAT(e.what(), Catch::Contains("8250"));
  }
}

// Too slow for a sanitizer build; run with `procedural_test [large]`.
TEST_CASE("make_genus_surface at two million faces", "[.][large]") {
  for (int genus : {0, 3, 32}) {
    INFO("genus = " << genus);
    Mesh mesh = make_genus_surface(genus, 2'000'000);
    CHECK(std::abs(double(mesh.num_faces()) - 2e6) <= kFaceCountTolerance * 2e6);
    require_closed_surface(mesh, genus);
    CHECK(min_angle_degrees(mesh) > kMinAngleDegrees);
    CHECK(max_valence(mesh) <= kMaxValence);
  }
}
