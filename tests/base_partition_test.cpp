// Base partition (seed s.5, "Base Partitioning"): the two-patch layout of a constrained
// silhouette, the same on every mesh; the consistency check, which must catch broken partitions;
// and edge splits that keep a partition consistent.
#include "base_partition.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "genus_reduction.h"
#include "jacobi_loops.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "procedural.h"
#include "silhouette.h"
#include "test_helpers.h"
#include "topology_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// A mesh reduced along its Jacobi loops, refined by its constrained silhouette, and the partition.
struct Partitioned {
  GenusReduction reduction;
  ConstrainedSilhouette silhouette;
  BasePartition partition;
};

Partitioned partitioned(Mesh mesh, const Orientation& orientation = Orientation::standard()) {
  mesh.build_corner_table();
  const TopologyReport report = validate_mesh(mesh);
  REQUIRE(report.genus.has_value());
  Partitioned out;
  if (*report.genus == 0) {
    out.reduction = reduce_genus(mesh, {});
  } else {
    const TunnelLoops found = find_tunnel_loops(mesh, orientation);
    out.reduction = reduce_genus(found.loops.mesh, loop_vertices(found.loops));
  }
  out.silhouette = trace_constrained_silhouette(out.reduction, orientation);
  out.partition = silhouette_partition(out.reduction.mesh, out.silhouette);
  return out;
}

void require_consistent(const Mesh& mesh, const BasePartition& partition) {
  const std::string defect = base_partition_defect(mesh, partition);
  INFO(defect);
  REQUIRE(defect.empty());
}

std::vector<std::pair<std::string, Mesh>> partition_cases() {
  std::vector<std::pair<std::string, Mesh>> cases = {{"octahedron", octahedron()},
                                                     {"sphere", make_sphere(2)},
                                                     {"torus", make_torus(2, 0.7, 24, 12)},
                                                     {"torus 3x3", grid_torus(3, 3)}};
  for (int genus : {0, 1, 2, 3, 5, 8})
    cases.emplace_back("plate " + std::to_string(genus), make_genus_surface(genus, 250 * (genus + 1)));
  if (const auto folder = shared_meshes(); !folder.empty())
    for (const char* name :
         {"torus-25v.obj", "cube-26v.obj", "kitten-750v.obj", "fertility.off", "bunny-3k.off"})
      cases.emplace_back(name, io::read_mesh(folder / name).mesh);
  return cases;
}

}  // namespace

TEST_CASE("silhouette partitions are two disks with the documented layout", "[base_partition]") {
  if (shared_meshes().empty()) WARN("../shared/meshes is absent: generated surfaces only");
  for (auto& [name, mesh] : partition_cases())
    for (const Orientation& o :
         {Orientation::standard(), Orientation::from_up_view({0.2, 1, 0.1}, {0.3, -0.2, -1})}) {
      INFO(name << ", rotation\n" << o.rotation);
      const Partitioned p = partitioned(mesh, o);
      const Mesh& m = p.reduction.mesh;
      const BasePartition& b = p.partition;
      require_consistent(m, b);
      REQUIRE(b.corner_vertex ==
              std::vector<Index>(p.silhouette.corners.begin(), p.silhouette.corners.end()));
      REQUIRE(b.sides.size() == 4);
      for (Index k = 0; k < 4; ++k) {
        REQUIRE(b.sides[k].from == k);
        REQUIRE(b.sides[k].to == (k + 1) % 4);
        REQUIRE(b.sides[k].vertices == p.silhouette.paths[k]);
        // Arc length on this mesh: the parameter steps are proportional to the 3-D edge lengths.
        const auto& side = b.sides[k];
        double total = 0;
        for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i)
          total += (m.position(side.vertices[i + 1]) - m.position(side.vertices[i])).norm();
        for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i)
          REQUIRE(side.param[i + 1] - side.param[i] ==
                  Approx((m.position(side.vertices[i + 1]) - m.position(side.vertices[i])).norm() / total)
                      .margin(1e-12));
      }
      // Patch 0 is the front, bounded by the silhouette walked backwards; patch 1 the back.
      REQUIRE(b.patches.size() == 2);
      REQUIRE(b.patches[0].corners == std::vector<Index>{0, 3, 2, 1});
      REQUIRE(b.patches[0].sides == std::vector<Index>{3, 2, 1, 0});
      REQUIRE(b.patches[0].side_forward == std::vector<char>{0, 0, 0, 0});
      REQUIRE(b.patches[1].corners == std::vector<Index>{0, 1, 2, 3});
      REQUIRE(b.patches[1].sides == std::vector<Index>{0, 1, 2, 3});
      REQUIRE(b.patches[1].side_forward == std::vector<char>{1, 1, 1, 1});
      for (Index f = 0; f < m.num_faces(); ++f)
        REQUIRE(b.face_patch[f] == (p.silhouette.front_face[f] ? 0u : 1u));
      REQUIRE(b.patches[0].faces.size() + b.patches[1].faces.size() == m.num_faces());
    }
}

