// Genus reduction (seed s.5): cutting along loops and closing the holes with scaffold patches, on
// fixtures whose loops are known by construction: grid tori and chains of them (genus g).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <tbb/global_control.h>

#include "errors.h"
#include "genus_reduction.h"
#include "mesh.h"
#include "mesh_validation.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using genusmap::test::grid_torus;
using genusmap::test::torus_chain;
using genusmap::test::TorusChain;

namespace {

// Smallest angle of a scaffold triangle closing a round loop: the patches are laid out like a
// triangular lattice; the worst measured over loops of 3 to 700 vertices is 28.9 degrees.
constexpr double kMinScaffoldAngleDegrees =
    15.0;  // loops up to 96 vertices; longer loops trade angle for linear patch size

Eigen::Vector3d area_vector(const Mesh& mesh, Index f) {
  const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                        c = mesh.position(mesh.vertex(3 * f + 2));
  return 0.5 * (b - a).cross(c - a);
}

double min_angle_degrees(const Mesh& mesh, Index f) {
  double smallest = 180;
  for (Index k = 0; k < 3; ++k) {
    const Eigen::Vector3d p = mesh.position(mesh.vertex(3 * f + k));
    const Eigen::Vector3d u = (mesh.position(mesh.vertex(3 * f + (k + 1) % 3)) - p).normalized();
    const Eigen::Vector3d v = (mesh.position(mesh.vertex(3 * f + (k + 2) % 3)) - p).normalized();
    smallest = std::min(smallest, std::acos(std::clamp(u.dot(v), -1.0, 1.0)) * 180 / std::numbers::pi);
  }
  return smallest;
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

int genus_of(const Mesh& mesh) {
  const TopologyReport report = validate_mesh(mesh);
  REQUIRE(report.genus.has_value());
  return *report.genus;
}

/// Everything reduce_genus() promises, checked against the input it was given.
void require_valid_reduction(const Mesh& input, std::span<const std::vector<Index>> loops,
                             const GenusReduction& out, int expected_genus) {
  const Mesh& mesh = out.mesh;
  const Index nv = input.num_vertices(), nf = input.num_faces();
  const auto problems = check_invariants(mesh);
  INFO((problems.empty() ? std::string() : problems.front()));
  REQUIRE(problems.empty());
  REQUIRE(mesh.has_corner_table());

  const TopologyReport report = validate_mesh(mesh);
  REQUIRE(report.closed());
  REQUIRE(report.manifold());
  REQUIRE(report.inconsistent_edges == 0);
  REQUIRE(report.components == 1);
  REQUIRE(report.unreferenced_vertices == 0);
  REQUIRE(report.zero_area_faces == 0);
  REQUIRE(report.genus == expected_genus);

  // Bookkeeping arrays have the result's sizes, and the patches tile the scaffold faces.
  REQUIRE(out.scaffold_face.size() == mesh.num_faces());
  REQUIRE(out.scaffold_vertex.size() == mesh.num_vertices());
  REQUIRE(out.original_vertex.size() == mesh.num_vertices());
  REQUIRE(out.patches.size() == 2 * loops.size());
  Index loop_vertices = 0;
  for (const auto& loop : loops) loop_vertices += Index(loop.size());
  Index scaffold_faces = 0, patch_faces = 0, scaffold_vertices = 0;
  for (char s : out.scaffold_face) scaffold_faces += s != 0;
  for (char s : out.scaffold_vertex) scaffold_vertices += s != 0;
  std::vector<Index> face_patch(mesh.num_faces(), kInvalid);
  for (std::size_t p = 0; p < out.patches.size(); ++p) {
    const ScaffoldPatch& patch = out.patches[p];
    REQUIRE(patch.loop == p / 2);
    REQUIRE(patch.side == p % 2);
    patch_faces += patch.face_count;
    REQUIRE(patch.face_count > 0);
    REQUIRE(patch.first_face + patch.face_count <= mesh.num_faces());
    for (Index f = patch.first_face; f < patch.first_face + patch.face_count; ++f) {
      REQUIRE(out.scaffold_face[f]);
      REQUIRE(face_patch[f] == kInvalid);
      face_patch[f] = Index(p);
    }
    REQUIRE(patch.centre < mesh.num_vertices());
    REQUIRE(out.scaffold_vertex[patch.centre]);
    REQUIRE(out.original_vertex[patch.centre] == kInvalid);
  }
  REQUIRE(scaffold_faces == patch_faces);
  REQUIRE(scaffold_faces == mesh.num_faces() - nf);
  for (Index f = 0; f < nf; ++f) REQUIRE(!out.scaffold_face[f]);
  REQUIRE(mesh.num_vertices() == nv + loop_vertices + scaffold_vertices);

  // Every input vertex is kept, bit for bit, and every copy sits exactly on its original.
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    const Index o = out.original_vertex[v];
    if (v < nv) REQUIRE(o == v);
    REQUIRE((o == kInvalid) == bool(out.scaffold_vertex[v]));
    if (o == kInvalid) continue;
    REQUIRE(o < nv);
    REQUIRE(same_bits(mesh.x()[v], input.x()[o]));
    REQUIRE(same_bits(mesh.y()[v], input.y()[o]));
    REQUIRE(same_bits(mesh.z()[v], input.z()[o]));
  }
  // The non-scaffold faces are the input's, with a loop vertex replaced by its copy at most.
  for (Index c = 0; c < 3 * nf; ++c) REQUIRE(out.original_vertex[mesh.vertex(c)] == input.vertex(c));

  for (std::size_t i = 0; i < loops.size(); ++i) {
    const std::vector<Index>& loop = loops[i];
    const ScaffoldPatch& left = out.patches[2 * i];
    const ScaffoldPatch& right = out.patches[2 * i + 1];
    REQUIRE(left.boundary == loop);
    REQUIRE(right.boundary.size() == loop.size());
    for (std::size_t j = 0; j < loop.size(); ++j) {
      const Index copy = right.boundary[(loop.size() - j) % loop.size()];
      REQUIRE(copy >= nv);
      REQUIRE(out.original_vertex[copy] == loop[j]);
    }
    // Boundary order: the input side holds b[j] -> b[j + 1], the patch holds the reverse.
    for (const ScaffoldPatch* patch : {&left, &right}) {
      const auto& b = patch->boundary;
      for (std::size_t j = 0; j < b.size(); ++j) {
        const Index u = b[j], w = b[(j + 1) % b.size()];
        const Index outside = mesh.find_half_edge(u, w), inside = mesh.find_half_edge(w, u);
        REQUIRE(outside != kInvalid);
        REQUIRE(inside != kInvalid);
        REQUIRE(!out.scaffold_face[Mesh::face(outside)]);
        REQUIRE(face_patch[Mesh::face(inside)] == Index(patch - out.patches.data()));
      }
    }
  }
}

/// The scaffold of a patch closing a planar loop is planar, and none of its triangles is flipped
/// against the patch's mean orientation or thin.
void require_flat_unflipped_patch(const GenusReduction& out, const ScaffoldPatch& patch) {
  const Mesh& mesh = out.mesh;
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (Index f = patch.first_face; f < patch.first_face + patch.face_count; ++f)
    total += area_vector(mesh, f);
  const Eigen::Vector3d normal = total.normalized();
  const Eigen::Vector3d origin = mesh.position(patch.boundary[0]);
  double smallest_angle = 180;
  for (Index f = patch.first_face; f < patch.first_face + patch.face_count; ++f) {
    const Eigen::Vector3d a = area_vector(mesh, f);
    REQUIRE(a.dot(normal) > 1e-3 * a.norm());
    smallest_angle = std::min(smallest_angle, min_angle_degrees(mesh, f));
    for (Index k = 0; k < 3; ++k)
      REQUIRE(std::abs((mesh.position(mesh.vertex(3 * f + k)) - origin).dot(normal)) < 1e-9);
  }
  INFO("smallest scaffold angle " << smallest_angle << " degrees, loop of " << patch.boundary.size());
  REQUIRE(smallest_angle > kMinScaffoldAngleDegrees);
}

std::vector<Index> torus_meridian(Index i, Index nv) {
  std::vector<Index> loop;
  for (Index j = 0; j < nv; ++j) loop.push_back(i * nv + j);
  return loop;
}

std::vector<Index> torus_longitude(Index j, Index nu, Index nv) {
  std::vector<Index> loop;
  for (Index i = 0; i < nu; ++i) loop.push_back(i * nv + j);
  return loop;
}

/// The link of v in fan order: a loop around a disk, so cutting it separates the mesh.
std::vector<Index> vertex_link(const Mesh& mesh, Index v) {
  std::vector<Index> link;
  const Index start = mesh.vertex_corner(v);
  for (Index c = start;;) {
    link.push_back(mesh.vertex(Mesh::next(c)));
    c = mesh.swing_next(c);
    if (c == start) break;
  }
  return link;
}

}  // namespace

