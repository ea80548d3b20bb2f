// Patch embedding (seed s.5, end of "Base Partitioning"): every patch onto the unit disk, boundary
// fixed by the side parameters, interior by a Tutte system. The partitions are built here from a
// closed edge loop (two patches, flood-filled), independent of base_partition.cpp.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <deque>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "base_partition.h"
#include "embedding_optimization.h"
#include "errors.h"
#include "fixtures.h"
#include "mesh.h"
#include "patch_embedding.h"
#include "portable_math.h"
#include "procedural.h"

using namespace genusmap;

namespace {

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same_bits(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y());
}

/// The stated boundary angle, written out independently of the engine.
Eigen::Vector2d expected_point(std::size_t n, std::size_t k, double param) {
  const double angle = std::numbers::pi + 2 * std::numbers::pi * (double(k) + param) / double(n);
  return {portable::cos(angle), portable::sin(angle)};
}

/// The two-patch partition cut by a simple closed edge loop: patch 0 is left of the loop (the
/// faces holding the half-edges loop[i] -> loop[i + 1]), patch 1 right of it. Corner k is
/// loop[corner_at[k]] (corner_at ascending); side k runs along the loop from corner k to corner
/// k + 1, its parameters by arc length. Every field filled as base_partition.h documents it.
BasePartition partition_along_loop(const Mesh& mesh, std::span<const Index> loop,
                                   std::span<const std::size_t> corner_at) {
  REQUIRE(mesh.has_corner_table());
  const std::size_t n = corner_at.size(), length = loop.size();
  REQUIRE(n >= 1);
  REQUIRE(std::is_sorted(corner_at.begin(), corner_at.end()));
  BasePartition partition;
  for (const std::size_t at : corner_at) partition.corner_vertex.push_back(loop[at]);
  for (std::size_t k = 0; k < n; ++k) {
    BaseSide side;
    side.from = Index(k);
    side.to = Index((k + 1) % n);
    const std::size_t begin = corner_at[k], end = k + 1 < n ? corner_at[k + 1] : corner_at[0] + length;
    for (std::size_t i = begin; i <= end; ++i) side.vertices.push_back(loop[i % length]);
    double total = 0;
    std::vector<double> arc{0};
    for (std::size_t i = 1; i < side.vertices.size(); ++i)
      arc.push_back(total += (mesh.position(side.vertices[i]) - mesh.position(side.vertices[i - 1])).norm());
    for (double a : arc) side.param.push_back(a / total);
    side.param.back() = 1;
    partition.sides.push_back(side);
  }

  // Flood fill the two sides, never across a loop edge.
  std::vector<char> barrier(mesh.num_corners(), 0);
  std::vector<Index> label(mesh.num_faces(), kInvalid);
  std::deque<Index> queue;
  for (std::size_t i = 0; i < length; ++i) {
    const Index c = mesh.find_half_edge(loop[i], loop[(i + 1) % length]);
    REQUIRE(c != kInvalid);
    barrier[c] = barrier[mesh.opposite(c)] = 1;
    for (const auto& [corner, patch] : {std::pair{c, Index(0)}, std::pair{mesh.opposite(c), Index(1)}}) {
      const Index f = Mesh::face(corner);
      REQUIRE((label[f] == kInvalid || label[f] == patch));
      if (label[f] == kInvalid) queue.push_back(f);
      label[f] = patch;
    }
  }
  while (!queue.empty()) {
    const Index f = queue.front();
    queue.pop_front();
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      if (barrier[c]) continue;
      const Index g = Mesh::face(mesh.opposite(c));
      REQUIRE((label[g] == kInvalid || label[g] == label[f]));  // the loop separates
      if (label[g] == kInvalid) {
        label[g] = label[f];
        queue.push_back(g);
      }
    }
  }
  partition.face_patch = label;
  partition.patches.resize(2);
  for (std::size_t k = 0; k < n; ++k) {
    partition.patches[0].corners.push_back(Index(k));
    partition.patches[0].sides.push_back(Index(k));
    partition.patches[0].side_forward.push_back(1);
    // The right side runs the loop backwards, from corner 0.
    partition.patches[1].corners.push_back(Index((n - k) % n));
    partition.patches[1].sides.push_back(Index(n - 1 - k));
    partition.patches[1].side_forward.push_back(0);
  }
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    REQUIRE(label[f] != kInvalid);
    partition.patches[label[f]].faces.push_back(f);
  }
  partition.vertex_corner.assign(mesh.num_vertices(), kInvalid);
  partition.vertex_side.assign(mesh.num_vertices(), kInvalid);
  partition.vertex_param.assign(mesh.num_vertices(), 0.0);
  for (std::size_t k = 0; k < n; ++k) partition.vertex_corner[partition.corner_vertex[k]] = Index(k);
  for (std::size_t s = 0; s < n; ++s) {
    const BaseSide& side = partition.sides[s];
    for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i) {
      partition.vertex_side[side.vertices[i]] = Index(s);
      partition.vertex_param[side.vertices[i]] = side.param[i];
    }
  }
  return partition;
}

/// The boundary of a face region as one loop in boundary order (the region on its left), or
/// empty when the boundary is not a single simple loop.
std::vector<Index> region_loop(const Mesh& mesh, const std::vector<char>& in_region) {
  std::map<Index, Index> next;
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index o = mesh.opposite(c);
    if (!in_region[Mesh::face(c)] || (o != kInvalid && in_region[Mesh::face(o)])) continue;
    if (!next.emplace(mesh.vertex(Mesh::next(c)), mesh.vertex(Mesh::prev(c))).second) return {};
  }
  if (next.empty()) return {};
  std::vector<Index> loop{next.begin()->first};
  while (true) {
    const Index v = next.at(loop.back());
    if (v == loop.front()) break;
    loop.push_back(v);
    if (loop.size() > next.size()) return {};
  }
  return loop.size() == next.size() ? loop : std::vector<Index>{};
}

