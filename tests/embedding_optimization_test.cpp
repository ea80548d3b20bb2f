// Distortion optimisation of the patch embeddings and of the composite map: the solver's pieces
// (symmetric Dirichlet energy, flip-free step, SLIM steps) on hand-made planar problems, then the
// stages on real meshes' patches: every face positive, the boundary untouched bit for bit, the
// energy lowered by stated factors, the same bits on one thread and on two.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "cross_parameterization.h"
#include "embedding_optimization.h"
#include "fixtures.h"
#include "mesh_io.h"
#include "procedural.h"
#include "symmetric_dirichlet.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

bool same_bits(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::bit_cast<std::uint64_t>(a.x()) == std::bit_cast<std::uint64_t>(b.x()) &&
         std::bit_cast<std::uint64_t>(a.y()) == std::bit_cast<std::uint64_t>(b.y());
}

double signed_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return 0.5 * (u.x() * v.y() - u.y() * v.x());
}

std::size_t non_positive(std::span<const Index> triangles, std::span<const Eigen::Vector2d> x) {
  std::size_t count = 0;
  for (std::size_t f = 0; 3 * f < triangles.size(); ++f)
    count += !(signed_area(x[triangles[3 * f]], x[triangles[3 * f + 1]], x[triangles[3 * f + 2]]) > 0);
  return count;
}

/// A planar n x n grid of unit squares, each split in two, counter-clockwise; vertices numbered
/// interior first ((n - 1)^2 of them), then the boundary.
struct PlanarGrid {
  std::vector<Eigen::Vector2d> point;
  std::vector<Index> triangles;
  Index free_vertices = 0;
};
PlanarGrid planar_grid(Index n) {
  PlanarGrid g;
  std::vector<Index> id((n + 1) * (n + 1));
  const auto at = [&](Index i, Index j) { return i * (n + 1) + j; };
  for (const bool interior : {true, false})
    for (Index i = 0; i <= n; ++i)
      for (Index j = 0; j <= n; ++j)
        if ((i > 0 && i < n && j > 0 && j < n) == interior) {
          id[at(i, j)] = Index(g.point.size());
          g.point.emplace_back(double(i), double(j));
        }
  g.free_vertices = (n - 1) * (n - 1);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j)
      g.triangles.insert(g.triangles.end(), {id[at(i, j)], id[at(i + 1, j)], id[at(i + 1, j + 1)],
                                             id[at(i, j)], id[at(i + 1, j + 1)], id[at(i, j + 1)]});
  return g;
}

/// The reference inverses and unit weights of a triangulation's own triangles (so the identity map
/// is the minimiser, energy 4 per face).
struct OwnTerms {
  std::vector<Eigen::Matrix2d> right;
  std::vector<double> weight;
  numeric::DistortionTerms terms() const { return {right, weight, {}, {}}; }
};
OwnTerms own_terms(const PlanarGrid& g) {
  OwnTerms t;
  for (std::size_t f = 0; 3 * f < g.triangles.size(); ++f) {
    Eigen::Matrix2d e;
    e.col(0) = g.point[g.triangles[3 * f + 1]] - g.point[g.triangles[3 * f]];
    e.col(1) = g.point[g.triangles[3 * f + 2]] - g.point[g.triangles[3 * f]];
    t.right.push_back(e.inverse());
    t.weight.push_back(0.5 * e.determinant());
  }
  return t;
}

Mesh load(const std::string& name) {
  Mesh mesh = io::read_mesh(shared_meshes() / name).mesh;
  mesh.build_corner_table();
  return mesh;
}

bool is_boundary(const BasePartition& partition, Index v) {
  return partition.vertex_corner[v] != kInvalid || partition.vertex_side[v] != kInvalid;
}

/// Every face positive, every corner of a boundary vertex where the Tutte embedding of the same
/// partition put it (bit for bit), every interior point inside the unit disk and at its vertex's
/// vertex_uv.
void require_bijective_with_tutte_boundary(const ParameterizedMesh& m) {
  const MeshEmbedding tutte = embed_patches(m.mesh(), m.partition);
  for (std::size_t p = 0; p < m.partition.patches.size(); ++p) {
    INFO("patch " << p);
    const PatchEmbedding& e = m.embedding.patches[p];
    CHECK(e.flipped == 0);
    CHECK(e.min_area > 0);
    const std::vector<Index>& faces = m.partition.patches[p].faces;
    REQUIRE(e.corner_uv.size() == 3 * faces.size());
    std::size_t positive = 0, boundary_same = 0, boundary = 0, interior_ok = 0, interior = 0;
    for (std::size_t t = 0; t < faces.size(); ++t) {
      positive += signed_area(e.corner_uv[3 * t], e.corner_uv[3 * t + 1], e.corner_uv[3 * t + 2]) > 0;
      for (Index k = 0; k < 3; ++k) {
        const Index v = m.mesh().vertex(3 * faces[t] + k);
        const Eigen::Vector2d& uv = e.corner_uv[3 * t + k];
        if (is_boundary(m.partition, v)) {
          ++boundary;
          boundary_same += same_bits(uv, tutte.patches[p].corner_uv[3 * t + k]);
        } else {
          ++interior;
          interior_ok += uv.norm() < 1 && same_bits(uv, m.embedding.vertex_uv[v]);
        }
      }
    }
    CHECK(positive == faces.size());
    CHECK(boundary_same == boundary);
    CHECK(interior_ok == interior);
  }
}

}  // namespace

