// Metamesh vertices on the patch sides (seed s.5): a vertex made by splitting a side edge lies in
// the domain where its point at t = 0 lies in the source's domain triangulation, whose side edges
// are straight chords between the side's vertices on the boundary circle.
#include <catch2/catch.hpp>

#include "cross_parameterization.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

TEST_CASE("a point along a patch side lies on the chord of the source's side edge holding it",
          "[metamesh][side]") {
  Mesh source = make_genus_surface(2, 3000), target = make_genus_surface(1, 3000);
  source.build_corner_table();
  target.build_corner_table();
  const CrossParameterization map = cross_parameterize(source, target);
  const ParameterizedMesh& s = map.source;
  std::size_t edges = 0;
  double worst_chord = 0, worst_arc_inside = 1, worst_image = 0;
  for (Index p = 0; p < s.partition.patches.size(); ++p) {
    const BasePatch& patch = s.partition.patches[p];
    for (std::size_t k = 0; k < patch.sides.size(); ++k) {
      const BaseSide& side = s.partition.sides[patch.sides[k]];
      for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i) {
        const Index a = side.vertices[i], b = side.vertices[i + 1];
        const Eigen::Vector2d ua = domain_uv(s.partition, s.embedding, a, p),
                              ub = domain_uv(s.partition, s.embedding, b, p);
        // At the side's own vertices: their points on the circle.
        CHECK((side_chord_uv(s, patch.sides[k], side.param[i], p) - ua).norm() <= 1e-15);
        for (const double t : {0.25, 0.5, 0.9}) {
          const double param = (1 - t) * side.param[i] + t * side.param[i + 1];
          const Eigen::Vector2d uv = side_chord_uv(s, patch.sides[k], param, p);
          worst_chord = std::max(worst_chord, (uv - ((1 - t) * ua + t * ub)).norm());
          // Inside the disk (the circle arc is not the source's edge)...
          worst_arc_inside = std::min(worst_arc_inside, 1 - uv.norm());
          // ... and the source's own point location takes it to the edge's 3-D point at t.
          DomainPoint d;
          d.patch = p;
          d.uv = uv;
          const Eigen::Vector3d at = surface_position(s.mesh(), locate(s, d));
          const Eigen::Vector3d want = (1 - t) * s.mesh().position(a) + t * s.mesh().position(b);
          worst_image = std::max(worst_image,
                                 (at - want).norm() / (s.mesh().position(b) - s.mesh().position(a)).norm());
        }
        ++edges;
      }
    }
  }
  INFO(edges << " side edges; chord " << worst_chord << ", inside by " << worst_arc_inside << ", image "
             << worst_image);
  REQUIRE(edges > 0);
  CHECK(worst_chord <= 1e-12);
  CHECK(worst_arc_inside > 0);
  CHECK(worst_image <= 1e-6);
}