/// A loop near the plane coordinate[axis] = 0: the boundary of the faces whose centroid lies
/// above a small threshold, the first threshold that gives a simple loop.
std::vector<Index> loop_near_plane(const Mesh& mesh, int axis) {
  const std::span<const double> coordinate = axis == 0 ? mesh.x() : axis == 1 ? mesh.y() : mesh.z();
  for (double threshold = 0.0123; threshold < 0.5; threshold += 0.0171) {
    std::vector<char> in_region(mesh.num_faces());
    for (Index f = 0; f < mesh.num_faces(); ++f) {
      double centroid = 0;
      for (Index k = 0; k < 3; ++k) centroid += coordinate[mesh.vertex(3 * f + k)] / 3;
      in_region[f] = centroid > threshold;
    }
    std::vector<Index> loop = region_loop(mesh, in_region);
    if (!loop.empty()) return loop;
  }
  FAIL("no simple loop near the plane");
  return {};
}

std::vector<std::size_t> evenly_spaced(std::size_t length, std::size_t n) {
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < n; ++k) at.push_back(k * length / n);
  return at;
}

/// The patch's boundary vertices in boundary order with their parameter position (k, param).
struct BoundaryVertex {
  Index vertex;
  std::size_t k;
  double param;
};
std::vector<BoundaryVertex> boundary_walk(const BasePartition& partition, const BasePatch& patch) {
  std::vector<BoundaryVertex> walk;
  for (std::size_t k = 0; k < patch.corners.size(); ++k) {
    walk.push_back({partition.corner_vertex[patch.corners[k]], k, 0.0});
    const BaseSide& side = partition.sides[patch.sides[k]];
    const std::size_t m = side.vertices.size();
    for (std::size_t i = 1; i + 1 < m; ++i) {
      const std::size_t at = patch.side_forward[k] ? i : m - 1 - i;
      const double param = patch.side_forward[k] ? side.param[at] : 1 - side.param[at];
      walk.push_back({side.vertices[at], k, param});
    }
  }
  return walk;
}

double signed_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d u = b - a, v = c - a;
  return 0.5 * (u.x() * v.y() - u.y() * v.x());
}

/// Everything a valid embedding promises, patch by patch.
void require_valid_embedding(const Mesh& mesh, const BasePartition& partition,
                             const MeshEmbedding& embedding) {
  REQUIRE(embedding.patches.size() == partition.patches.size());
  REQUIRE(embedding.vertex_patch.size() == mesh.num_vertices());
  REQUIRE(embedding.vertex_uv.size() == mesh.num_vertices());
  for (std::size_t p = 0; p < partition.patches.size(); ++p) {
    INFO("patch " << p);
    const BasePatch& patch = partition.patches[p];
    const PatchEmbedding& e = embedding.patches[p];
    const std::size_t n = patch.corners.size();
    REQUIRE(e.corner_uv.size() == 3 * patch.faces.size());
    CHECK(e.flipped == 0);
    CHECK(e.min_area > 0);

    // Boundary: exactly the stated points, on the unit circle, in counter-clockwise order.
    const std::vector<BoundaryVertex> walk = boundary_walk(partition, patch);
    REQUIRE(e.boundary_vertices == walk.size());
    std::map<Index, Eigen::Vector2d> fixed;
    double polygon = 0;
    for (std::size_t i = 0; i < walk.size(); ++i) {
      const Eigen::Vector2d uv = expected_point(n, walk[i].k, walk[i].param);
      REQUIRE(same_bits(domain_uv(partition, embedding, walk[i].vertex, Index(p)), uv));
      REQUIRE(std::abs(uv.norm() - 1) < 1e-15);
      if (walk[i].param == 0) {
        const double angle = std::numbers::pi + 2 * std::numbers::pi * double(walk[i].k) / double(n);
        REQUIRE(same_bits(uv, Eigen::Vector2d(portable::cos(angle), portable::sin(angle))));
      }
      fixed[walk[i].vertex] = uv;
      const Eigen::Vector2d next =
          expected_point(n, walk[(i + 1) % walk.size()].k, walk[(i + 1) % walk.size()].param);
      polygon += 0.5 * (uv.x() * next.y() - uv.y() * next.x());
    }

    // Faces: positive, every corner at its vertex's point, covering the polygon once.
    double total = 0, smallest = std::numeric_limits<double>::infinity();
    std::set<Index> interior;
    for (std::size_t t = 0; t < patch.faces.size(); ++t) {
      for (Index k = 0; k < 3; ++k) {
        const Index v = mesh.vertex(3 * patch.faces[t] + k);
        const Eigen::Vector2d& uv = e.corner_uv[3 * t + k];
        if (const auto it = fixed.find(v); it != fixed.end()) {
          REQUIRE(same_bits(uv, it->second));
        } else {
          interior.insert(v);
          REQUIRE(embedding.vertex_patch[v] == p);
          REQUIRE(same_bits(uv, embedding.vertex_uv[v]));
          REQUIRE(uv.norm() < 1);
        }
      }
      const double area = signed_area(e.corner_uv[3 * t], e.corner_uv[3 * t + 1], e.corner_uv[3 * t + 2]);
      total += area;
      smallest = std::min(smallest, area);
    }
    CHECK(e.min_area == smallest);
    REQUIRE(e.interior_vertices == interior.size());
    CHECK(std::abs(total - polygon) <= 1e-9 * polygon);
  }
  // Every vertex has a home patch, the lowest-numbered one touching it.
  std::vector<Index> lowest(mesh.num_vertices(), kInvalid);
  for (std::size_t p = partition.patches.size(); p-- > 0;)
    for (const Index f : partition.patches[p].faces)
      for (Index k = 0; k < 3; ++k) lowest[mesh.vertex(3 * f + k)] = Index(p);
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    REQUIRE(embedding.vertex_patch[v] == lowest[v]);
    REQUIRE(same_bits(embedding.vertex_uv[v], domain_uv(partition, embedding, v, lowest[v])));
  }
}

struct Case {
  Mesh mesh;
  BasePartition partition;
};

