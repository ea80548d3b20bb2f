// The metamesh refinement's rework of faces folded at t = 1 (metamesh.h): after the first pass, a
// folded face's edges take the crossing with a target edge that unfolds it, and passes go on while
// the folded faces get fewer. Measured as a user reads it (measure_metamesh) on shared real pairs,
// against the first pass alone, with t = 0 still exactly the source and the vertex budget kept.
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>

#include "closed_surface.h"
#include "cross_parameterization.h"
#include "mesh_io.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh load(const std::string& name) {
  return prepare_closed_surface(io::read_mesh(shared_meshes() / name).mesh);
}

struct Figures {
  double folded = 0, slivers = 0, ratio = 0;
};

Figures figures(const CrossParameterization& map) {
  const MetameshQuality q = measure_metamesh(map.metamesh, map.source, map.target);
  return {q.end.folded_area, q.end.sliver_faces, q.metamesh_ratio};
}

}  // namespace

TEST_CASE("folded faces are reworked after the first pass", "[metamesh][folds][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  struct Case {
    const char *from, *to;
    double folded;  ///< the end frame's folded area at most (the first pass alone leaves more)
    double ratio;   ///< metamesh vertices over the larger input's at most
  };
  // Figures reached with a margin of about 10% (fertility 0.23%, skull 0.42%): the folded faces
  // that stay are split by no single crossing of their edges into fewer folded faces (they would
  // need the target's edges as whole chords through them).
  const Case cases[] = {
      {"fertility.off", "armadillo-14k.obj", 0.0026, 1.0},
      {"skull-5k.obj", "elephant.obj", 0.0046, 2.0},
  };
  for (const Case& c : cases) {
    INFO(c.from << " -> " << c.to);
    const Mesh source = load(c.from), target = load(c.to);
    const CrossParameterization map = cross_parameterize(source, target);
    CrossParameterizationOptions first_only;
    first_only.metamesh.max_passes = 1;
    const Figures reworked = figures(map), first = figures(cross_parameterize(source, target, first_only));
    CAPTURE(reworked.folded, reworked.slivers, reworked.ratio, first.folded, first.slivers, first.ratio);
    CHECK(reworked.folded <= c.folded);
    // The later passes remove at least a tenth of what the first leaves folded (a third on
    // fertility -> armadillo-14k, 14% on skull-5k -> elephant), for at most a tenth more slivers
    // (relative) and within the vertex budget.
    CHECK(reworked.folded <= 0.9 * first.folded);
    CHECK(reworked.slivers <= 1.1 * first.slivers + 1e-3);
    CHECK(reworked.ratio <= c.ratio);
    // t = 0 is still the source: its vertices bit for bit.
    for (Index v = 0; v < source.num_vertices(); ++v)
      REQUIRE(map.metamesh.mesh.position(v) == source.position(v));
  }
}