TEST_CASE("reducing a torus along a meridian gives a sphere", "[genus_reduction]") {
  Mesh torus = grid_torus(24, 12);
  torus.build_corner_table();
  const std::vector<std::vector<Index>> loops = {torus_meridian(5, 12)};
  const GenusReduction out = reduce_genus(torus, loops);
  require_valid_reduction(torus, loops, out, 0);
  REQUIRE(out.patches.size() == 2);
  REQUIRE(validate_mesh(out.mesh).euler_characteristic == 2);
  for (const ScaffoldPatch& patch : out.patches) require_flat_unflipped_patch(out, patch);
  // The two sides close the same circle from opposite sides.
  const auto mean_normal = [&](const ScaffoldPatch& patch) {
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (Index f = patch.first_face; f < patch.first_face + patch.face_count; ++f)
      total += area_vector(out.mesh, f);
    return total;
  };
  REQUIRE(mean_normal(out.patches[0]).normalized().dot(mean_normal(out.patches[1]).normalized()) < -0.999);
  // One disk closes both holes: the same interior positions, bit for bit, in the same order.
  const Index interior = out.patches[1].centre - out.patches[0].centre;
  REQUIRE(out.patches[0].centre + 1 == out.mesh.num_vertices() - interior);
  REQUIRE(out.patches[0].face_count == out.patches[1].face_count);
  for (Index j = 0; j < interior; ++j) {
    const Index a = out.patches[0].centre - j, b = out.patches[1].centre - j;
    REQUIRE(same_bits(out.mesh.x()[a], out.mesh.x()[b]));
    REQUIRE(same_bits(out.mesh.y()[a], out.mesh.y()[b]));
    REQUIRE(same_bits(out.mesh.z()[a], out.mesh.z()[b]));
  }
  // The centres of a round loop's patches sit near its centre (the rings are not quite symmetric).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (Index v : loops[0]) centroid += torus.position(v);
  centroid /= double(loops[0].size());
  const double radius = (torus.position(loops[0][0]) - centroid).norm();
  for (const ScaffoldPatch& patch : out.patches)
    REQUIRE((out.mesh.position(patch.centre) - centroid).norm() < 0.05 * radius);
}