Case sphere_case(int subdivisions, std::size_t corners, int axis = 2, double stretch_x = 1) {
  Case c{make_sphere(subdivisions), {}};
  for (double& x : c.mesh.x()) x *= stretch_x;
  c.mesh.build_corner_table();
  const std::vector<Index> loop = loop_near_plane(c.mesh, axis);
  c.partition = partition_along_loop(c.mesh, loop, evenly_spaced(loop.size(), corners));
  return c;
}

/// Largest |sum_j w_ij (x_i - x_j)| over the interior vertices of patch p, relative to
/// sum_j w_ij, with the documented weights recomputed here: (cot alpha + cot beta) / 2 at least
/// kCotangentWeightFloor times the mean over the patch's edges (a boundary edge has one half).
double tutte_residual(const Mesh& mesh, const BasePartition& partition, const MeshEmbedding& embedding,
                      Index p) {
  const BasePatch& patch = partition.patches[p];
  std::map<std::pair<Index, Index>, double> weight;
  for (const Index f : patch.faces)
    for (Index k = 0; k < 3; ++k) {
      const Index c = 3 * f + k;
      const Eigen::Vector3d at = mesh.position(mesh.vertex(c));
      const Eigen::Vector3d u = mesh.position(mesh.vertex(Mesh::next(c))) - at;
      const Eigen::Vector3d v = mesh.position(mesh.vertex(Mesh::prev(c))) - at;
      const Index a = mesh.vertex(Mesh::next(c)), b = mesh.vertex(Mesh::prev(c));
      weight[{std::min(a, b), std::max(a, b)}] += 0.5 * u.dot(v) / u.cross(v).norm();
    }
  double mean = 0;
  for (const auto& [edge, w] : weight) mean += w;
  mean /= double(weight.size());
  std::map<Index, std::pair<Eigen::Vector2d, double>> sums;  // vertex -> (sum w (x_i - x_j), sum w)
  for (const auto& [edge, raw] : weight) {
    const double w = std::max(raw, kCotangentWeightFloor * mean);
    for (const auto& [i, j] : {edge, std::pair{edge.second, edge.first}}) {
      if (embedding.vertex_patch[i] != p || partition.vertex_corner[i] != kInvalid ||
          partition.vertex_side[i] != kInvalid)
        continue;
      auto& [sum, total] = sums.try_emplace(i, Eigen::Vector2d::Zero(), 0.0).first->second;
      sum += w * (domain_uv(partition, embedding, i, p) - domain_uv(partition, embedding, j, p));
      total += w;
    }
  }
  double worst = 0;
  for (const auto& [i, s] : sums) worst = std::max(worst, s.first.norm() / s.second);
  return worst;
}

/// A closed "dumbbell tent": two 8 x 8 squares of grid cells joined by a corridor one cell wide
/// and four long (z = 0, counter-clockwise from +z), closed below by a cone from one apex over the
/// outline. The corridor has no interior vertex, so the top's interior is two components of 49
/// vertices. The first `top_faces` faces are the top.
struct DumbbellTent {
  Mesh mesh;
  Index top_faces = 0;
  std::vector<Index> outline;  ///< the top's boundary loop, top on its left
};

DumbbellTent dumbbell_tent() {
  const auto in_shape = [](int i, int j) {
    return j >= 0 && j < 8 && ((i >= 0 && i < 8) || (i >= 12 && i < 20) || (i >= 8 && i < 12 && j == 3));
  };
  std::map<std::pair<int, int>, Index> id;
  std::vector<double> p;
  std::vector<Index> t;
  const auto vertex = [&](int i, int j) {
    const auto [it, fresh] = id.try_emplace({i, j}, Index(p.size() / 3));
    if (fresh) p.insert(p.end(), {double(i), double(j), 0.0});
    return it->second;
  };
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 8; ++j)
      if (in_shape(i, j)) {
        const Index a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1), d = vertex(i, j + 1);
        t.insert(t.end(), {a, b, c, a, c, d});
      }
  DumbbellTent tent;
  tent.top_faces = Index(t.size() / 3);
  Mesh top(p, t);
  top.build_corner_table();
  tent.outline = region_loop(top, std::vector<char>(tent.top_faces, 1));
  REQUIRE(!tent.outline.empty());
  const Index apex = Index(p.size() / 3);
  p.insert(p.end(), {10.0, 4.0, -3.0});
  for (std::size_t k = 0; k < tent.outline.size(); ++k)
    t.insert(t.end(), {tent.outline[(k + 1) % tent.outline.size()], tent.outline[k], apex});
  tent.mesh = Mesh(p, t);
  tent.mesh.build_corner_table();
  return tent;
}

}  // namespace

TEST_CASE("patch_boundary_point puts corner k at pi + 2 pi k / n, sides between", "[patch_embedding]") {
  for (std::size_t n : {1, 2, 3, 4, 7}) {
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d corner = patch_boundary_point(n, k, 0);
      const double angle = std::numbers::pi + 2 * std::numbers::pi * double(k) / double(n);
      REQUIRE(same_bits(corner, Eigen::Vector2d(portable::cos(angle), portable::sin(angle))));
      // The end of side k is the next corner; parameters run counter-clockwise.
      REQUIRE((patch_boundary_point(n, k, 1) - patch_boundary_point(n, (k + 1) % n, 0)).norm() < 1e-15);
      const Eigen::Vector2d mid = patch_boundary_point(n, k, 0.5);
      REQUIRE(std::abs(mid.norm() - 1) < 1e-15);
      if (n > 1) REQUIRE(corner.x() * mid.y() - corner.y() * mid.x() > 0);
    }
  }
  CHECK(patch_boundary_point(4, 0, 0).x() == -1.0);
  CHECK(patch_boundary_point(4, 1, 0).y() == -1.0);
  CHECK(patch_boundary_point(4, 2, 0).x() == 1.0);
  CHECK(patch_boundary_point(4, 3, 0).y() == 1.0);
}