TEST_CASE("symmetric Dirichlet energy of a 2 x 2 Jacobian", "[embedding_optimization]") {
  const double angle = 0.7;
  Eigen::Matrix2d rotation;
  rotation << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  CHECK(numeric::symmetric_dirichlet(rotation) == Approx(4).epsilon(1e-14));
  // Singular values 2 and 1/2: 4 + 1/4 + 1/4 + 4.
  CHECK(numeric::symmetric_dirichlet(rotation * Eigen::Vector2d(2, 0.5).asDiagonal()) ==
        Approx(8.5).epsilon(1e-14));
  CHECK(numeric::symmetric_dirichlet(Eigen::Vector2d(1, -1).asDiagonal()) == kInfinity);  // a reflection
  Eigen::Matrix2d singular;
  singular << 1, 2, 2, 4;
  CHECK(numeric::symmetric_dirichlet(singular) == kInfinity);
}

TEST_CASE("max_flip_free_step is the first time a triangle's area reaches zero", "[embedding_optimization]") {
  const std::vector<Index> triangle = {0, 1, 2};
  const std::vector<Eigen::Vector2d> x = {{0, 0}, {1, 0}, {0, 1}};
  SECTION("linear: the apex moves down to the base") {
    const std::vector<Eigen::Vector2d> d = {{0, 0}, {0, 0}, {0, -2}};  // area (1 - 2 t) / 2
    CHECK(numeric::max_flip_free_step(triangle, x, d) == Approx(0.5).epsilon(1e-15));
  }
  SECTION("quadratic: two corners move, the area (1 - t)(1 - t / 2) / 2 first vanishes at 1") {
    const std::vector<Eigen::Vector2d> d = {{0, 0}, {-1, 0}, {0, -0.5}};
    CHECK(numeric::max_flip_free_step(triangle, x, d) == Approx(1).epsilon(1e-15));
  }
  SECTION("no collapse: a translation, a growth, no motion") {
    CHECK(numeric::max_flip_free_step(triangle, x, std::vector<Eigen::Vector2d>(3, {0.3, -2})) == kInfinity);
    CHECK(numeric::max_flip_free_step(triangle, x, x) == kInfinity);  // area (1 + t)^2 / 2
    CHECK(numeric::max_flip_free_step(triangle, x, std::vector<Eigen::Vector2d>(3, {0, 0})) == kInfinity);
  }
  SECTION("random directions on a jittered grid: every face positive just below the bound, one not above") {
    PlanarGrid g = planar_grid(12);
    std::mt19937 random(17);
    std::uniform_real_distribution<double> jitter(-0.2, 0.2), unit(-1, 1);
    for (Index v = 0; v < g.free_vertices; ++v) g.point[v] += Eigen::Vector2d(jitter(random), jitter(random));
    REQUIRE(non_positive(g.triangles, g.point) == 0);
    int bounded = 0;
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<Eigen::Vector2d> d(g.point.size(), Eigen::Vector2d::Zero());
      for (Index v = 0; v < g.free_vertices; ++v) d[v] = Eigen::Vector2d(unit(random), unit(random));
      const double t = numeric::max_flip_free_step(g.triangles, g.point, d);
      REQUIRE(t > 0);
      const auto moved = [&](double s) {
        std::vector<Eigen::Vector2d> y = g.point;
        for (std::size_t v = 0; v < y.size(); ++v) y[v] += s * d[v];
        return y;
      };
      CHECK(non_positive(g.triangles, moved(0.999 * t)) == 0);
      if (std::isfinite(t)) {
        ++bounded;
        CHECK(non_positive(g.triangles, moved(1.001 * t)) > 0);
      }
    }
    CHECK(bounded == 50);  // unit moves on unit squares always collapse something
  }
}