TEST_CASE("a longitude reduces a torus too", "[genus_reduction]") {
  Mesh torus = make_torus(2.0, 0.7, 40, 16);
  torus.build_corner_table();
  for (Index j : {0u, 4u, 8u}) {
    const std::vector<std::vector<Index>> loops = {torus_longitude(j, 40, 16)};
    const GenusReduction out = reduce_genus(torus, loops);
    require_valid_reduction(torus, loops, out, 0);
    // Longitudes are horizontal circles.
    for (const ScaffoldPatch& patch : out.patches) require_flat_unflipped_patch(out, patch);
  }
}

TEST_CASE("scaffold patches grow with the loop length", "[genus_reduction]") {
  Index previous_faces = 0;
  for (Index nv : {3u, 6u, 12u, 24u, 48u, 96u}) {
    Mesh torus = grid_torus(8, nv);
    torus.build_corner_table();
    const std::vector<std::vector<Index>> loops = {torus_meridian(2, nv)};
    const GenusReduction out = reduce_genus(torus, loops);
    require_valid_reduction(torus, loops, out, 0);
    const Index faces = out.patches[0].face_count;
    INFO("loop of " << nv << " vertices: " << faces << " scaffold faces per side");
    REQUIRE(faces == out.patches[1].face_count);
    REQUIRE(faces >= nv);
    REQUIRE(faces > previous_faces);
    // Linear in the loop length (seed s.5): at most about 9 n faces, a fan for short loops.
    REQUIRE(faces <= 9 * nv);
    if (nv < 10) REQUIRE(faces == nv);
    previous_faces = faces;
    for (const ScaffoldPatch& patch : out.patches) require_flat_unflipped_patch(out, patch);
  }
}