TEST_CASE("octahedron cut at its equator: two patches around one interior vertex each", "[patch_embedding]") {
  Mesh mesh = test::octahedron();
  mesh.build_corner_table();
  const std::vector<Index> equator = {0, 1, 2, 3};
  SECTION("four corners: every side a single edge") {
    const std::vector<std::size_t> at = {0, 1, 2, 3};
    const BasePartition partition = partition_along_loop(mesh, equator, at);
    REQUIRE(partition.patches[0].faces == std::vector<Index>{0, 1, 2, 3});
    const MeshEmbedding embedding = embed_patches(mesh, partition);
    require_valid_embedding(mesh, partition, embedding);
    // By symmetry the poles go to the centre of the square.
    CHECK(embedding.vertex_uv[4].norm() < 1e-15);
    CHECK(embedding.vertex_uv[5].norm() < 1e-15);
    CHECK(embedding.patches[0].interior_vertices == 1);
    CHECK(embedding.patches[0].boundary_vertices == 4);
    CHECK(embedding.patches[0].weights == PatchWeights::kCotangent);
  }
  SECTION("two corners: a side vertex has mirrored points in the two patches") {
    const std::vector<std::size_t> at = {0, 2};
    const BasePartition partition = partition_along_loop(mesh, equator, at);
    const MeshEmbedding embedding = embed_patches(mesh, partition);
    require_valid_embedding(mesh, partition, embedding);
    // Vertex 1 is halfway along side 0. Patch 0 runs side 0 forwards as its side 0: angle
    // pi + 2 pi (0 + 0.5) / 2 = 3 pi / 2. Patch 1 runs it backwards as its side 1, param 0.5:
    // angle pi + 2 pi (1 + 0.5) / 2 = 5 pi / 2.
    REQUIRE(partition.vertex_side[1] == 0);
    REQUIRE(partition.vertex_param[1] == 0.5);
    const Eigen::Vector2d in0 = domain_uv(partition, embedding, 1, 0),
                          in1 = domain_uv(partition, embedding, 1, 1);
    CHECK(std::abs(in0.x()) < 1e-15);
    CHECK(in0.y() == Approx(-1).epsilon(1e-15));
    CHECK(std::abs(in1.x()) < 1e-15);
    CHECK(in1.y() == Approx(1).epsilon(1e-15));
    CHECK(embedding.vertex_patch[1] == 0);
    CHECK(same_bits(embedding.vertex_uv[1], in0));
    // Corners are shared: same point in both patches (both lists start at corner 0).
    CHECK(same_bits(domain_uv(partition, embedding, 0, 0), domain_uv(partition, embedding, 0, 1)));
    CHECK(same_bits(domain_uv(partition, embedding, 2, 0), domain_uv(partition, embedding, 2, 1)));
  }
}

TEST_CASE("a patch without interior vertices is all boundary", "[patch_embedding]") {
  SECTION("tetrahedron cut around one face") {
    Mesh mesh = test::tetrahedron();
    mesh.build_corner_table();
    const std::vector<Index> loop = {0, 1, 2};
    const std::vector<std::size_t> at = {0, 1, 2};
    const BasePartition partition = partition_along_loop(mesh, loop, at);
    REQUIRE(partition.patches[1].faces == std::vector<Index>{0});
    const MeshEmbedding embedding = embed_patches(mesh, partition);
    require_valid_embedding(mesh, partition, embedding);
    CHECK(embedding.patches[1].interior_vertices == 0);
    CHECK(embedding.patches[0].interior_vertices == 1);
  }
  SECTION("octahedron cut around one face, with a side vertex") {
    Mesh mesh = test::octahedron();
    mesh.build_corner_table();
    // Face 0 is (0, 1, 4): the loop 0 -> 1 -> 4 has it on its left.
    const std::vector<Index> loop = {0, 1, 4};
    const std::vector<std::size_t> at = {0, 1};
    const BasePartition partition = partition_along_loop(mesh, loop, at);
    REQUIRE(partition.patches[0].faces == std::vector<Index>{0});
    const MeshEmbedding embedding = embed_patches(mesh, partition);
    require_valid_embedding(mesh, partition, embedding);
    CHECK(embedding.patches[0].interior_vertices == 0);
    CHECK(embedding.patches[1].interior_vertices == 3);
  }
}

TEST_CASE("a patch whose interior falls apart into components", "[patch_embedding]") {
  const DumbbellTent tent = dumbbell_tent();
  const BasePartition partition =
      partition_along_loop(tent.mesh, tent.outline, evenly_spaced(tent.outline.size(), 5));
  REQUIRE(partition.patches[0].faces.size() == tent.top_faces);
  const MeshEmbedding embedding = embed_patches(tent.mesh, partition);
  require_valid_embedding(tent.mesh, partition, embedding);
  CHECK(embedding.patches[0].interior_vertices == 2 * 49);
  CHECK(embedding.patches[1].interior_vertices == 1);
  for (Index p = 0; p < 2; ++p) CHECK(tutte_residual(tent.mesh, partition, embedding, p) < 1e-12);
}

TEST_CASE("icosphere cut near its equator", "[patch_embedding]") {
  for (std::size_t corners : {3, 4, 6}) {
    INFO(corners << " corners");
    const Case c = sphere_case(4, corners);
    const MeshEmbedding embedding = embed_patches(c.mesh, c.partition);
    require_valid_embedding(c.mesh, c.partition, embedding);
    for (const PatchEmbedding& e : embedding.patches) CHECK(e.weights == PatchWeights::kCotangent);
    CHECK(embedding.patches[0].interior_vertices + embedding.patches[1].interior_vertices +
              embedding.patches[0].boundary_vertices ==
          c.mesh.num_vertices());
  }
}

