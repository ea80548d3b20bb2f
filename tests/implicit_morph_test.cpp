// Variational implicit functions of the tunnels (seed s.3, s.5): solved per patch from the
// constraints of both meshes, they reproduce every constraint and are negative at every scaffold
// centre in its mesh's time plane and positive at the patch corners.
#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>

#include "cross_parameterization.h"
#include "implicit_morph.h"
#include "procedural.h"

using namespace genusmap;

namespace {

CrossParameterization map_of(int source_genus, int target_genus) {
  Mesh source = make_genus_surface(source_genus, 400 * (source_genus + 1));
  Mesh target = make_genus_surface(target_genus, 400 * (target_genus + 1));
  source.build_corner_table();
  target.build_corner_table();
  CrossParameterizationOptions options;
  options.metamesh.max_passes = 0;
  return cross_parameterize(source, target, options);
}

}  // namespace

TEST_CASE("patch implicit functions interpolate their constraints and clip the scaffold disks",
          "[implicit_morph]") {
  for (auto [g, h] : {std::pair{2, 1}, std::pair{3, 0}, std::pair{0, 2}, std::pair{5, 3}}) {
    INFO("genus " << g << " -> " << h);
    const CrossParameterization map = map_of(g, h);
    const std::vector<PatchImplicit> implicits = solve_patch_implicits(map.source, map.target);
    // One function per patch holding a scaffold disk of either mesh.
    std::vector<char> has_loop(map.source.partition.patches.size(), 0);
    for (const ParameterizedMesh* m : {&map.source, &map.target})
      for (const auto& disk : m->reduction.patches) has_loop[m->partition.face_patch[disk.first_face]] = 1;
    std::size_t expected = 0;
    for (char c : has_loop) expected += c;
    REQUIRE(implicits.size() == expected);

    for (const PatchImplicit& f : implicits) {
      REQUIRE(f.time_scale > 0);
      for (const auto& c : f.constraints)
        CHECK(std::abs(f({c.point.x(), c.point.y()}, c.point.z() / f.time_scale) - c.value) < 1e-8);
      const auto& corners = map.source.partition.patches[f.patch].corners;
      for (std::size_t k = 0; k < corners.size(); ++k)
        for (double s : {0.0, 1.0}) CHECK(f(patch_boundary_point(corners.size(), k, 0), s) > 0);
    }
    // Each mesh's scaffold centres are inside the clipped region in its own time plane.
    auto value_at = [&](const ParameterizedMesh& m, Index vertex, double s) {
      const Index patch = m.embedding.vertex_patch[vertex];
      const std::vector<Index> patches{patch};
      const std::vector<Eigen::Vector2d> uv{m.embedding.vertex_uv[vertex]};
      return evaluate_implicits(implicits, m.partition.patches.size(), patches, uv, s)[0];
    };
    for (const auto& disk : map.source.reduction.patches) CHECK(value_at(map.source, disk.centre, 0.0) < 0);
    for (const auto& disk : map.target.reduction.patches) CHECK(value_at(map.target, disk.centre, 1.0) < 0);
    // Not only the centres: every interior vertex of every scaffold disk is clipped in its plane.
    for (int side = 0; side < 2; ++side) {
      const ParameterizedMesh& m = side ? map.target : map.source;
      const auto psi = evaluate_implicits(implicits, m.partition.patches.size(), m.embedding.vertex_patch,
                                          m.embedding.vertex_uv, side);
      for (Index v = 0; v < m.mesh().num_vertices(); ++v)
        if (m.reduction.scaffold_vertex[v]) REQUIRE(psi[v] < 0);
    }
  }
}

TEST_CASE("a patch without loops has no implicit function and is never clipped", "[implicit_morph]") {
  const CrossParameterization map = map_of(0, 0);
  const std::vector<PatchImplicit> implicits = solve_patch_implicits(map.source, map.target);
  CHECK(implicits.empty());
  const std::vector<Index> patches{0, 1};
  const std::vector<Eigen::Vector2d> uv{{0, 0}, {0.5, 0.1}};
  for (double psi : evaluate_implicits(implicits, 2, patches, uv, 0.5)) CHECK(psi == 1.0);
}

TEST_CASE("an implicit function solved again after added constraints matches a whole solve",
          "[implicit_morph]") {
  // The fit adds constraints in rounds; each later solve reuses the first factorisation (the
  // added constraints' Schur complement). It must interpolate every constraint as a whole solve
  // does, give the same bits when repeated, and fall back to a whole solve past a third.
  const CrossParameterization map = map_of(5, 3);
  const std::vector<PatchImplicit> seeded = seed_patch_implicits(map.source, map.target);
  REQUIRE(!seeded.empty());
  const PatchImplicit& seed = *std::max_element(
      seeded.begin(), seeded.end(),
      [](const auto& a, const auto& b) { return a.constraints.size() < b.constraints.size(); });
  INFO(seed.constraints.size() << " seed constraints");
  auto grow = [&](PatchImplicit& f, int rounds, std::size_t per_round) {
    solve_implicit(f);
    for (int r = 0; r < rounds; ++r) {
      for (std::size_t j = 0; j < per_round; ++j) {
        const double a = 0.37 * double(r * per_round + j) + 0.1;
        f.add({0.6 * std::cos(a), 0.6 * std::sin(a)}, (j % 2) * f.time_scale, j % 3 == 0 ? -0.5 : 0.5);
      }
      solve_implicit(f);
    }
  };
  PatchImplicit incremental = seed;
  grow(incremental, 4, 6);
  PatchImplicit whole = incremental;  // a copy holds no factorisation: solved whole
  solve_implicit(whole);
  double largest_error = 0, largest_difference = 0;
  for (const ImplicitConstraint& c : incremental.constraints) {
    const Eigen::Vector2d uv = c.point.head<2>();
    const double s = c.point.z() / incremental.time_scale;
    largest_error = std::max(largest_error, std::abs(incremental(uv, s) - c.value));
    largest_difference = std::max(largest_difference, std::abs(incremental(uv, s) - whole(uv, s)));
  }
  CHECK(largest_error <= 1e-7);
  CHECK(largest_difference <= 1e-7);
  // Between the constraints too: the two solutions are one function.
  for (double a = 0; a < 6.28; a += 0.1) {
    const Eigen::Vector2d uv(0.45 * std::cos(a), 0.45 * std::sin(a));
    CHECK(std::abs(incremental(uv, 0.5) - whole(uv, 0.5)) <= 1e-6);
  }
  PatchImplicit again = seed;
  grow(again, 4, 6);
  CHECK(again.weights == incremental.weights);
  CHECK(again.affine == incremental.affine);
  // Added constraints beyond a third of the system: still every constraint interpolated.
  PatchImplicit many = seed;
  grow(many, 3, seed.constraints.size() / 4 + 1);
  for (const ImplicitConstraint& c : many.constraints)
    CHECK(std::abs(many(c.point.head<2>(), c.point.z() / many.time_scale) - c.value) <= 1e-7);
}