TEST_CASE("the torus chain fixture has the genus it is built for", "[genus_reduction][fixture]") {
  for (Index g : {1u, 2u, 3u, 4u}) {
    const TorusChain chain = torus_chain(g, 8, 6);
    const TopologyReport report = validate_mesh(chain.mesh);
    REQUIRE(closed_surface_defect(report).empty());
    REQUIRE(report.genus == int(g));
    REQUIRE(check_invariants(chain.mesh).empty());
    Mesh oriented = chain.mesh;
    REQUIRE(orient_consistently(oriented) == 0);  // built outward
  }
}

TEST_CASE("cutting g disjoint loops of a genus-g surface leaves one sphere with 2g holes",
          "[genus_reduction]") {
  // Independent of reduce_genus: the count that makes its result a sphere.
  for (Index g : {2u, 3u}) {
    const TorusChain chain = torus_chain(g, 8, 6);
    for (const auto* loops : {&chain.meridians, &chain.longitudes}) {
      Mesh cut = chain.mesh;
      for (const auto& loop : *loops) cut.cut_along_loop(loop);
      REQUIRE(check_invariants(cut).empty());
      const TopologyReport report = validate_mesh(cut);
      REQUIRE(report.components == 1);
      REQUIRE(report.boundary_loops == 2 * g);
      REQUIRE(report.genus == 0);
      REQUIRE(report.euler_characteristic == 2 - 2 * long(g));
    }
  }
}

TEST_CASE("reducing genus-2 and genus-3 chains", "[genus_reduction]") {
  SECTION("both meridians of a double torus") {
    const TorusChain chain = torus_chain(2, 8, 6);
    const GenusReduction out = reduce_genus(chain.mesh, chain.meridians);
    require_valid_reduction(chain.mesh, chain.meridians, out, 0);
    for (const ScaffoldPatch& patch : out.patches) require_flat_unflipped_patch(out, patch);
  }
  SECTION("one loop of a double torus leaves genus 1") {
    const TorusChain chain = torus_chain(2, 8, 6);
    for (const auto& loop : {chain.meridians[1], chain.longitudes[0]}) {
      const std::vector<std::vector<Index>> loops = {loop};
      require_valid_reduction(chain.mesh, loops, reduce_genus(chain.mesh, loops), 1);
    }
  }
  SECTION("loops of both homotopy types") {
    const TorusChain chain = torus_chain(3, 10, 8);
    const std::vector<std::vector<Index>> loops = {chain.longitudes[0], chain.meridians[1],
                                                   chain.longitudes[2]};
    require_valid_reduction(chain.mesh, loops, reduce_genus(chain.mesh, loops), 0);
  }
  SECTION("three meridians of a triple torus, in any order") {
    const TorusChain chain = torus_chain(3, 8, 6);
    std::vector<std::vector<Index>> loops = chain.meridians;
    require_valid_reduction(chain.mesh, loops, reduce_genus(chain.mesh, loops), 0);
    std::reverse(loops.begin(), loops.end());
    require_valid_reduction(chain.mesh, loops, reduce_genus(chain.mesh, loops), 0);
    loops.pop_back();
    require_valid_reduction(chain.mesh, loops, reduce_genus(chain.mesh, loops), 1);
  }
  SECTION("a loop walked backwards swaps the sides") {
    const TorusChain chain = torus_chain(2, 8, 6);
    std::vector<std::vector<Index>> loops = chain.meridians;
    std::reverse(loops[0].begin(), loops[0].end());
    require_valid_reduction(chain.mesh, loops, reduce_genus(chain.mesh, loops), 0);
  }
}

TEST_CASE("coarse tori", "[genus_reduction]") {
  for (const auto& [nu, nv] : {std::pair<Index, Index>{5, 3}, {3, 3}, {3, 5}}) {
    Mesh torus = grid_torus(nu, nv);
    torus.build_corner_table();
    REQUIRE(genus_of(torus) == 1);
    for (const auto& loop : {torus_meridian(0, nv), torus_meridian(nu - 1, nv), torus_longitude(1, nu, nv)}) {
      const std::vector<std::vector<Index>> loops = {loop};
      const GenusReduction out = reduce_genus(torus, loops);
      require_valid_reduction(torus, loops, out, 0);
    }
  }
}