TEST_CASE("a long capsule (icosphere stretched 10x) compresses but does not fold", "[patch_embedding]") {
  SECTION("cut across the long axis: two long cups") {
    const Case c = sphere_case(4, 4, 0, 10.0);
    const MeshEmbedding embedding = embed_patches(c.mesh, c.partition);
    require_valid_embedding(c.mesh, c.partition, embedding);
    // The far ends of the cups are squeezed towards a point: the smallest face has well under a
    // hundredth of the mean domain area (measured: 0.006).
    for (std::size_t p = 0; p < 2; ++p)
      CHECK(embedding.patches[p].min_area <
            0.01 * std::numbers::pi / double(c.partition.patches[p].faces.size()));
  }
  SECTION("cut along the long axis: two long half shells") {
    const Case c = sphere_case(4, 4, 2, 10.0);
    require_valid_embedding(c.mesh, c.partition, embed_patches(c.mesh, c.partition));
  }
}

TEST_CASE("interior points solve the Tutte equations with the documented weights", "[patch_embedding]") {
  for (const Case& c : {sphere_case(4, 4), sphere_case(4, 4, 0, 10.0), sphere_case(5, 3, 1)}) {
    const MeshEmbedding embedding = embed_patches(c.mesh, c.partition);
    for (Index p = 0; p < 2; ++p) {
      REQUIRE(embedding.patches[p].weights == PatchWeights::kCotangent);
      CHECK(tutte_residual(c.mesh, c.partition, embedding, p) < 1e-12);
    }
  }
}

TEST_CASE("mean-value weights give a valid embedding too", "[patch_embedding]") {
  const Case sphere = sphere_case(3, 4);
  const MeshEmbedding a = embed_patches(sphere.mesh, sphere.partition, PatchWeights::kMeanValue);
  require_valid_embedding(sphere.mesh, sphere.partition, a);
  for (const PatchEmbedding& e : a.patches) CHECK(e.weights == PatchWeights::kMeanValue);
  const Case capsule = sphere_case(3, 4, 0, 10.0);
  require_valid_embedding(capsule.mesh, capsule.partition,
                          embed_patches(capsule.mesh, capsule.partition, PatchWeights::kMeanValue));
  // The same boundary whatever the weights; the interior differs.
  const MeshEmbedding b = embed_patches(sphere.mesh, sphere.partition);
  bool interior_differs = false;
  for (Index v = 0; v < sphere.mesh.num_vertices(); ++v) {
    if (sphere.partition.vertex_corner[v] != kInvalid || sphere.partition.vertex_side[v] != kInvalid)
      REQUIRE(same_bits(a.vertex_uv[v], b.vertex_uv[v]));
    else
      interior_differs |= (a.vertex_uv[v] - b.vertex_uv[v]).norm() > 1e-6;
  }
  CHECK(interior_differs);
}

TEST_CASE("identical side parameters give bit-identical boundary points on different meshes",
          "[patch_embedding]") {
  // Mesh b: the same sphere with every vertex off the loop moved and some faces split. The loop's
  // vertices keep their positions, so arc-length parameters agree bit for bit.
  Case a = sphere_case(3, 4);
  Mesh mesh_b = a.mesh;
  const std::vector<Index> loop = loop_near_plane(a.mesh, 2);
  std::vector<char> on_loop(mesh_b.num_vertices(), 0);
  for (Index v : loop) on_loop[v] = 1;
  for (Index v = 0; v < mesh_b.num_vertices(); ++v)
    if (!on_loop[v]) mesh_b.set_position(v, mesh_b.position(v) * (1.2 + 0.3 * std::sin(7.0 * v)));
  for (Index f = 0; f < mesh_b.num_faces(); f += 7) mesh_b.split_face(f, 0.2, 0.3, 0.5);
  const BasePartition partition_b = partition_along_loop(mesh_b, loop, evenly_spaced(loop.size(), 4));
  for (std::size_t s = 0; s < a.partition.sides.size(); ++s) {
    REQUIRE(a.partition.sides[s].vertices == partition_b.sides[s].vertices);
    for (std::size_t i = 0; i < a.partition.sides[s].param.size(); ++i)
      REQUIRE(same_bits(a.partition.sides[s].param[i], partition_b.sides[s].param[i]));
  }
  REQUIRE(mesh_b.num_faces() > a.mesh.num_faces());
  const MeshEmbedding ea = embed_patches(a.mesh, a.partition), eb = embed_patches(mesh_b, partition_b);
  require_valid_embedding(mesh_b, partition_b, eb);
  for (Index p = 0; p < 2; ++p)
    for (const BoundaryVertex& b : boundary_walk(a.partition, a.partition.patches[p]))
      REQUIRE(same_bits(domain_uv(a.partition, ea, b.vertex, p), domain_uv(partition_b, eb, b.vertex, p)));
  for (Index v : loop) REQUIRE(same_bits(ea.vertex_uv[v], eb.vertex_uv[v]));
}

TEST_CASE("side vertices sit at the same parameter, mirrored, in the two patches", "[patch_embedding]") {
  const Case c = sphere_case(3, 4);
  const MeshEmbedding embedding = embed_patches(c.mesh, c.partition);
  std::size_t checked = 0;
  for (Index v = 0; v < c.mesh.num_vertices(); ++v) {
    const Index s = c.partition.vertex_side[v];
    if (s == kInvalid) continue;
    const double p = c.partition.vertex_param[v];
    // Patch 0 runs side s forwards as its side s; patch 1 backwards as its side 3 - s.
    const Eigen::Vector2d in0 = domain_uv(c.partition, embedding, v, 0),
                          in1 = domain_uv(c.partition, embedding, v, 1);
    REQUIRE(same_bits(in0, expected_point(4, s, p)));
    REQUIRE(same_bits(in1, expected_point(4, 3 - s, 1 - p)));
    // Reversing the direction reflects the circle in the u axis (see the two angles above).
    REQUIRE(std::abs(in0.x() - in1.x()) < 1e-14);
    REQUIRE(std::abs(in0.y() + in1.y()) < 1e-14);
    REQUIRE(std::abs(in0.y()) > 1e-3);  // so the two points do differ
    ++checked;
  }
  CHECK(checked > 20);
}