TEST_CASE("SLIM steps take a deformed planar grid back to the identity, never flipping",
          "[embedding_optimization]") {
  for (const auto coupling : {numeric::SlimCoupling::kIsotropic, numeric::SlimCoupling::kAnisotropic}) {
    INFO((coupling == numeric::SlimCoupling::kIsotropic ? "isotropic" : "coupled"));
    const PlanarGrid grid = planar_grid(16);
    const OwnTerms terms = own_terms(grid);
    // A smooth fold-free swirl of the interior, the boundary kept.
    std::vector<Eigen::Vector2d> x = grid.point;
    for (Index v = 0; v < grid.free_vertices; ++v) {
      const Eigen::Vector2d c = x[v] - Eigen::Vector2d(8, 8);
      const double a = 0.6 * std::exp(-c.squaredNorm() / 20);
      x[v] = Eigen::Vector2d(8, 8) + Eigen::Vector2d(std::cos(a) * c.x() - std::sin(a) * c.y(),
                                                     std::sin(a) * c.x() + std::cos(a) * c.y());
    }
    REQUIRE(non_positive(grid.triangles, x) == 0);
    numeric::SymmetricDirichletSolver solver(grid.triangles, Index(x.size()), grid.free_vertices);
    const double total = 16 * 16;
    double energy = solver.energy(x, terms.terms());
    CHECK(energy / total > 4.05);
    for (int it = 0; it < 30; ++it) {
      const auto step = solver.iterate(x, terms.terms(), coupling);
      if (!step.moved) break;  // at the minimum no step lowers the energy any more
      CHECK(step.energy_after < energy);
      CHECK(step.step <= 1);
      CHECK(non_positive(grid.triangles, x) == 0);
      energy = step.energy_after;
    }
    CHECK(energy / total < 4 + 1e-8);
    double error = 0;
    for (std::size_t v = 0; v < x.size(); ++v) error = std::max(error, (x[v] - grid.point[v]).norm());
    CHECK(error < 1e-4);
    for (std::size_t v = grid.free_vertices; v < x.size(); ++v) CHECK(same_bits(x[v], grid.point[v]));
  }
}

TEST_CASE("a reused Hessian still descends", "[embedding_optimization]") {
  const PlanarGrid grid = planar_grid(10);
  const OwnTerms terms = own_terms(grid);
  std::vector<Eigen::Vector2d> x = grid.point;
  for (Index v = 0; v < grid.free_vertices; ++v) x[v].x() += 0.3 * std::sin(0.5 * x[v].y());
  REQUIRE(non_positive(grid.triangles, x) == 0);
  numeric::SymmetricDirichletSolver solver(grid.triangles, Index(x.size()), grid.free_vertices);
  using Hessian = numeric::SymmetricDirichletSolver::Hessian;
  double energy = solver.energy(x, terms.terms());
  for (const Hessian h : {Hessian::kReuse, Hessian::kReuse, Hessian::kNew, Hessian::kReuse}) {
    const auto step = solver.iterate(x, terms.terms(), numeric::SlimCoupling::kIsotropic, h);
    REQUIRE(step.moved);
    CHECK(step.energy_after < energy);
    energy = step.energy_after;
  }
}

TEST_CASE("real meshes' patches: lower energy, every face positive, the boundary bit-identical",
          "[embedding_optimization][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  struct Case {
    const char *source, *target;
    // Stated bounds on the area-weighted mean energy after the optimisation, per mesh (all
    // patches), and the least factor it comes down from the Tutte embedding's. Measured: spot
    // 48.2 -> 20.6 (its front patch is a strip between two sides, a third of its faces with all
    // corners on the boundary), cow 3.4e7 -> 30.0, kitten 10.5 -> 6.59, bunny-3k 1291 -> 6.42,
    // fertility 10.3 -> 5.52, armadillo 1.0e5 -> 129.
    double source_at_most, target_at_most, source_factor, target_factor;
  };
  for (const Case& c : {Case{"spot.obj", "cow.off", 25, 40, 2, 1e5},
                        Case{"kitten-750v.obj", "bunny-3k.off", 7.5, 7.5, 1.5, 100},
                        Case{"fertility.off", "armadillo-14k.obj", 6.5, 160, 1.6, 500}}) {
    INFO(c.source << " -> " << c.target);
    CrossParameterizationOptions options;
    options.optimize_composite = false;
    const CrossParameterization map = cross_parameterize(load(c.source), load(c.target), options);
    for (const ParameterizedMesh* m : {&map.source, &map.target}) {
      const bool source = m == &map.source;
      INFO((source ? "source" : "target"));
      require_bijective_with_tutte_boundary(*m);
      double area = 0, tutte = 0, optimized = 0;
      for (std::size_t p = 0; p < m->partition.patches.size(); ++p) {
        const PatchEmbedding& e = m->embedding.patches[p];
        CHECK(e.optimization_iterations > 0);
        CHECK(e.energy < e.tutte_energy);
        CHECK(e.energy >= 4);
        double patch_area = 0;
        for (const Index f : m->partition.patches[p].faces) {
          const Mesh& mesh = m->mesh();
          const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)),
                                b = mesh.position(mesh.vertex(3 * f + 1)),
                                d = mesh.position(mesh.vertex(3 * f + 2));
          patch_area += 0.5 * (b - a).cross(d - a).norm();
        }
        area += patch_area;
        tutte += patch_area * e.tutte_energy;
        optimized += patch_area * e.energy;
      }
      CAPTURE(tutte / area, optimized / area);
      CHECK(optimized / area <= (source ? c.source_at_most : c.target_at_most));
      CHECK(tutte / optimized >= (source ? c.source_factor : c.target_factor));
    }
  }
}