TEST_CASE("no loops: a copy with no scaffold", "[genus_reduction]") {
  const TorusChain chain = torus_chain(2, 8, 6);
  const GenusReduction out = reduce_genus(chain.mesh, {});
  require_valid_reduction(chain.mesh, {}, out, 2);
  REQUIRE(out.mesh.num_faces() == chain.mesh.num_faces());
  REQUIRE(std::ranges::equal(out.mesh.triangles(), chain.mesh.triangles()));
}

TEST_CASE("reduce_genus refuses loops it cannot cut", "[genus_reduction][errors]") {
  Mesh torus = grid_torus(12, 8);
  torus.build_corner_table();
  using Loops = std::vector<std::vector<Index>>;
  const auto refuses = [&](const Mesh& mesh, const Loops& loops, const std::string& words) {
    REQUIRE_THROWS_AS(reduce_genus(mesh, loops), TopologyError);
    REQUIRE_THROWS_WITH(reduce_genus(mesh, loops), Catch::Contains(words));
  };
  SECTION("a loop around a disk separates") {
    refuses(torus, Loops{vertex_link(torus, 40)}, "loop 0 separates the mesh");
    const TorusChain chain = torus_chain(2, 8, 6);
    refuses(chain.mesh, Loops{chain.meridians[0], vertex_link(chain.mesh, 20)}, "loop 1 separates");
  }
  SECTION("two loops that separate together") {
    refuses(torus, Loops{torus_meridian(2, 8), torus_meridian(7, 8)}, "loop 1 separates the mesh");
  }
  SECTION("an essential but separating loop: the neck of a double torus") {
    const TorusChain chain = torus_chain(2, 8, 6);
    refuses(chain.mesh, Loops{chain.necks[0]}, "loop 0 separates");
    refuses(chain.mesh, Loops{chain.meridians[0], chain.necks[0], chain.meridians[1]}, "loop 1 separates");
  }
  SECTION("loops that share a vertex") {
    refuses(torus, Loops{torus_meridian(3, 8), torus_longitude(2, 12, 8)}, "loops 0 and 1 share vertex 26");
    refuses(torus, Loops{torus_meridian(3, 8), torus_meridian(3, 8)}, "share vertex");
  }
  SECTION("paths that are not simple closed edge loops") {
    refuses(torus, Loops{{0, 1, 2, 1}}, "loop 0 visits vertex 1 twice");
    refuses(torus, Loops{torus_meridian(0, 8), {8, 9, 30}}, "loop 1: cut loop edge (9, 30) is not an edge");
    refuses(torus, Loops{{0, 1}}, "loop 0: a cut loop needs at least 3 vertices");
    refuses(torus, Loops{{}}, "loop 0");
    refuses(torus, Loops{{0, 1, 1000}}, "loop 0: vertex 1000 is out of range");
  }
  SECTION("a mesh with boundary") {
    Mesh disk = test::grid_disk(4);
    disk.build_corner_table();
    refuses(disk, Loops{}, "closed mesh");
  }
}

TEST_CASE("reduce_genus is deterministic whatever the thread count", "[genus_reduction]") {
  const TorusChain chain = torus_chain(3, 40, 24);
  const GenusReduction a = reduce_genus(chain.mesh, chain.meridians);
  GenusReduction b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = reduce_genus(chain.mesh, chain.meridians);
  }
  REQUIRE(std::ranges::equal(a.mesh.triangles(), b.mesh.triangles()));
  REQUIRE(std::ranges::equal(a.mesh.opposites(), b.mesh.opposites()));
  for (Index v = 0; v < a.mesh.num_vertices(); ++v) {
    REQUIRE(same_bits(a.mesh.x()[v], b.mesh.x()[v]));
    REQUIRE(same_bits(a.mesh.y()[v], b.mesh.y()[v]));
    REQUIRE(same_bits(a.mesh.z()[v], b.mesh.z()[v]));
  }
  REQUIRE(a.original_vertex == b.original_vertex);
  REQUIRE(a.scaffold_face == b.scaffold_face);
  require_valid_reduction(chain.mesh, chain.meridians, a, 0);
}