TEST_CASE("embed_patches is deterministic whatever the thread count", "[patch_embedding]") {
  const Case c = sphere_case(4, 4);
  const MeshEmbedding a = embed_patches(c.mesh, c.partition);
  MeshEmbedding b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = embed_patches(c.mesh, c.partition);
  }
  REQUIRE(a.vertex_patch == b.vertex_patch);
  for (Index v = 0; v < c.mesh.num_vertices(); ++v) REQUIRE(same_bits(a.vertex_uv[v], b.vertex_uv[v]));
  for (std::size_t p = 0; p < a.patches.size(); ++p) {
    REQUIRE(a.patches[p].corner_uv.size() == b.patches[p].corner_uv.size());
    for (std::size_t i = 0; i < a.patches[p].corner_uv.size(); ++i)
      REQUIRE(same_bits(a.patches[p].corner_uv[i], b.patches[p].corner_uv[i]));
    REQUIRE(same_bits(a.patches[p].min_area, b.patches[p].min_area));
  }
}

TEST_CASE("embed_patches refuses a patch that is not a disk bounded by its sides", "[patch_embedding]") {
  SECTION("a face moved across the equator") {
    Mesh mesh = test::octahedron();
    mesh.build_corner_table();
    const std::vector<Index> equator = {0, 1, 2, 3};
    const std::vector<std::size_t> at = {0, 1, 2, 3};
    BasePartition partition = partition_along_loop(mesh, equator, at);
    // Face 4 (1, 0, 5) joins patch 0: the bottom pole is now on patch 0's boundary, on no side.
    partition.face_patch[4] = 0;
    partition.patches[0].faces.push_back(4);
    std::erase(partition.patches[1].faces, Index(4));
    REQUIRE_THROWS_WITH(
        embed_patches(mesh, partition),
        Catch::StartsWith("patch 0 is not bounded by its sides") && Catch::Contains("vertex 5"));
  }
  SECTION("an annulus") {
    // A grid torus cut at two meridians: two annuli, Euler characteristic 0.
    Mesh mesh = test::grid_torus(8, 4);
    mesh.build_corner_table();
    BasePartition partition;
    partition.corner_vertex = {0, 4 * 4};
    for (Index i : {0u, 4u}) {
      BaseSide side;
      side.from = side.to = i / 4;
      for (Index j = 0; j <= 4; ++j) {
        side.vertices.push_back(i * 4 + j % 4);
        side.param.push_back(j / 4.0);
      }
      partition.sides.push_back(side);
    }
    partition.vertex_corner.assign(mesh.num_vertices(), kInvalid);
    partition.vertex_side.assign(mesh.num_vertices(), kInvalid);
    partition.vertex_param.assign(mesh.num_vertices(), 0);
    for (Index s = 0; s < 2; ++s) {
      partition.vertex_corner[partition.corner_vertex[s]] = s;
      for (Index j = 1; j < 4; ++j) {
        partition.vertex_side[partition.sides[s].vertices[j]] = s;
        partition.vertex_param[partition.sides[s].vertices[j]] = partition.sides[s].param[j];
      }
    }
    partition.patches.resize(2);
    partition.face_patch.resize(mesh.num_faces());
    for (Index f = 0; f < mesh.num_faces(); ++f) {
      // grid_torus emits 2 faces per quad, quad (i, j) at i * nv + j.
      const Index p = (f / 2) / 4 < 4 ? 0 : 1;
      partition.face_patch[f] = p;
      partition.patches[p].faces.push_back(f);
    }
    for (BasePatch& patch : partition.patches) {
      patch.corners = {0, 1};
      patch.sides = {0, 1};
      patch.side_forward = {1, 1};
    }
    REQUIRE_THROWS_WITH(embed_patches(mesh, partition),
                        "patch 0 is not a disk: its faces have Euler characteristic 0 (a disk has 1)");
  }
}

TEST_CASE("symmetric_dirichlet", "[patch_embedding]") {
  const Eigen::Vector3d a(0.3, -0.2, 1.1), b(1.7, 0.4, 0.9), c(0.1, 1.3, -0.5);
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d shift(5, -3, 2);
  const auto moved = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return rotation * p + shift; };
  SECTION("4 for rigid motions") {
    CHECK(symmetric_dirichlet(a, b, c, a, b, c) == Approx(4).epsilon(1e-14));
    CHECK(symmetric_dirichlet(a, b, c, moved(a), moved(b), moved(c)) == Approx(4).epsilon(1e-12));
  }
  SECTION("above 4 for stretches, by hand") {
    const Eigen::Vector3d o(0, 0, 0), x(1, 0, 0), y(0, 1, 0);
    // J = diag(2, 1): |J|^2 = 5, |J^-1|^2 = 1/4 + 1.
    CHECK(symmetric_dirichlet(o, x, y, o, 2 * x, y) == Approx(6.25).epsilon(1e-15));
    // A shear J = [1 1; 0 1]: |J|^2 = 3 and |J^-1|^2 = 3.
    CHECK(symmetric_dirichlet(o, x, y, o, x, x + y) == Approx(6).epsilon(1e-15));
    // Uniform scale s: 2 s^2 + 2 / s^2.
    CHECK(symmetric_dirichlet(a, b, c, 3 * a, 3 * b, 3 * c) == Approx(18 + 2.0 / 9).epsilon(1e-13));
  }
  SECTION("a general planar pair against J = E1 E0^-1, wherever the triangles are placed") {
    const Eigen::Vector2d p0(0.1, 0.2), q0(1.3, -0.1), r0(0.4, 0.9);
    const Eigen::Vector2d p1(-0.5, 0.3), q1(0.8, 0.6), r1(-0.2, 1.9);
    Eigen::Matrix2d e0, e1;
    e0 << q0 - p0, r0 - p0;
    e1 << q1 - p1, r1 - p1;
    const Eigen::Matrix2d j = e1 * e0.inverse();
    const double expected = j.squaredNorm() + j.inverse().squaredNorm();
    REQUIRE(expected > 4);
    const auto lift = [](const Eigen::Vector2d& p) { return Eigen::Vector3d(p.x(), p.y(), 0); };
    CHECK(symmetric_dirichlet(lift(p0), lift(q0), lift(r0), lift(p1), lift(q1), lift(r1)) ==
          Approx(expected).epsilon(1e-13));
    // Moving either triangle rigidly in space, or scaling both together, changes nothing.
    CHECK(symmetric_dirichlet(moved(lift(p0)), moved(lift(q0)), moved(lift(r0)), lift(p1), lift(q1),
                              lift(r1)) == Approx(expected).epsilon(1e-12));
    CHECK(symmetric_dirichlet(1e3 * lift(p0), 1e3 * lift(q0), 1e3 * lift(r0), 1e3 * moved(lift(p1)),
                              1e3 * moved(lift(q1)),
                              1e3 * moved(lift(r1))) == Approx(expected).epsilon(1e-12));
    // The other direction is the inverse map: the same energy.
    CHECK(symmetric_dirichlet(lift(p1), lift(q1), lift(r1), lift(p0), lift(q0), lift(r0)) ==
          Approx(expected).epsilon(1e-13));
  }
  SECTION("infinite for a degenerate triangle") {
    const Eigen::Vector3d o(0, 0, 0), d(1, 1, 1), m(2, 2, 2);  // exactly collinear
    CHECK(symmetric_dirichlet(o, d, m, a, b, c) == std::numeric_limits<double>::infinity());
    CHECK(symmetric_dirichlet(a, b, c, o, m, d) == std::numeric_limits<double>::infinity());
    CHECK(symmetric_dirichlet(a, a, c, a, b, c) == std::numeric_limits<double>::infinity());
  }
}