TEST_CASE("different meshes get the same layout", "[base_partition]") {
  const Partitioned sphere = partitioned(make_sphere(2));
  const Partitioned plate = partitioned(make_genus_surface(3, 1000));
  const Partitioned torus =
      partitioned(grid_torus(3, 3), Orientation::from_up_view({0.2, 1, 0.1}, {0.3, -0.2, -1}));
  REQUIRE(layout_mismatch(sphere.partition, plate.partition).empty());
  REQUIRE(layout_mismatch(plate.partition, torus.partition).empty());
  REQUIRE(layout_mismatch(sphere.partition, sphere.partition).empty());
  // The comparison can fail.
  BasePartition other = plate.partition;
  other.patches[0].side_forward[1] = 1;
  REQUIRE(!layout_mismatch(sphere.partition, other).empty());
  other = plate.partition;
  std::swap(other.patches[1].corners[1], other.patches[1].corners[3]);
  REQUIRE(!layout_mismatch(sphere.partition, other).empty());
  other = plate.partition;
  other.sides[2].to = 0;
  REQUIRE(!layout_mismatch(sphere.partition, other).empty());
  other = plate.partition;
  other.patches.pop_back();
  REQUIRE(!layout_mismatch(sphere.partition, other).empty());
  other = plate.partition;
  other.corner_vertex.push_back(0);
  REQUIRE(!layout_mismatch(sphere.partition, other).empty());
}