TEST_CASE("the composite optimisation lowers the composite energy and keeps the target bijective",
          "[embedding_optimization][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  // kitten -> bunny-3k: both patches' estimates (about 35 and 31) call for it.
  CrossParameterizationOptions options;
  options.optimize_composite = false;
  const Mesh kitten = load("kitten-750v.obj"), bunny = load("bunny-3k.off");
  CrossParameterization map = cross_parameterize(kitten, bunny, options);
  const MeshEmbedding before = map.target.embedding;
  const CompositeOptimization c = optimize_composite(map.source, map.target);
  REQUIRE(c.patches.size() == 2);
  for (std::size_t p = 0; p < 2; ++p) {
    INFO("patch " << p);
    CHECK(c.patches[p].estimate > 20);
    CHECK(c.patches[p].iterations > 0);
    // Measured: 22.2 -> 16.9 and 20.4 -> 15.9.
    CHECK(c.patches[p].energy_after < 0.85 * c.patches[p].energy_before);
    const PatchEmbedding& e = map.target.embedding.patches[p];
    CHECK(e.flipped == 0);
    CHECK(e.min_area > 0);
    std::size_t moved = 0;
    for (std::size_t i = 0; i < e.corner_uv.size(); ++i) {
      const Index v =
          map.target.mesh().vertex(3 * map.target.partition.patches[p].faces[i / 3] + Index(i % 3));
      if (is_boundary(map.target.partition, v))
        REQUIRE(same_bits(e.corner_uv[i], before.patches[p].corner_uv[i]));
      else
        moved += !same_bits(e.corner_uv[i], before.patches[p].corner_uv[i]);
    }
    CHECK(moved > 0);
  }
  require_bijective_with_tutte_boundary(map.target);
  // The locators answer on the new points.
  for (std::size_t p = 0; p < 2; ++p) {
    const PatchEmbedding& e = map.target.embedding.patches[p];
    const Eigen::Vector2d centroid = (e.corner_uv[0] + e.corner_uv[1] + e.corner_uv[2]) / 3;
    CHECK(map.target.locators[p].locate(centroid).triangle == 0);
  }

  // A pair whose embeddings already agree is left alone: the generated genus-3 -> genus-1 plates.
  CrossParameterizationOptions defaults;
  Mesh plate3 = make_genus_surface(3, 20000), plate1 = make_genus_surface(1, 20000);
  plate3.build_corner_table();
  plate1.build_corner_table();
  const CrossParameterization plates = cross_parameterize(plate3, plate1, defaults);
  for (const auto& patch : plates.composite.patches) {
    CHECK(patch.estimate < 8);
    CHECK(patch.iterations == 0);
  }
}

TEST_CASE("the optimised map has the same bits on one thread and on two", "[embedding_optimization][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const Mesh kitten = load("kitten-750v.obj"), bunny = load("bunny-3k.off");
  const CrossParameterization two = cross_parameterize(kitten, bunny);
  CrossParameterization one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = cross_parameterize(kitten, bunny);
  }
  for (const auto& [a, b] : {std::pair{&one.source, &two.source}, std::pair{&one.target, &two.target}}) {
    REQUIRE(a->embedding.patches.size() == b->embedding.patches.size());
    for (std::size_t p = 0; p < a->embedding.patches.size(); ++p) {
      const PatchEmbedding &x = a->embedding.patches[p], &y = b->embedding.patches[p];
      REQUIRE(x.corner_uv.size() == y.corner_uv.size());
      std::size_t same = 0;
      for (std::size_t i = 0; i < x.corner_uv.size(); ++i) same += same_bits(x.corner_uv[i], y.corner_uv[i]);
      CHECK(same == x.corner_uv.size());
      CHECK(std::bit_cast<std::uint64_t>(x.energy) == std::bit_cast<std::uint64_t>(y.energy));
    }
  }
  REQUIRE(one.composite.patches.size() == two.composite.patches.size());
  for (std::size_t p = 0; p < one.composite.patches.size(); ++p)
    CHECK(std::bit_cast<std::uint64_t>(one.composite.patches[p].energy_after) ==
          std::bit_cast<std::uint64_t>(two.composite.patches[p].energy_after));
  REQUIRE(one.metamesh.target == two.metamesh.target);
}
