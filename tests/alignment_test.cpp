// Automatic alignment with ground truth: DST is SRC rotated, scaled and moved (and re-triangulated),
// so the similarity taking DST back onto SRC is known. Tolerances: rotation within 1 degree, scale
// within 0.5%, residual within 0.5% of SRC's diagonal (re-triangulated copies of another resolution
// within 1%).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <Eigen/Geometry>

#include "alignment.h"
#include "closed_surface.h"
#include "geometry.h"
#include "mesh_io.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

constexpr double kAngleTolerance = 1.0;  // degrees
constexpr double kScaleTolerance = 0.005;

struct Moved {
  Mesh mesh;
  Eigen::Matrix3d rotation;  // x_moved = scale * rotation * x + translation
  double scale;
  Eigen::Vector3d translation;
};

Moved moved_copy(const Mesh& mesh, const Eigen::Matrix3d& rotation, double scale, const Eigen::Vector3d& t) {
  Moved m{mesh, rotation, scale, t};
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    m.mesh.set_position(v, scale * (rotation * mesh.position(v)) + t);
  return m;
}

/// The same surface with other triangles: a third of the faces split at a random inner point and a
/// quarter of the edges then split at a random fraction (fixed seed).
Mesh retriangulated(Mesh mesh, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(0.15, 0.85);
  mesh.build_corner_table();
  const Index faces = mesh.num_faces();
  for (Index f = 0; f < faces; f += 3) {
    const double a = unit(random), b = unit(random) * (1 - a);
    mesh.split_face(f, a, b, 1 - a - b);
  }
  const Index corners = mesh.num_corners();
  for (Index c = 0; c < corners; c += 4)
    if (c < mesh.num_corners()) mesh.split_edge(c, unit(random));
  return mesh;
}

/// Rotations of the ground truth: quarter and half turns about the axes, then random ones.
std::vector<Eigen::Matrix3d> test_rotations(int random_count) {
  using Eigen::AngleAxisd;
  const double pi = std::numbers::pi;
  std::vector<Eigen::Matrix3d> r = {
      AngleAxisd(pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      AngleAxisd(pi, Eigen::Vector3d::UnitY()).toRotationMatrix(),
      AngleAxisd(-pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
  };
  std::mt19937 random(21);
  std::normal_distribution<double> normal;
  for (int k = 0; k < random_count; ++k) {
    Eigen::Quaterniond q(normal(random), normal(random), normal(random), normal(random));
    r.push_back(q.normalized().toRotationMatrix());
  }
  return r;
}

double angle_degrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / std::numbers::pi;
}

/// DST = moved SRC: the alignment must undo the move.
void require_recovered(const Mesh& source, const Moved& target, double residual_limit) {
  const Alignment a = align_surfaces(source, target.mesh);
  INFO("candidate " << a.candidate << ", residual " << a.residual << ", " << a.seconds << " s");
  // Truth: x = (R^T (y - t)) / s.
  const Eigen::Matrix3d rotation = target.rotation.transpose();
  CHECK(angle_degrees(a.rotation, rotation) < kAngleTolerance);
  CHECK(std::abs(a.scale * target.scale - 1) < kScaleTolerance);
  CHECK(a.residual < residual_limit);
  CHECK(a.rotation.determinant() == Approx(1).margin(1e-12));
  // The translation, as where DST's centroid-free point lands: the image of the moved origin.
  const Eigen::Vector3d origin = a.apply(target.translation);
  CHECK(origin.norm() < 0.01 * bounding_box_diagonal(source));
}

/// A generated surface bent out of its symmetries (a symmetric shape has several right answers).
Mesh asymmetric_surface(int genus, Index faces) {
  Mesh mesh = make_genus_surface(genus, faces);
  const double d = bounding_box_diagonal(mesh);
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = mesh.position(v) / d;
    mesh.set_position(v, d * Eigen::Vector3d(p.x() + 0.3 * p.y() * p.y(), 1.4 * p.y() + 0.2 * p.x() * p.z(),
                                             0.6 * p.z() + 0.4 * p.x() * p.x() + 0.1 * p.y()));
  }
  return mesh;
}

Mesh shared(const std::string& name) {
  return prepare_closed_surface(io::read_mesh(shared_meshes() / name).mesh);
}

}  // namespace

TEST_CASE("alignment recovers a similarity of a generated surface", "[alignment]") {
  const Mesh source = asymmetric_surface(2, 3000);
  for (const Eigen::Matrix3d& r : test_rotations(3)) {
    const Moved target = moved_copy(source, r, 1.7, {3, -2, 0.5});
    require_recovered(source, target, 0.005);
  }
  SECTION("and of a re-triangulated copy") {
    const Moved target = moved_copy(retriangulated(source, 5), test_rotations(1).back(), 0.6, {-1, 4, 2});
    require_recovered(source, target, 0.005);
  }
}

