#include "genus_reduction.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <string>
#include <tuple>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "cotangent.h"
#include "disjoint_sets.h"
#include "errors.h"
#include "laplacian.h"
#include "parallel_tasks.h"
#include "portable_math.h"

namespace genusmap {

namespace {

std::string loop_name(std::size_t i) { return "loop " + std::to_string(i); }

// ---- Scaffold patches --------------------------------------------------------------------
//
// A patch is a disk of concentric rings: ring 0 is the cut loop (n vertices), each inner ring has
// 6 vertices fewer than the one outside it (a hexagonal piece of the triangular lattice, no angle
// below 24 degrees) until that would shrink it by more than kRingShrink, and a centre vertex
// closes it. Ring r is laid out on the unit disk at radius size_r / n; the Laplace solve below
// reproduces the layout for a round loop.

/// Lowest weight of a patch edge. Cotangent weights of the reference layout are negative on its
/// few non-Delaunay edges; a floor of about a tenth of an equilateral triangle's weight (cot 60
/// degrees = 0.58) keeps every weight positive, hence the maximum principle (the patch stays in
/// the convex hull of its loop), and costs little of the layout's shape.
constexpr double kMinEdgeWeight = 0.05;

/// Inner rings shrink by at most this factor: long loops get a patch of linear size (seed s.5:
/// "proportional in size to the number of vertices in the Jacobi loop", about 9 n faces) at the
/// price of radially stretched triangles, where the lattice rule alone would give n^2 / (2 pi).
constexpr double kRingShrink = 0.8;

/// Vertex counts of the rings from the loop (ring 0) inward; the centre is not listed. Small rings
/// lose 6 vertices each, as in a hexagonal piece of the triangular lattice.
std::vector<Index> ring_sizes(Index n) {
  std::vector<Index> sizes{n};
  if (n < 10) return sizes;  // a fan
  while (sizes.back() > 6) {
    const Index s = sizes.back();
    const Index next = std::min<Index>(s - 6, Index(std::lround(kRingShrink * s)));
    if (next < 3) break;
    sizes.push_back(next);
  }
  return sizes;
}

/// Triangulates the band between two rings listed counter-clockwise around the patch (seen from
/// the side the patch faces), the inner ring to the left of the outer one. Vertex j of a ring of
/// size m sits at parameter (j + shift / 2) / m around the circle; the band follows the merged
/// parameter order, so each triangle spans about one step of both rings. Appends a + b triangles.
void emit_band(std::span<const Index> outer, unsigned outer_shift, std::span<const Index> inner,
               unsigned inner_shift, std::vector<Index>& triangles) {
  const std::uint64_t a = outer.size(), b = inner.size();
  std::uint64_t i = 0, j = 0;
  while (i < a || j < b) {
    // Next parameters (2 i + 2 + shift) / (2 a) and (2 j + 2 + shift) / (2 b), compared exactly.
    const bool advance_outer =
        j == b || (i < a && (2 * i + 2 + outer_shift) * b <= (2 * j + 2 + inner_shift) * a);
    if (advance_outer) {
      triangles.insert(triangles.end(), {outer[i], outer[(i + 1) % a], inner[j % b]});
      ++i;
    } else {
      triangles.insert(triangles.end(), {outer[i % a], inner[(j + 1) % b], inner[j]});
      ++j;
    }
  }
}

/// The scaffold disk for a loop of n vertices: a FillPatch's triangles (indices below n are the
/// loop's vertices in boundary order, the interior vertices follow ring by ring from the outside
/// in, the centre last) and the reference layout on the unit disk, 2 per vertex.
struct ScaffoldTopology {
  Index loop_size = 0;
  Index interior = 0;
  std::vector<Index> triangles;
  std::vector<Eigen::Vector2d> disk;
};

ScaffoldTopology scaffold_topology(Index n) {
  const std::vector<Index> sizes = ring_sizes(n);
  const Index rings = Index(sizes.size());
  ScaffoldTopology topology;
  topology.loop_size = n;
  const auto on_circle = [](double radius, double turns) {
    const double angle = 2 * std::numbers::pi * turns;
    return Eigen::Vector2d(radius * portable::cos(angle), radius * portable::sin(angle));
  };
  // The patch's boundary must be the loop reversed (fill_boundary_loop's contract), so walking
  // the loop backwards is the patch's own counter-clockwise order.
  std::vector<Index> outer(n);
  topology.disk.resize(n);
  for (Index p = 0; p < n; ++p) {
    outer[p] = (n - p) % n;
    topology.disk[outer[p]] = on_circle(1.0, double(p) / n);
  }
  Index next = n;
  std::vector<Index> inner;
  for (Index r = 1; r < rings; ++r) {
    // Shifting every other ring by half a step staggers the rings like a triangular lattice.
    const unsigned shift = r % 2;
    inner.resize(sizes[r]);
    for (Index j = 0; j < sizes[r]; ++j) {
      inner[j] = next++;
      // Radius in proportion to the ring's size keeps the tangential spacing of every ring equal.
      topology.disk.push_back(on_circle(double(sizes[r]) / n, (j + 0.5 * shift) / sizes[r]));
    }
    emit_band(outer, 1 - shift, inner, shift, topology.triangles);
    outer.swap(inner);
  }
  const Index centre = next++;
  topology.disk.emplace_back(0.0, 0.0);
  for (std::size_t j = 0; j < outer.size(); ++j)
    topology.triangles.insert(topology.triangles.end(), {outer[j], outer[(j + 1) % outer.size()], centre});
  topology.interior = next - n;
  return topology;
}

/// Edge weights of the patch: the cotangent weights of its reference layout, at least
/// kMinEdgeWeight. Returns (a, b, weight) with a < b, one per edge, sorted.
std::vector<std::tuple<Index, Index, double>> scaffold_edge_weights(const ScaffoldTopology& topology) {
  std::vector<std::tuple<Index, Index, double>> halves;
  halves.reserve(topology.triangles.size());
  for (std::size_t t = 0; t < topology.triangles.size(); t += 3)
    for (std::size_t k = 0; k < 3; ++k) {
      const Index apex = topology.triangles[t + k];
      const Index a = topology.triangles[t + (k + 1) % 3], b = topology.triangles[t + (k + 2) % 3];
      const double cot = numeric::planar_cotangent(topology.disk[apex], topology.disk[a], topology.disk[b]);
      halves.emplace_back(std::min(a, b), std::max(a, b), 0.5 * cot);
    }
  std::sort(halves.begin(), halves.end());
  std::vector<std::tuple<Index, Index, double>> edges;
  for (const auto& [a, b, w] : halves) {
    if (!edges.empty() && std::get<0>(edges.back()) == a && std::get<1>(edges.back()) == b)
      std::get<2>(edges.back()) += w;
    else
      edges.emplace_back(a, b, w);
  }
  for (auto& edge : edges) std::get<2>(edge) = std::max(std::get<2>(edge), kMinEdgeWeight);
  return edges;
}

/// Interior positions of the patch (3 per interior vertex): the discrete Laplace equation with
/// the reference layout's weights and the loop fixed. For a round planar loop this reproduces
/// the reference layout up to the clamped weights; other loops get its smooth deformation.
std::vector<double> solve_scaffold_positions(const Mesh& mesh, std::span<const Index> boundary,
                                             const ScaffoldTopology& topology) {
  const Index n = topology.loop_size, m = topology.interior;
  Eigen::MatrixX3d rhs = Eigen::MatrixX3d::Zero(m, 3);
  const Eigen::SparseMatrix<double> laplacian = numeric::graph_dirichlet_laplacian(
      m, n, scaffold_edge_weights(topology),
      [&](Index row, Index v, double w) { rhs.row(row) += w * mesh.position(boundary[v]).transpose(); });
  // Symmetric, diagonally dominant and positive definite: every interior vertex is connected to
  // the fixed loop through positive weights.
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
  assert(solver.info() == Eigen::Success);
  const Eigen::MatrixX3d interior = solver.solve(rhs);
  std::vector<double> positions(3 * std::size_t(m));
  for (Index i = 0; i < m; ++i)
    for (int k = 0; k < 3; ++k) positions[3 * std::size_t(i) + k] = interior(i, k);
  return positions;
}

// ---- Input checks ------------------------------------------------------------------------

void require_closed(const Mesh& mesh) {
  for (Index c = 0; c < mesh.num_corners(); ++c)
    if (mesh.opposite(c) == kInvalid)
      throw TopologyError("genus reduction needs a closed mesh: edge (" +
                          std::to_string(mesh.vertex(Mesh::next(c))) + ", " +
                          std::to_string(mesh.vertex(Mesh::prev(c))) + ") is a boundary edge");
}

/// Vertices in range, and no vertex on two loops or twice on one: cut_along_loop() would catch a
/// repeat within one loop, but a vertex shared by two loops is cut twice without complaint.
void require_disjoint_loops(Index num_vertices, std::span<const std::vector<Index>> loops) {
  std::vector<Index> owner(num_vertices, kInvalid);
  for (std::size_t i = 0; i < loops.size(); ++i)
    for (Index v : loops[i]) {
      if (v >= num_vertices)
        throw TopologyError(loop_name(i) + ": vertex " + std::to_string(v) + " is out of range (" +
                            std::to_string(num_vertices) + " vertices)");
      if (owner[v] == Index(i))
        throw TopologyError(loop_name(i) + " visits vertex " + std::to_string(v) + " twice");
      if (owner[v] != kInvalid)
        throw TopologyError("loops " + std::to_string(owner[v]) + " and " + std::to_string(i) +
                            " share vertex " + std::to_string(v) + " (cut loops must be disjoint)");
      owner[v] = Index(i);
    }
}

using FaceSets = detail::DisjointSets;

struct Separation {
  Index loop = kInvalid;  ///< the first loop whose cut splits a component, or kInvalid
  Index components = 0;   ///< components after cutting loops 0..loop
  Index input_components = 0;
};

/// After every loop is cut: the first loop whose cut, after those of the loops before it, splits
/// a component of the input. `sides[i]` holds a face left and a face right of loop i. Re-gluing
/// the loops from the last one back undoes the cuts one by one, so one pass over the faces gives
/// the component count after each prefix of cuts (each side of a cut is connected through the
/// fans of its boundary vertices, so one pair of faces per loop re-glues it).

Separation first_separating_loop(const Mesh& cut, std::span<const std::array<Index, 2>> sides) {
  FaceSets sets(cut.num_faces());
  Index components = cut.num_faces();
  for (Index c = 0; c < cut.num_corners(); ++c) {
    const Index o = cut.opposite(c);
    if (o != kInvalid && c < o && sets.unite(Mesh::face(c), Mesh::face(o))) --components;
  }
  std::vector<Index> after_prefix(sides.size());
  for (std::size_t i = sides.size(); i-- > 0;) {
    after_prefix[i] = components;
    if (sets.unite(sides[i][0], sides[i][1])) --components;
  }
  Separation separation;
  separation.input_components = components;
  for (std::size_t i = 0; i < sides.size(); ++i)
    if (after_prefix[i] > components) {
      separation.loop = Index(i);
      separation.components = after_prefix[i];
      break;
    }
  return separation;
}

/// No loop vertex on a hole disk: the loop search keeps its paths off the disks, but a saddle it
/// starts from may lie on a rim.
void require_loops_off_holes(const Mesh& mesh, std::span<const std::vector<Index>> loops,
                             std::span<const HoleDisk> holes) {
  if (holes.empty()) return;
  std::vector<Index> hole_of(mesh.num_vertices(), kInvalid);
  for (std::size_t h = 0; h < holes.size(); ++h)
    for (Index f = holes[h].first_face; f < holes[h].first_face + holes[h].face_count; ++f)
      for (int k = 0; k < 3; ++k) hole_of[mesh.vertex(3 * f + k)] = Index(h);
  for (std::size_t i = 0; i < loops.size(); ++i)
    for (Index v : loops[i])
      if (hole_of[v] != kInvalid)
        throw TopologyError(loop_name(i) + " touches hole " + std::to_string(hole_of[v]) + " at vertex " +
                            std::to_string(v) + " (a tunnel's saddle lies on the rim of a hole)");
}

}  // namespace

ClosedHoles close_holes(const Mesh& mesh) {
  assert(mesh.has_corner_table());
  ClosedHoles result;
  result.mesh = mesh;
  result.input_vertices = mesh.num_vertices();
  result.input_faces = mesh.num_faces();
  // Numbered as `genusmap info` numbers holes (validate_mesh()): by their first boundary edge in
  // face order, so a landmark file's hole index names the same hole here.
  std::vector<std::vector<Index>> loops = mesh.boundary_loops();
  {
    std::vector<Index> loop_of(mesh.num_vertices(), kInvalid), first(loops.size(), kInvalid);
    for (std::size_t l = 0; l < loops.size(); ++l)
      for (const Index v : loops[l]) loop_of[v] = Index(l);
    for (Index c = 0; c < mesh.num_corners(); ++c)
      if (mesh.opposite(c) == kInvalid) {
        const Index l = loop_of[mesh.vertex(Mesh::next(c))];
        if (first[l] == kInvalid) first[l] = c;
      }
    std::vector<Index> order(loops.size());
    std::iota(order.begin(), order.end(), Index{0});
    std::sort(order.begin(), order.end(), [&](Index a, Index b) { return first[a] < first[b]; });
    std::vector<std::vector<Index>> sorted;
    sorted.reserve(loops.size());
    for (const Index l : order) sorted.push_back(std::move(loops[l]));
    loops = std::move(sorted);
  }
  std::vector<Mesh::FillPatch> fills(loops.size());
  detail::run_tasks(loops.size(), [&](std::size_t i) {
    ScaffoldTopology topology = scaffold_topology(Index(loops[i].size()));
    fills[i].interior_positions = solve_scaffold_positions(mesh, loops[i], topology);
    fills[i].triangles = std::move(topology.triangles);
  });
  Mesh& out = result.mesh;
  for (std::size_t i = 0; i < loops.size(); ++i) {
    HoleDisk disk;
    disk.first_face = out.fill_boundary_loop(loops[i], fills[i]);
    disk.face_count = out.num_faces() - disk.first_face;
    disk.centre = out.num_vertices() - 1;
    disk.boundary = loops[i];
    for (std::size_t j = 0; j < loops[i].size(); ++j)
      disk.length += (mesh.position(loops[i][j]) - mesh.position(loops[i][(j + 1) % loops[i].size()])).norm();
    result.holes.push_back(std::move(disk));
    fills[i] = {};
  }
  result.hole_face.assign(out.num_faces(), 0);
  std::fill(result.hole_face.begin() + result.input_faces, result.hole_face.end(), 1);
  return result;
}

GenusReduction reduce_genus(const Mesh& mesh, std::span<const std::vector<Index>> loops,
                            std::span<const HoleDisk> holes) {
  assert(mesh.has_corner_table());
  require_closed(mesh);
  const Index input_vertices = mesh.num_vertices(), input_faces = mesh.num_faces();
  require_disjoint_loops(input_vertices, loops);
  require_loops_off_holes(mesh, loops, holes);

  GenusReduction result;
  result.mesh = mesh;
  Mesh& out = result.mesh;
  const std::size_t k = loops.size();

  std::vector<Mesh::CutResult> cuts(k);
  std::vector<std::array<Index, 2>> sides(k);
  for (std::size_t i = 0; i < k; ++i) {
    try {
      cuts[i] = out.cut_along_loop(loops[i]);
    } catch (const TopologyError& e) {
      throw TopologyError(loop_name(i) + ": " + e.what());
    }
    // Faces keep their indices through later cuts, which only rename vertices.
    const auto& left = cuts[i].left;
    const auto& right = cuts[i].right;
    sides[i] = {Mesh::face(out.find_half_edge(left[0], left[1])),
                Mesh::face(out.find_half_edge(right[1], right[0]))};
  }
  if (const Separation s = first_separating_loop(out, sides); s.loop != kInvalid) {
    const std::string which = s.loop == 0 ? "cutting it" : "cutting loops 0 to " + std::to_string(s.loop);
    throw TopologyError(loop_name(s.loop) + " separates the mesh: " + which + " leaves " +
                        std::to_string(s.components) + " components instead of " +
                        std::to_string(s.input_components) + " (cut loops must be non-separating together)");
  }

  // Side 0 keeps the loop as given, which is its boundary order: the faces left of the path hold
  // the half-edges loop[j] -> loop[j + 1]. The right faces hold copy[j + 1] -> copy[j].
  std::vector<std::vector<Index>> boundaries(2 * k);
  for (std::size_t i = 0; i < k; ++i) {
    boundaries[2 * i] = cuts[i].left;
    const auto& right = cuts[i].right;
    boundaries[2 * i + 1].push_back(right[0]);
    boundaries[2 * i + 1].insert(boundaries[2 * i + 1].end(), right.rbegin(), right.rend() - 1);
  }

  // Both holes of a cut have the same loop positions, so one patch serves both: side 0 gets it as
  // built, side 1 its mirror image (the same disk with the opposite orientation). Loops are
  // independent until their patches are inserted: build and solve them in parallel, then insert
  // in order so that indices do not depend on scheduling.
  std::vector<Mesh::FillPatch> fills(k);
  detail::run_tasks(k, [&](std::size_t i) {
    ScaffoldTopology topology = scaffold_topology(Index(boundaries[2 * i].size()));
    fills[i].interior_positions = solve_scaffold_positions(out, boundaries[2 * i], topology);
    fills[i].triangles = std::move(topology.triangles);
  });

  result.patches.resize(2 * k);
  for (std::size_t p = 0; p < 2 * k; ++p) {
    Mesh::FillPatch& fill = fills[p / 2];
    if (p % 2 == 1) {
      // Loop index l of side 0 is copy[l], which is boundary index (n - l) % n of side 1.
      const Index n = Index(boundaries[p].size());
      for (Index& v : fill.triangles)
        if (v < n) v = (n - v) % n;
      for (std::size_t t = 0; t < fill.triangles.size(); t += 3)
        std::swap(fill.triangles[t + 1], fill.triangles[t + 2]);
    }
    ScaffoldPatch& patch = result.patches[p];
    patch.loop = Index(p / 2);
    patch.side = Index(p % 2);
    patch.first_face = out.fill_boundary_loop(boundaries[p], fill);
    patch.face_count = out.num_faces() - patch.first_face;
    patch.centre = out.num_vertices() - 1;
    patch.boundary = std::move(boundaries[p]);
    if (p % 2 == 1) fill = {};
  }

  result.scaffold_face.assign(out.num_faces(), 0);
  std::fill(result.scaffold_face.begin() + input_faces, result.scaffold_face.end(), 1);
  result.original_vertex.assign(out.num_vertices(), kInvalid);
  for (Index v = 0; v < input_vertices; ++v) result.original_vertex[v] = v;
  for (const auto& cut : cuts)
    for (std::size_t j = 0; j < cut.right.size(); ++j) result.original_vertex[cut.right[j]] = cut.left[j];
  // Hole disks: their faces and interior vertices are scaffold (a rim vertex has a surface face).
  for (const HoleDisk& disk : holes)
    std::fill_n(result.scaffold_face.begin() + disk.first_face, disk.face_count, 1);
  std::vector<char> on_surface(holes.empty() ? 0 : out.num_vertices(), 0);
  for (Index f = 0; f < input_faces && !holes.empty(); ++f)
    if (!result.scaffold_face[f])
      for (int k = 0; k < 3; ++k) on_surface[out.vertex(3 * f + k)] = 1;
  for (std::size_t h = 0; h < holes.size(); ++h) {
    const HoleDisk& disk = holes[h];
    for (Index f = disk.first_face; f < disk.first_face + disk.face_count; ++f)
      for (int k = 0; k < 3; ++k)
        if (const Index v = out.vertex(3 * f + k); !on_surface[v]) result.original_vertex[v] = kInvalid;
    ScaffoldPatch patch;
    patch.side = 0;
    patch.hole = Index(h);
    patch.centre = disk.centre;
    patch.first_face = disk.first_face;
    patch.face_count = disk.face_count;
    patch.boundary = disk.boundary;
    result.patches.push_back(std::move(patch));
  }
  result.scaffold_vertex.resize(out.num_vertices());
  for (Index v = 0; v < out.num_vertices(); ++v)
    result.scaffold_vertex[v] = result.original_vertex[v] == kInvalid;
  return result;
}

}  // namespace genusmap
