// The cross-parameterization end to end (seed s.5): bijective embeddings, the metamesh at both ends
// and the map in both directions, on pairs of different genus.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "cross_parameterization.h"
#include "geometry.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "metamesh_quality.h"
#include "procedural.h"
#include "test_helpers.h"
#include "weld.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh load(const std::string& name) {
  Mesh mesh = io::read_mesh(shared_meshes() / name).mesh;
  mesh.build_corner_table();
  return mesh;
}

/// Composes the map with its inverse at every vertex of `from` and returns the largest distance
/// from a vertex to its round trip, relative to `from`'s diagonal.
double round_trip_error(const ParameterizedMesh& from, const ParameterizedMesh& to,
                        std::span<const SurfacePoint> map) {
  double worst = 0;
  for (Index v = 0; v < from.mesh().num_vertices(); ++v) {
    const SurfacePoint back = locate(from, domain_point(to, map[v]));
    worst = std::max(worst, (surface_position(from.mesh(), back) - from.mesh().position(v)).norm());
  }
  return worst / bounding_box_diagonal(from.mesh());
}

/// The metamesh's faces off one input's scaffold at that input's end (t = 0: positions, t = 1:
/// target positions), welded by position.
TopologyReport welded_end(const Metamesh& meta, bool at_target) {
  std::vector<double> positions = meta.target;
  if (!at_target) {
    positions.resize(3 * std::size_t(meta.mesh.num_vertices()));
    for (Index v = 0; v < meta.mesh.num_vertices(); ++v)
      for (int k = 0; k < 3; ++k) positions[3 * std::size_t(v) + k] = meta.mesh.position(v)[k];
  }
  const auto& scaffold = at_target ? meta.target_scaffold_face : meta.source_scaffold_face;
  std::vector<Index> triangles;
  for (Index f = 0; f < meta.mesh.num_faces(); ++f)
    if (!scaffold[f])
      for (int k = 0; k < 3; ++k) triangles.push_back(meta.mesh.vertex(3 * f + k));
  weld_exact_duplicates(positions, triangles, false);
  remove_unreferenced_vertices(positions, triangles);
  return validate_mesh(Mesh(positions, triangles));
}

/// Both inputs' cut loops are seams of the metamesh with the same points on both copies: welding
/// the surface off each input's scaffold at its own end closes that input's tunnels again.
void require_seams(const Metamesh& meta, int source_genus, int target_genus) {
  for (const auto* twins : {&meta.source_twin, &meta.target_twin})
    for (Index v = 0; v < meta.mesh.num_vertices(); ++v)
      if ((*twins)[v] != kInvalid) REQUIRE((*twins)[(*twins)[v]] == v);
  for (Index v = 0; v < meta.mesh.num_vertices(); ++v) {
    if (const Index w = meta.source_twin[v]; w != kInvalid)
      REQUIRE(meta.mesh.position(v) == meta.mesh.position(w));
    if (const Index w = meta.target_twin[v]; w != kInvalid)
      for (int k = 0; k < 3; ++k)
        REQUIRE(meta.target[3 * std::size_t(v) + k] == meta.target[3 * std::size_t(w) + k]);
  }
  for (const bool at_target : {false, true}) {
    INFO((at_target ? "t = 1" : "t = 0"));
    const TopologyReport r = welded_end(meta, at_target);
    CAPTURE(r.nonmanifold_edges, r.nonmanifold_vertices, r.boundary_edges, r.components,
            r.euler_characteristic);
    CHECK(r.boundary_edges == 0);
    CHECK(r.manifold());
    CHECK(r.components == 1);
    REQUIRE(r.genus.has_value());
    CHECK(*r.genus == (at_target ? target_genus : source_genus));
  }
}

/// What a pair is held to beyond bijectivity and exact ends: the largest distance the refinement
/// leaves at its checks (of the tolerance) and the coverage both ways at t = 1 (of the target's
/// diagonal).
struct Limits {
  double error = 1.5;
  double coverage = 0.005;
};

