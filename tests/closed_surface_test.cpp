// The closed-surface gate of loops, map and morph: repairs that change no geometry, one sentence
// for everything else.
#include <catch2/catch.hpp>

#include <limits>

#include "closed_surface.h"
#include "mesh_validation.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// `mesh` with vertices appended that no face uses, at the front (`before`) and at the back.
Mesh with_unused_vertices(const Mesh& mesh, Index before, Index after) {
  std::vector<double> p;
  for (Index v = 0; v < before; ++v) p.insert(p.end(), {100.0 + v, 0, 0});
  for (Index v = 0; v < mesh.num_vertices(); ++v) p.insert(p.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
  for (Index v = 0; v < after; ++v) p.insert(p.end(), {-100.0 - v, 0, 0});
  std::vector<Index> t(mesh.triangles().begin(), mesh.triangles().end());
  for (Index& i : t) i += before;
  return Mesh(p, t);
}

bool same_faces(const Mesh& a, const Mesh& b) {
  return std::equal(a.triangles().begin(), a.triangles().end(), b.triangles().begin(), b.triangles().end());
}

/// prepare_closed_surface refuses `mesh` with exactly closed_surface_defect()'s sentence.
void require_refused(const Mesh& mesh, const std::string& part) {
  const std::string defect = closed_surface_defect(validate_mesh(mesh));
  REQUIRE_THAT(defect, Catch::Contains(part));
  try {
    prepare_closed_surface(mesh);
    FAIL("accepted a mesh with the defect '" << defect << "'");
  } catch (const SurfaceDefect& e) {
    REQUIRE(std::string(e.what()) == defect);
  }
}

}  // namespace

TEST_CASE("a closed surface passes the gate unchanged, with its corner table", "[closed_surface]") {
  for (const Mesh& input : {tetrahedron(), grid_torus(12, 8)}) {
    const Mesh mesh = prepare_closed_surface(input);
    REQUIRE(mesh.has_corner_table());
    REQUIRE(check_invariants(mesh).empty());
    REQUIRE(mesh.num_vertices() == input.num_vertices());
    REQUIRE(same_faces(mesh, input));
    for (Index v = 0; v < input.num_vertices(); ++v) REQUIRE(mesh.position(v) == input.position(v));
  }
}

TEST_CASE("inconsistent orientation alone is repaired, outward", "[closed_surface]") {
  Mesh flipped = grid_torus(10, 6);
  flipped.flip_face(3);
  flipped.flip_face(17);
  REQUIRE(validate_mesh(flipped).inconsistent_edges > 0);
  const Mesh mesh = prepare_closed_surface(flipped);
  REQUIRE(validate_mesh(mesh).inconsistent_edges == 0);
  Mesh outward = grid_torus(10, 6);
  orient_consistently(outward);
  REQUIRE(same_faces(mesh, outward));

  // Every face the wrong way round is consistent: nothing to repair, the faces stay as given.
  Mesh inside_out = tetrahedron();
  for (Index f = 0; f < inside_out.num_faces(); ++f) inside_out.flip_face(f);
  REQUIRE(closed_surface_defect(validate_mesh(inside_out)).empty());
  REQUIRE(same_faces(prepare_closed_surface(inside_out), inside_out));
}

TEST_CASE("unreferenced vertices are dropped, the others keep their order", "[closed_surface]") {
  const Mesh torus = grid_torus(8, 6);
  const Mesh padded = with_unused_vertices(torus, 2, 3);
  REQUIRE(validate_mesh(padded).unreferenced_vertices == 5);
  const Mesh mesh = prepare_closed_surface(padded);
  REQUIRE(mesh.num_vertices() == torus.num_vertices());
  REQUIRE(same_faces(mesh, torus));
  for (Index v = 0; v < torus.num_vertices(); ++v) REQUIRE(mesh.position(v) == torus.position(v));

  Mesh direct = padded;
  REQUIRE(drop_unreferenced_vertices(direct) == 5);
  REQUIRE(same_faces(direct, torus));
  REQUIRE(!direct.has_corner_table());
  // Nothing to drop: the mesh is left as it is, corner table and all.
  Mesh whole = tetrahedron();
  whole.build_corner_table();
  REQUIRE(drop_unreferenced_vertices(whole) == 0);
  REQUIRE(whole.has_corner_table());
}

TEST_CASE("anything else is refused with closed_surface_defect()'s sentence", "[closed_surface]") {
  require_refused(grid_disk(3), "12 boundary edges in 1 open boundary loop");

  // An open mesh is not re-oriented: openness is what it is refused for.
  Mesh open_flipped = grid_disk(3);
  open_flipped.flip_face(0);
  require_refused(open_flipped, "not closed");

  const Mesh a = tetrahedron();
  std::vector<double> p;
  std::vector<Index> t;
  for (int copy = 0; copy < 2; ++copy) {
    for (Index v = 0; v < 4; ++v) p.insert(p.end(), {a.x()[v] + 5 * copy, a.y()[v], a.z()[v]});
    for (Index i : a.triangles()) t.push_back(i + 4 * copy);
  }
  require_refused(Mesh(p, t), "2 components");

  const std::vector<double> fin = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  require_refused(Mesh(fin, std::vector<Index>{0, 1, 2, 1, 0, 3, 0, 1, 4}), "shared by more than two faces");

  Mesh nan = tetrahedron();
  std::vector<double> q;
  for (Index v = 0; v < nan.num_vertices(); ++v) q.insert(q.end(), {nan.x()[v], nan.y()[v], nan.z()[v]});
  q[4] = std::numeric_limits<double>::quiet_NaN();
  require_refused(Mesh(q, std::vector<Index>(nan.triangles().begin(), nan.triangles().end())), "NaN");

  require_refused(Mesh(), "");

  // A refusal is invalid input to whoever does not ask for the gate's own type.
  REQUIRE_THROWS_AS(prepare_closed_surface(grid_disk(2)), InvalidInput);
}