/// optimize_embedding on a copy of the Tutte embedding: valid, the boundary where it was (bit for
/// bit), every patch's energy lowered.
MeshEmbedding optimized_copy(const Case& c, const MeshEmbedding& tutte) {
  MeshEmbedding optimized = tutte;
  EmbeddingOptimizationOptions every_patch;
  every_patch.run_above = 0;  // also the nearly isometric ones the default leaves alone
  optimize_embedding(c.mesh, c.partition, optimized, every_patch);
  require_valid_embedding(c.mesh, c.partition, optimized);
  for (std::size_t p = 0; p < tutte.patches.size(); ++p) {
    INFO("patch " << p);
    const PatchEmbedding &before = tutte.patches[p], &after = optimized.patches[p];
    for (std::size_t i = 0; i < before.corner_uv.size(); ++i) {
      const Index v = c.mesh.vertex(3 * c.partition.patches[p].faces[i / 3] + Index(i % 3));
      if (c.partition.vertex_corner[v] != kInvalid || c.partition.vertex_side[v] != kInvalid)
        REQUIRE(same_bits(before.corner_uv[i], after.corner_uv[i]));
    }
    CHECK(after.tutte_energy > 4);
    CHECK(after.energy < after.tutte_energy);
    CHECK(after.energy >= 4);
  }
  return optimized;
}

/// An icosphere whose cap above z = 0.5 is stretched 8 times along z: a finger about 4 long on
/// a unit ball, cut near its equator. A harmonic map shrinks the finger towards its tip by about
/// exp(2 pi length / circumference).
Case finger_case() {
  Case c{make_sphere(4), {}};
  for (double& z : c.mesh.z())
    if (z > 0.5) z = 0.5 + 8 * (z - 0.5);
  c.mesh.build_corner_table();
  const std::vector<Index> loop = loop_near_plane(c.mesh, 2);
  c.partition = partition_along_loop(c.mesh, loop, evenly_spaced(loop.size(), 4));
  return c;
}

TEST_CASE("optimize_embedding undoes a protrusion's compression, bijectively",
          "[patch_embedding][embedding_optimization]") {
  const Case c = finger_case();
  const MeshEmbedding tutte = embed_patches(c.mesh, c.partition);
  const MeshEmbedding optimized = optimized_copy(c, tutte);
  // The patch holding the finger: the one the Tutte map distorts most.
  const std::size_t p = optimized.patches[0].tutte_energy > optimized.patches[1].tutte_energy ? 0 : 1;
  const PatchEmbedding& e = optimized.patches[p];
  CAPTURE(p, e.tutte_energy, e.energy, tutte.patches[p].min_area, e.min_area);
  // Measured: 25.3 -> 7.7, the smallest face 6.3 times larger.
  CHECK(e.energy < e.tutte_energy / 3);
  CHECK(e.energy < 9);
  CHECK(e.min_area > 4 * tutte.patches[p].min_area);
}

TEST_CASE("optimize_embedding lowers the distortion of capsules and spheres too",
          "[patch_embedding][embedding_optimization]") {
  // A capsule cup has ten times the area of its rim's disk: with the rim fixed on the circle much
  // of its distortion is the boundary's, which no interior motion removes.
  for (const Case& c : {sphere_case(4, 4, 0, 10.0), sphere_case(4, 4, 2, 10.0), sphere_case(4, 3, 1)}) {
    const MeshEmbedding optimized = optimized_copy(c, embed_patches(c.mesh, c.partition));
    for (const PatchEmbedding& e : optimized.patches) {
      CAPTURE(e.tutte_energy, e.energy);
      CHECK(e.energy - 4 < 0.9 * (e.tutte_energy - 4));
    }
  }
  // By default a patch this close to an isometry (measured 4.33 and 4.36) is left as it is.
  const Case sphere = sphere_case(4, 3, 1);
  const MeshEmbedding tutte = embed_patches(sphere.mesh, sphere.partition);
  MeshEmbedding kept = tutte;
  optimize_embedding(sphere.mesh, sphere.partition, kept);
  for (std::size_t p = 0; p < 2; ++p) {
    const PatchEmbedding& e = kept.patches[p];
    CHECK(e.tutte_energy < EmbeddingOptimizationOptions{}.run_above);
    CHECK(e.energy == e.tutte_energy);
    CHECK(e.optimization_iterations == 0);
    for (std::size_t i = 0; i < e.corner_uv.size(); ++i)
      REQUIRE(same_bits(e.corner_uv[i], tutte.patches[p].corner_uv[i]));
  }
}