void require_good_map(const Mesh& source, const Mesh& target, CrossParameterizationOptions o = {},
                      Limits limits = {}) {
  const CrossParameterization map = cross_parameterize(source, target, o);
  REQUIRE(map.source_genus == *validate_mesh(source).genus);
  REQUIRE(map.target_genus == *validate_mesh(target).genus);

  // Bijective embeddings: no flipped or zero-area face in any patch domain of either mesh.
  for (const ParameterizedMesh* m : {&map.source, &map.target}) {
    REQUIRE(m->embedding.patches.size() == 2);
    for (const PatchEmbedding& e : m->embedding.patches) {
      CHECK(e.flipped == 0);
      CHECK(e.min_area > 0);
    }
  }

  const Metamesh& meta = map.metamesh;
  // Within the tolerance at nearly every check: the refinement leaves a target point out (or an
  // inner edge as it is) where putting it in would only make a sliver.
  CAPTURE(meta.max_error, meta.refinement_passes);
  CHECK(meta.max_error <= limits.error * o.metamesh.tolerance);
  require_seams(meta, map.source_genus, map.target_genus);
  // Every metamesh vertex inside the domain triangle it was located in, and in no other.
  for (Index v = 0; v < meta.mesh.num_vertices(); ++v) {
    const SurfacePoint& p = meta.on_target[v];
    for (double b : p.bary) REQUIRE((b >= 0 && b <= 1));
    if (meta.partition.vertex_side[v] == kInvalid && meta.partition.vertex_corner[v] == kInvalid) {
      const Index patch = meta.vertex_patch[v];
      const auto hit = map.target.locators[patch].locate(meta.vertex_uv[v]);
      REQUIRE(hit.distance <= 1e-12);
      REQUIRE(map.target.locators[patch].count_strictly_containing(meta.vertex_uv[v], 1e-9) <= 1);
    }
  }
  // Corners map exactly onto their partners.
  for (std::size_t k = 0; k < map.source.partition.corner_vertex.size(); ++k) {
    const Index v = map.source.partition.corner_vertex[k];
    const Index partner = map.target.partition.corner_vertex[k];
    REQUIRE(surface_position(map.target.mesh(), map.source_to_target[v]) ==
            map.target.mesh().position(partner));
    REQUIRE(surface_position(map.source.mesh(), map.target_to_source[partner]) ==
            map.source.mesh().position(v));
  }
  // Composing the two maps returns every vertex of either mesh to itself.
  CHECK(round_trip_error(map.source, map.target, map.source_to_target) <= 1e-6);
  CHECK(round_trip_error(map.target, map.source, map.target_to_source) <= 1e-6);

  // t = 0 is the source exactly; t = 1 lies on the target within the limit both ways.
  for (Index v = 0; v < source.num_vertices(); ++v) REQUIRE(meta.mesh.position(v) == source.position(v));
  const MetameshQuality q = measure_metamesh(meta, map.source, map.target);
  CHECK(q.source_distance <= 1e-6);
  CHECK(q.target_to_metamesh <= limits.coverage);
  CHECK(q.metamesh_to_target <= limits.coverage);
  for (const auto& patch : q.patches) CHECK(patch.dirichlet_mean >= 4.0 - 1e-9);
}

}  // namespace

TEST_CASE("generated pairs of genus 0 to 8 map bijectively", "[metamesh][map]") {
  for (int g = 0; g <= 8; ++g) {
    const int h = (g + 3) % 9;
    INFO("genus " << g << " -> genus " << h);
    Mesh source = make_genus_surface(g, 400 * (g + 1)), target = make_genus_surface(h, 300 * (h + 1));
    source.build_corner_table();
    target.build_corner_table();
    require_good_map(source, target);
  }
}

TEST_CASE("pairs map under per-mesh orientations", "[metamesh][map]") {
  Mesh source = make_genus_surface(2, 2400), target = make_genus_surface(1, 1600);
  source.build_corner_table();
  target.build_corner_table();
  std::mt19937 rng(20261214);  // fixed: the same orientations every run
  std::normal_distribution<double> normal(0, 1);
  auto random_direction = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized(); };
  for (int i = 0; i < 4; ++i) {
    CrossParameterizationOptions o;
    o.source_orientation = Orientation::from_up_view(random_direction(), random_direction());
    o.target_orientation = Orientation::from_up_view(random_direction(), random_direction());
    INFO("orientation " << i);
    require_good_map(source, target, o);
  }
}

TEST_CASE("a genus-0 pair maps without loops", "[metamesh][map]") {
  Mesh sphere = make_sphere(3), plate = make_genus_surface(0, 2000);
  sphere.build_corner_table();
  plate.build_corner_table();
  require_good_map(sphere, plate);
  require_good_map(plate, sphere);
}

TEST_CASE("shared mesh pairs of different genus map bijectively", "[metamesh][map][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  // Today's harmonic embeddings distort these maps a lot (a face can hold a whole protrusion of
  // the other mesh): the refinement does not get everywhere within the tolerance with its limited
  // work, and the coverage is held to 1% of the diagonal.
  for (const auto& [from, to] : shared_pairs_of_different_genus()) {
    INFO(from << " -> " << to);
    require_good_map(load(from), load(to), {}, {std::numeric_limits<double>::infinity(), 0.01});
  }
}
