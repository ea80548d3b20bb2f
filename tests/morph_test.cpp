// The morph (seed s.3, s.6): clipped keyframes whose ends are the two inputs. At s = 0 the frame,
// welded by position, is the source (its genus, within 1e-6 of its diagonal); at s = 1 it is the
// target (its genus, within 1% both ways); every frame in between is a surface without
// non-manifold edges.
#include <catch2/catch.hpp>

#include <string>

#include "geometry.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morph.h"
#include "procedural.h"
#include "spatial_index.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh load(const std::string& name) {
  Mesh mesh = io::read_mesh(shared_meshes() / name).mesh;
  mesh.build_corner_table();
  return mesh;
}

/// Sampled Hausdorff distance between a frame and a mesh, both ways, relative to the mesh's diagonal.
double distance_to(const FrameSurface& frame, const Mesh& mesh) {
  const Mesh surface(frame.positions, frame.triangles);
  const TriangleTree3 to_mesh(mesh), to_frame(surface);
  return std::max(max_distance(surface_samples(surface), to_mesh),
                  max_distance(surface_samples(mesh), to_frame)) /
         bounding_box_diagonal(mesh);
}

void require_good_morph(const Mesh& source, const Mesh& target, int frames = 6) {
  const CrossParameterization map = cross_parameterize(source, target);
  MorphOptions options;
  options.frames = frames;
  const Morph morph = build_morph(map, options);
  CHECK(morph.sign_mismatches == 0);
  REQUIRE(morph.times.size() == std::size_t(frames));
  for (std::size_t k = 0; k < morph.times.size(); ++k) {
    INFO("keyframe " << k << " s = " << morph.times[k]);
    const FrameSurface frame = frame_surface(morph, map.metamesh, k);
    const TopologyReport r = validate_mesh(Mesh(frame.positions, frame.triangles));
    CAPTURE(r.boundary_edges, r.nonmanifold_edges, r.nonmanifold_vertices, r.components);
    CHECK(r.nonmanifold_edges == 0);
    CHECK(r.faces > 0);
    if (k == 0 || k + 1 == morph.times.size()) {
      CHECK(r.boundary_edges == 0);
      CHECK(r.manifold());
      CHECK(r.components == 1);
      REQUIRE(r.genus.has_value());
      CHECK(*r.genus == (k == 0 ? map.source_genus : map.target_genus));
      if (k == 0)
        CHECK(distance_to(frame, source) <= 1e-6);
      else
        CHECK(distance_to(frame, target) <= 0.01);
    }
  }
}

}  // namespace

TEST_CASE("morph frames of generated pairs start at the source and end at the target", "[morph]") {
  for (auto [g, h] : {std::pair{3, 1}, std::pair{0, 2}, std::pair{2, 0}, std::pair{1, 1}, std::pair{0, 0}}) {
    INFO("genus " << g << " -> " << h);
    Mesh source = make_genus_surface(g, 500 * (g + 1)), target = make_genus_surface(h, 400 * (h + 1));
    source.build_corner_table();
    target.build_corner_table();
    require_good_morph(source, target);
  }
}

TEST_CASE("morph frames of shared mesh pairs of different genus", "[morph][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  for (const auto& [from, to] : shared_pairs_of_different_genus()) {
    INFO(from << " -> " << to);
    require_good_morph(load(from), load(to));
  }
}

TEST_CASE("check_morph of a single keyframe takes it for both ends", "[morph]") {
  Mesh source = make_genus_surface(1, 500), target = make_genus_surface(0, 400);
  source.build_corner_table();
  target.build_corner_table();
  const CrossParameterization map = cross_parameterize(source, target);
  MorphOptions options;
  options.frames = 3;
  const Morph morph = build_morph(map, options);
  const MorphChecks all = check_morph(morph, map.metamesh, source, target);
  // Keyframe 0 alone: the parts shown there are those whose run starts at it.
  Morph single = morph;
  single.times.resize(1);
  const MorphChecks one = check_morph(single, map.metamesh, source, target);
  CHECK(one.start_genus == all.start_genus);
  CHECK(one.end_genus == all.start_genus);
  CHECK(one.start_closed == all.start_closed);
  CHECK(one.end_closed == all.start_closed);
  CHECK(one.start_distance == all.start_distance);
  CHECK(one.end_distance == distance_to(frame_surface(morph, map.metamesh, 0), target));
  CHECK(one.boundary_edges == 0);  // no keyframe in between
}
