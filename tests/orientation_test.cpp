// Screen orientation: the rotation's rows, the conventions of the default view, and the inputs it
// refuses.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "errors.h"
#include "orientation.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

constexpr double kTight = 1e-12;

void require_rotation(const Eigen::Matrix3d& r) {
  REQUIRE((r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < kTight);
  REQUIRE(r.determinant() == Approx(1.0).margin(kTight));
}

}  // namespace

TEST_CASE("the standard orientation looks down -Z with +Y up", "[orientation]") {
  const Orientation o = Orientation::standard();
  REQUIRE(o.rotation == Eigen::Matrix3d::Identity());
  const Orientation same = Orientation::from_up_view({0, 1, 0}, {0, 0, -1});
  REQUIRE((same.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < kTight);

  const Mesh mesh = octahedron();
  const ScreenCoordinates s = screen_coordinates(mesh, o);
  REQUIRE(s.x.size() == mesh.num_vertices());
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    CHECK(s.x[v] == mesh.x()[v]);
    CHECK(s.y[v] == mesh.y()[v]);
    CHECK(s.depth[v] == mesh.z()[v]);
  }
}

TEST_CASE("from_up_view builds a right-handed screen frame", "[orientation]") {
  SECTION("up +X, view -Z: screen x is -Y") {
    const Orientation o = Orientation::from_up_view({1, 0, 0}, {0, 0, -1});
    require_rotation(o.rotation);
    REQUIRE((o.rotation.row(0).transpose() - Eigen::Vector3d(0, -1, 0)).norm() < kTight);
    REQUIRE((o.rotation.row(1).transpose() - Eigen::Vector3d(1, 0, 0)).norm() < kTight);
    REQUIRE((o.rotation.row(2).transpose() - Eigen::Vector3d(0, 0, 1)).norm() < kTight);
  }
  SECTION("up is made orthogonal to the view and vectors need not be unit") {
    const Eigen::Vector3d up(0.3, 2.0, -0.7), view(1.0, -0.5, -4.0);
    const Orientation o = Orientation::from_up_view(up, view);
    require_rotation(o.rotation);
    const Eigen::Vector3d depth = -view.normalized();
    const Eigen::Vector3d up_across = (up - up.dot(view.normalized()) * view.normalized()).normalized();
    REQUIRE((o.rotation.row(2).transpose() - depth).norm() < kTight);
    REQUIRE((o.rotation.row(1).transpose() - up_across).norm() < kTight);
    // Toward the viewer is +depth, so a point moved against the view direction comes closer.
    REQUIRE(o.rotation.row(2).dot(-view) > 0);
  }
  SECTION("tiny and huge finite vectors keep their directions") {
    const Orientation o = Orientation::from_up_view({0, 1e-300, 0}, {0, 0, -1e300});
    REQUIRE((o.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < kTight);
  }
  SECTION("screen coordinates are the rotated positions") {
    const Mesh mesh = make_genus_surface(2, 1000);
    const Orientation o = Orientation::from_up_view({1, 1, 0}, {0, 1, -1});
    const ScreenCoordinates s = screen_coordinates(mesh, o);
    for (Index v = 0; v < mesh.num_vertices(); ++v) {
      const Eigen::Vector3d q = o.rotation * mesh.position(v);
      CHECK(s.x[v] == Approx(q.x()).margin(kTight));
      CHECK(s.y[v] == Approx(q.y()).margin(kTight));
      CHECK(s.depth[v] == Approx(q.z()).margin(kTight));
    }
  }
}

TEST_CASE("from_up_view refuses degenerate directions", "[orientation]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  REQUIRE_THROWS_AS(Orientation::from_up_view({0, 0, 0}, {0, 0, -1}), InvalidInput);
  REQUIRE_THROWS_WITH(Orientation::from_up_view({0, 1, 0}, {0, 0, 0}),
                      Catch::Contains("view direction is the zero vector"));
  REQUIRE_THROWS_WITH(Orientation::from_up_view({0, nan, 0}, {0, 0, -1}), Catch::Contains("not finite"));
  REQUIRE_THROWS_AS(Orientation::from_up_view({0, 1, 0}, {inf, 0, -1}), InvalidInput);
  REQUIRE_THROWS_WITH(Orientation::from_up_view({0, 0, 2}, {0, 0, -1}), Catch::Contains("parallel"));
  REQUIRE_THROWS_WITH(Orientation::from_up_view({1, 1, 1}, {1, 1, 1}), Catch::Contains("parallel"));
  REQUIRE_THROWS_AS(Orientation::from_up_view({1e-9, 0, 1}, {0, 0, -1}), InvalidInput);
  REQUIRE_NOTHROW(Orientation::from_up_view({1e-3, 0, 1}, {0, 0, -1}));
}

TEST_CASE("from_rotation accepts rotations only", "[orientation]") {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  REQUIRE(Orientation::from_rotation(r).rotation == r);
  // Within the stated tolerance of 1e-6.
  REQUIRE_NOTHROW(Orientation::from_rotation(r * (1 + 1e-8)));

  Eigen::Matrix3d reflection = r;
  reflection.row(0) *= -1;
  REQUIRE_THROWS_WITH(Orientation::from_rotation(reflection), Catch::Contains("determinant"));
  REQUIRE_THROWS_WITH(Orientation::from_rotation(2 * r), Catch::Contains("not orthonormal"));
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 1) = 1e-3;
  REQUIRE_THROWS_AS(Orientation::from_rotation(shear), InvalidInput);
  Eigen::Matrix3d broken = r;
  broken(1, 1) = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_WITH(Orientation::from_rotation(broken), Catch::Contains("non-finite"));
}