TEST_CASE("alignment recovers a similarity of shared meshes", "[alignment][suite]") {
  if (shared_meshes().empty()) {
    WARN("../shared/meshes is absent: skipped");
    return;
  }
  for (const char* name : {"spot.obj", "kitten-750v.obj", "bunny-3k.off", "fertility.off"}) {
    INFO(name);
    const Mesh source = shared(name);
    for (const Eigen::Matrix3d& r : test_rotations(2)) {
      const Moved target = moved_copy(source, r, 0.8, {0.3, 1.5, -2});
      require_recovered(source, target, 0.005);
    }
    const Moved target = moved_copy(retriangulated(source, 9), test_rotations(4).back(), 2.5, {1, 1, 1});
    require_recovered(source, target, 0.005);
  }
}

TEST_CASE("alignment finds the other resolution of spot", "[alignment][suite]") {
  if (shared_meshes().empty()) {
    WARN("../shared/meshes is absent: skipped");
    return;
  }
  const Mesh source = shared("spot.obj");
  const Mesh coarse = shared("spot-829v.obj");
  // The files nearly share a frame (the coarse one is a decimation, not exactly the same scale):
  // the alignment of the file as it is, then of moved copies, which must compose with the move.
  const Alignment reference = align_surfaces(source, coarse);
  INFO("reference: scale " << reference.scale << ", residual " << reference.residual);
  CHECK(angle_degrees(reference.rotation, Eigen::Matrix3d::Identity()) < kAngleTolerance);
  CHECK(std::abs(reference.scale - 1) < 0.05);
  CHECK(reference.residual < 0.01);
  for (const Eigen::Matrix3d& r : test_rotations(2)) {
    const Moved target = moved_copy(coarse, r, 1.3, {-0.5, 0.2, 0.7});
    const Alignment a = align_surfaces(source, target.mesh);
    CHECK(angle_degrees(a.rotation, reference.rotation * r.transpose()) < kAngleTolerance);
    CHECK(std::abs(a.scale * target.scale / reference.scale - 1) < kScaleTolerance);
    CHECK(a.residual < 0.01);
  }
}

TEST_CASE("alignment is the same on 1 and 2 threads", "[alignment][determinism]") {
  const Mesh source = asymmetric_surface(1, 4000);
  const Moved target = moved_copy(asymmetric_surface(1, 2500), test_rotations(1).back(), 1.2, {1, 2, 3});
  auto run = [&](int threads) {
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
    return align_surfaces(source, target.mesh);
  };
  const Alignment one = run(1), two = run(2);
  CHECK(one.rotation == two.rotation);
  CHECK(one.scale == two.scale);
  CHECK(one.translation == two.translation);
  CHECK(one.residual == two.residual);
  CHECK(one.candidate == two.candidate);
}

TEST_CASE("the aligned orientation sees DST as SRC is seen", "[alignment][orientation]") {
  const Mesh source = asymmetric_surface(1, 2000);
  const Eigen::Matrix3d r = test_rotations(2).back();
  const Moved target = moved_copy(source, r, 1, Eigen::Vector3d::Zero());
  const Alignment a = align_surfaces(source, target.mesh);
  const Orientation view = Orientation::from_up_view({0, 0, 1}, {1, 0, 0});
  const Orientation seen = a.target_orientation(view);
  // Vertex v of SRC and its moved copy get the same screen coordinates (up to the alignment's error).
  const ScreenCoordinates s = screen_coordinates(source, view), t = screen_coordinates(target.mesh, seen);
  double worst = 0;
  for (Index v = 0; v < source.num_vertices(); ++v)
    worst = std::max({worst, std::abs(s.x[v] - t.x[v]), std::abs(s.y[v] - t.y[v])});
  CHECK(worst < 0.01 * bounding_box_diagonal(source));

  Mesh moved = target.mesh;
  apply_alignment(a, moved);
  double far = 0;
  for (Index v = 0; v < source.num_vertices(); ++v)
    far = std::max(far, (moved.position(v) - source.position(v)).norm());
  CHECK(far < 0.01 * bounding_box_diagonal(source));
}

TEST_CASE("alignment time on real meshes", "[.][alignment_speed]") {
  if (shared_meshes().empty()) return;
  const std::vector<std::pair<const char*, const char*>> pairs = {{"bunny-30k.obj", ""},
                                                                  {"armadillo-14k.obj", ""},
                                                                  {"spot.obj", "cow.off"},
                                                                  {"fertility.off", "armadillo-14k.obj"},
                                                                  {"kitten-750v.obj", "bunny-3k.off"}};
  for (const auto& [a, b] : pairs) {
    const Mesh source = shared(a);
    const Mesh target = *b ? shared(b) : moved_copy(source, test_rotations(1).back(), 1.1, {1, 0, 0}).mesh;
    for (const int threads : {1, 2}) {
      tbb::global_control control(tbb::global_control::max_allowed_parallelism, threads);
      const Alignment r = align_surfaces(source, target);
      std::printf("%s -> %s, %d threads: %.1f ms, candidate %d, %d rounds, residual %.3g%% (coarse %.3g%%)\n",
                  a, *b ? b : "moved copy", threads, 1e3 * r.seconds, r.candidate, r.iterations,
                  100 * r.residual, 100 * r.coarse_residual);
    }
  }
}