TEST_CASE("optimize_embedding is deterministic whatever the thread count",
          "[patch_embedding][embedding_optimization]") {
  const Case c = sphere_case(4, 4, 0, 4.0);
  MeshEmbedding a = embed_patches(c.mesh, c.partition), b = a;
  EmbeddingOptimizationOptions every_patch;
  every_patch.run_above = 0;
  optimize_embedding(c.mesh, c.partition, a, every_patch);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    optimize_embedding(c.mesh, c.partition, b, every_patch);
  }
  CHECK(a.patches[0].optimization_iterations > 0);
  for (Index v = 0; v < c.mesh.num_vertices(); ++v) REQUIRE(same_bits(a.vertex_uv[v], b.vertex_uv[v]));
  for (std::size_t p = 0; p < a.patches.size(); ++p) {
    for (std::size_t i = 0; i < a.patches[p].corner_uv.size(); ++i)
      REQUIRE(same_bits(a.patches[p].corner_uv[i], b.patches[p].corner_uv[i]));
    REQUIRE(same_bits(a.patches[p].energy, b.patches[p].energy));
  }
}

TEST_CASE("degenerate 3-D triangles get a finite energy and the embedding stays bijective",
          "[patch_embedding][embedding_optimization]") {
  Case c = sphere_case(4, 4);
  // Two faces of patch 0 whose corners are all interior, sharing no vertex: one made flat (a corner
  // moved onto another: no height over its longest edge), one shrunk to a point (all three
  // corners at one place: the equilateral fallback).
  const auto interior = [&](Index v) {
    return c.partition.vertex_corner[v] == kInvalid && c.partition.vertex_side[v] == kInvalid;
  };
  std::vector<Index> chosen;
  std::set<Index> used;
  for (const Index f : c.partition.patches[0].faces) {
    bool ok = true;
    for (Index k = 0; k < 3; ++k)
      ok = ok && interior(c.mesh.vertex(3 * f + k)) && !used.count(c.mesh.vertex(3 * f + k));
    if (!ok) continue;
    // Keep the two faces apart: no shared neighbours either.
    for (Index k = 0; k < 3; ++k) {
      const Index v = c.mesh.vertex(3 * f + k);
      Index corner = c.mesh.vertex_corner(v);
      const Index first = corner;
      do {
        used.insert(c.mesh.vertex(Mesh::next(corner)));
        corner = c.mesh.swing_next(corner);
      } while (corner != first && corner != kInvalid);
    }
    chosen.push_back(f);
    if (chosen.size() == 2) break;
  }
  REQUIRE(chosen.size() == 2);
  const Index flat = chosen[0], point = chosen[1];
  const auto corner = [&](Index f, Index k) { return c.mesh.vertex(3 * f + k); };
  c.mesh.set_position(corner(flat, 0), c.mesh.position(corner(flat, 2)));  // no height
  for (Index k = 1; k < 3; ++k) c.mesh.set_position(corner(point, k), c.mesh.position(corner(point, 0)));
  for (const Index f : {flat, point}) {
    const Eigen::Vector3d a = c.mesh.position(corner(f, 0)), b = c.mesh.position(corner(f, 1)),
                          d = c.mesh.position(corner(f, 2));
    REQUIRE((b - a).cross(d - a).norm() == 0);
  }
  const MeshEmbedding tutte = embed_patches(c.mesh, c.partition);
  require_valid_embedding(c.mesh, c.partition, tutte);
  const MeshEmbedding optimized = optimized_copy(c, tutte);
  const PatchEmbedding& e = optimized.patches[0];
  // The flat face and the point (whose neighbours' edges to it are now 0 long, so they
  // are flat too).
  CHECK(e.degenerate_faces >= 2);
  CHECK(std::isfinite(e.tutte_energy));
  CHECK(std::isfinite(e.energy));
  CHECK(optimized.patches[1].degenerate_faces == 0);
}

// Not part of the suite: `genusmap_tests "[patch_embedding_timing]"` prints the time of
// embedding spheres of about 80k and 330k faces and a 100k-face genus-0 plate, each split into two
// patches by a loop.
TEST_CASE("embedding time of large meshes", "[.][patch_embedding_timing]") {
  std::vector<Case> cases;
  for (int subdivisions : {6, 7}) cases.push_back(sphere_case(subdivisions, 4));
  {
    Case plate{make_genus_surface(0, 100'000), {}};
    plate.mesh.build_corner_table();
    const std::vector<Index> loop = loop_near_plane(plate.mesh, 2);
    plate.partition = partition_along_loop(plate.mesh, loop, evenly_spaced(loop.size(), 4));
    cases.push_back(std::move(plate));
  }
  for (const Case& c : cases) {
    std::vector<double> seconds, cpu, serial;
    for (int run = 0; run < 7; ++run) {
      const std::clock_t start = std::clock();
      seconds.push_back(embed_patches(c.mesh, c.partition).seconds);
      cpu.push_back(double(std::clock() - start) / CLOCKS_PER_SEC);
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      serial.push_back(embed_patches(c.mesh, c.partition).seconds);
    }
    for (auto* v : {&seconds, &cpu, &serial}) std::sort(v->begin(), v->end());
    const MeshEmbedding e = embed_patches(c.mesh, c.partition);
    WARN(c.mesh.num_faces() << " faces, patches of " << e.patches[0].interior_vertices << " and "
                            << e.patches[1].interior_vertices << " interior vertices: wall best "
                            << seconds[0] * 1e3 << " ms, median " << seconds[3] * 1e3
                            << " ms; CPU of all threads, median " << cpu[3] * 1e3
                            << " ms; one thread, median " << serial[3] * 1e3 << " ms");
    CHECK(e.patches[0].flipped + e.patches[1].flipped == 0);
  }
}