TEST_CASE("base_partition_defect finds broken partitions", "[base_partition]") {
  const Partitioned p = partitioned(make_genus_surface(2, 1500));
  const Mesh& m = p.reduction.mesh;
  const BasePartition& good = p.partition;
  require_consistent(m, good);
  const auto require_defect = [&](const BasePartition& broken, const char* expected) {
    const std::string defect = base_partition_defect(m, broken);
    INFO("expected a defect about \"" << expected << "\", got \"" << defect << "\"");
    REQUIRE_THAT(defect, Catch::Contains(expected));
  };
  const auto move_face = [](BasePartition& b, Index f, Index to) {
    auto& from = b.patches[b.face_patch[f]].faces;
    from.erase(std::find(from.begin(), from.end(), f));
    auto& into = b.patches[to].faces;
    into.insert(std::lower_bound(into.begin(), into.end(), f), f);
    b.face_patch[f] = to;
  };
  SECTION("a face moved across the silhouette") {
    BasePartition b = good;
    const auto& side = b.sides[1];
    const Index f = Mesh::face(m.find_half_edge(side.vertices[2], side.vertices[1]));  // right: front
    REQUIRE(b.face_patch[f] == 0);
    move_face(b, f, 1);
    require_defect(b, "side 1 runs inside patch 1");
  }
  SECTION("a face far from the silhouette moved to the other patch") {
    BasePartition b = good;
    // A back face with no vertex on a side: moving it makes the front a disk plus a lone face.
    Index f = kInvalid;
    for (Index g : b.patches[1].faces) {
      bool touches = false;
      for (Index k = 0; k < 3; ++k) {
        const Index v = m.vertex(3 * g + k);
        touches = touches || b.vertex_side[v] != kInvalid || b.vertex_corner[v] != kInvalid;
      }
      if (!touches) {
        f = g;
        break;
      }
    }
    REQUIRE(f != kInvalid);
    move_face(b, f, 0);
    require_defect(b, "patch");
  }
  SECTION("a face in no patch, or listed out of order") {
    BasePartition b = good;
    b.patches[0].faces.pop_back();
    require_defect(b, "in no patch");
    b = good;
    std::swap(b.patches[1].faces[0], b.patches[1].faces[1]);
    require_defect(b, "not ascending");
    b = good;
    b.face_patch[b.patches[0].faces[0]] = 1;
    require_defect(b, "face_patch");
  }
  // The longest side, so that swapping two of its inner entries leaves its ends alone.
  Index longest = 0;
  for (Index s = 1; s < 4; ++s)
    if (good.sides[s].vertices.size() > good.sides[longest].vertices.size()) longest = s;
  REQUIRE(good.sides[longest].vertices.size() >= 4);
  SECTION("side parameters") {
    BasePartition b = good;
    std::swap(b.sides[longest].param[1], b.sides[longest].param[2]);
    require_defect(b, "strictly increasing");
    b = good;
    b.sides[3].param.back() = 0.999;
    require_defect(b, "0 to 1");
    b = good;
    b.sides[2].param.pop_back();
    require_defect(b, "parameters for");
  }
  SECTION("a side that is not an edge path, or ends at the wrong corner") {
    BasePartition b = good;
    std::swap(b.sides[longest].vertices[1], b.sides[longest].vertices[2]);
    require_defect(b, "not an edge path");
    b = good;
    b.sides[1].to = 3;
    require_defect(b, "does not run from");
    b = good;
    b.sides[1].vertices.insert(b.sides[1].vertices.begin() + 1, b.sides[2].vertices[1]);
    b.sides[1].param.insert(b.sides[1].param.begin() + 1, b.sides[1].param[1] / 2);
    REQUIRE(!base_partition_defect(m, b).empty());
  }
  SECTION("per-vertex tables") {
    BasePartition b = good;
    b.vertex_side[b.sides[2].vertices[1]] = 0;
    require_defect(b, "vertex_side");
    b = good;
    b.vertex_param[b.sides[2].vertices[1]] += 1e-9;
    require_defect(b, "vertex_param");
    b = good;
    b.vertex_corner[b.corner_vertex[2]] = kInvalid;
    require_defect(b, "vertex_corner");
    b = good;
    b.vertex_param.pop_back();
    require_defect(b, "per-vertex");
  }
  SECTION("patch corners and sides out of order") {
    BasePartition b = good;
    std::swap(b.patches[0].sides[0], b.patches[0].sides[1]);
    require_defect(b, "does not run from corner");
    b = good;
    b.patches[1].side_forward[0] = 0;
    b.patches[1].corners = {1, 0, 3, 2};  // a consistent chain, but the back's half-edges go the other way
    b.patches[1].sides = {0, 3, 2, 1};
    b.patches[1].side_forward = {0, 0, 0, 0};
    require_defect(b, "patch 1");
    b = good;
    b.patches[0].sides.pop_back();
    require_defect(b, "one side and one direction");
  }
  SECTION("two patches swapped") {
    BasePartition b = good;
    std::swap(b.patches[0].faces, b.patches[1].faces);
    for (Index f = 0; f < m.num_faces(); ++f) b.face_patch[f] = 1 - b.face_patch[f];
    require_defect(b, "patch 0");
  }
}

namespace {

std::vector<std::pair<std::string, Mesh>> split_cases() {
  return {{"octahedron", octahedron()}, {"plate 2", make_genus_surface(2, 750)}};
}

}  // namespace

