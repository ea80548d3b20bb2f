// The silhouette's patches and what they do to the composite map: a constrained silhouette that
// cuts across the body makes a front patch that is a strip a few faces wide, and no embedding of
// a strip in the disk keeps its distortion low. Figures on the shared real meshes (skipped when
// ../shared/meshes is absent) with the measured values beside the limits.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "cross_parameterization.h"
#include "genus_reduction.h"
#include "mesh_io.h"
#include "metamesh_quality.h"
#include "silhouette.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh load(const std::string& name) {
  Mesh mesh = io::read_mesh(shared_meshes() / name).mesh;
  mesh.build_corner_table();
  return mesh;
}

struct Split {
  double front_share = 0;  ///< front faces over all faces
  double strip_share = 0;  ///< faces with all three corners on the silhouette, over all faces
  double front_strip = 0;  ///< the same over the front's faces
  double back_strip = 0;   ///< and over the back's
};

/// The default view's silhouette of a genus-0 mesh and how fat its two patches are.
Split silhouette_split(const Mesh& mesh) {
  GenusReduction reduction = reduce_genus(mesh, {});
  const ConstrainedSilhouette s = trace_constrained_silhouette(reduction, Orientation::standard());
  const Mesh& m = reduction.mesh;
  std::vector<char> on(m.num_vertices(), 0);
  for (const auto& path : s.paths)
    for (const Index v : path) on[v] = 1;
  double front = 0, strip = 0, strip_front = 0, strip_back = 0;
  for (Index f = 0; f < m.num_faces(); ++f) {
    const bool all = on[m.vertex(3 * f)] && on[m.vertex(3 * f + 1)] && on[m.vertex(3 * f + 2)];
    front += s.front_face[f];
    strip += all;
    (s.front_face[f] ? strip_front : strip_back) += all;
  }
  Split out;
  out.front_share = front / m.num_faces();
  out.strip_share = strip / m.num_faces();
  out.front_strip = strip_front / front;
  out.back_strip = strip_back / (m.num_faces() - front);
  return out;
}

}  // namespace

TEST_CASE("the silhouettes of spot and cow make fat patches", "[silhouette][distortion][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  // spot seen from the front: horns x_min and x_max, an ear y_max, a hoof y_min. The shortest
  // paths ran down its chest side by side: a front of 16% of the faces, 277 of its 1281 faces
  // with all three corners on the silhouette. cow seen from the side is the case the sector
  // term guards: following the outline alone, its nose -> hoof path ran back along the spine
  // beside the tail -> horn path and made the front a strip.
  for (const char* name : {"spot.obj", "cow.off"}) {
    INFO(name);
    const Split split = silhouette_split(load(name));
    CAPTURE(split.front_share, split.strip_share, split.front_strip, split.back_strip);
    // Measured: 0.53 and 0.49.
    CHECK(split.front_share > 0.35);
    CHECK(split.front_share < 0.65);
    // Measured: none on either mesh (spot's front before: 22%).
    CHECK(split.front_strip < 0.03);
    CHECK(split.back_strip < 0.03);
  }
}

TEST_CASE("torus -> spot and spot -> cow have a low composite distortion", "[distortion][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  struct Case {
    const char *source, *target;
    double mean_at_most;
  };
  // Before the silhouette followed the outline: means 8075 (torus -> spot, spot's front a strip)
  // and 97 (spot -> cow). Measured after: 15.9 and 21.9.
  for (const Case& c : {Case{"torus-2304v.obj", "spot.obj", 20}, Case{"spot.obj", "cow.off", 28}}) {
    INFO(c.source << " -> " << c.target);
    const CrossParameterization map = cross_parameterize(load(c.source), load(c.target));
    for (const ParameterizedMesh* m : {&map.source, &map.target})
      for (const PatchEmbedding& e : m->embedding.patches) {
        CHECK(e.flipped == 0);
        CHECK(e.min_area > 0);
      }
    const CompositeDistortion d = composite_distortion(map.metamesh);
    CAPTURE(d.mean, d.p95, d.max);
    CHECK(d.mean <= c.mean_at_most);
    CHECK(std::isfinite(d.max));
    CHECK(d.degenerate == 0);
  }
}