TEST_CASE("split_edge_in_partition keeps the partition consistent", "[base_partition]") {
  SECTION("interior edges, edges at corners and edges touching a side") {
    for (auto& [name, mesh] : split_cases()) {
      INFO(name);
      Partitioned p = partitioned(mesh);
      Mesh& m = p.reduction.mesh;
      BasePartition& b = p.partition;
      std::mt19937 rng(11);
      int splits = 0;
      for (int n = 0; n < 80; ++n) {
        std::uniform_int_distribution<Index> corner(0, m.num_corners() - 1);
        const Index c = corner(rng);
        const Index a = m.vertex(Mesh::next(c)), z = m.vertex(Mesh::prev(c));
        const bool on_side = (b.vertex_side[a] != kInvalid || b.vertex_corner[a] != kInvalid) &&
                             (b.vertex_side[z] != kInvalid || b.vertex_corner[z] != kInvalid);
        if (on_side) continue;  // possibly a side edge: see below
        std::size_t side_vertices = 0;
        for (const BaseSide& side : b.sides) side_vertices += side.vertices.size();
        const Index v = split_edge_in_partition(m, b, c, 0.3);
        ++splits;
        REQUIRE(v == m.num_vertices() - 1);
        REQUIRE(b.vertex_side[v] == kInvalid);
        REQUIRE(b.vertex_corner[v] == kInvalid);
        for (const BaseSide& side : b.sides) side_vertices -= side.vertices.size();
        REQUIRE(side_vertices == 0);
        require_consistent(m, b);
      }
      REQUIRE(splits > 20);
      REQUIRE(check_invariants(m).empty());
    }
  }
  SECTION("side edges, forward and backward, with interpolated and given parameters") {
    for (auto& [name, mesh] : split_cases()) {
      INFO(name);
      Partitioned p = partitioned(mesh);
      Mesh& m = p.reduction.mesh;
      BasePartition& b = p.partition;
      for (Index s = 0; s < 4; ++s) {
        const std::vector<Index> before = b.sides[s].vertices;
        const std::vector<double> params = b.sides[s].param;
        for (std::size_t i = 0; i + 1 < before.size(); ++i) {
          // Alternate the corner's direction along the side, and sometimes give the parameter.
          const bool backward = i % 2 == 1;
          const Index c = backward ? m.find_half_edge(before[i + 1], before[i])
                                   : m.find_half_edge(before[i], before[i + 1]);
          REQUIRE(c != kInvalid);
          const double t = 0.25;
          const bool given = i % 3 == 2;
          const double param = given ? 0.5 * (params[i] + params[i + 1]) : -1;
          const Index v = split_edge_in_partition(m, b, c, t, param);
          REQUIRE(b.vertex_side[v] == s);
          // The new vertex sits between its neighbours on the side.
          const auto& side = b.sides[s];
          const auto at = std::find(side.vertices.begin(), side.vertices.end(), v);
          REQUIRE(at != side.vertices.end());
          REQUIRE(*(at - 1) == before[i]);
          REQUIRE(*(at + 1) == before[i + 1]);
          // t is measured from vertex(next(c)): before[i] forward, before[i + 1] backward.
          const double along = backward ? 1 - t : t;
          const double expected = given ? param : params[i] + along * (params[i + 1] - params[i]);
          REQUIRE(b.vertex_param[v] == Approx(expected).margin(1e-15));
          const Eigen::Vector3d position =
              (1 - along) * m.position(before[i]) + along * m.position(before[i + 1]);
          REQUIRE((m.position(v) - position).norm() < 1e-12);
          require_consistent(m, b);
        }
        REQUIRE(b.sides[s].vertices.size() == 2 * before.size() - 1);
      }
      REQUIRE(check_invariants(m).empty());
      // The layout itself does not change.
      REQUIRE(layout_mismatch(b, partitioned(mesh).partition).empty());
    }
  }
}
