#include "laplacian_systems.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <optional>

#include "patch_embedding.h"

namespace genusmap::bench {

namespace {

// The engine's constants (morse_function.cpp, patch_embedding.cpp); kCotangentWeightFloor is public.
constexpr double kMorseMinWeight = 1e-6;
constexpr double kMorseMinSine = 1e-10;

/// The Morse function's cotangent: the sine floored relative to the edge lengths.
double morse_cotangent(const Mesh& mesh, Index c) {
  const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
  const Eigen::Vector3d e1 = mesh.position(mesh.vertex(Mesh::next(c))) - p;
  const Eigen::Vector3d e2 = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
  const double sine = e1.cross(e2).norm();
  const double floor = std::max(kMorseMinSine * e1.norm() * e2.norm(), std::numeric_limits<double>::min());
  return e1.dot(e2) / std::max(sine, floor);
}

/// The embedding's cotangent: 0 for a degenerate triangle (the floor then gives its edges the
/// patch's minimum weight).
double tutte_cotangent(const Mesh& mesh, Index c) {
  const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
  const Eigen::Vector3d u = mesh.position(mesh.vertex(Mesh::next(c))) - p;
  const Eigen::Vector3d v = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
  const double sine = u.cross(v).norm();
  if (!(sine > 0)) return 0;
  const double cot = u.dot(v) / sine;
  return std::isfinite(cot) ? cot : 0;
}

bool is_interior(const BasePartition& partition, Index v) {
  return partition.vertex_corner[v] == kInvalid && partition.vertex_side[v] == kInvalid;
}

/// Where a corner or side vertex of the patch is fixed on the unit circle.
std::optional<Eigen::Vector2d> boundary_uv(const BasePartition& partition, const BasePatch& patch, Index v) {
  const std::size_t n = patch.corners.size();
  if (const Index corner = partition.vertex_corner[v]; corner != kInvalid) {
    for (std::size_t k = 0; k < n; ++k)
      if (patch.corners[k] == corner) return patch_boundary_point(n, k, 0.0);
    return std::nullopt;
  }
  if (const Index side = partition.vertex_side[v]; side != kInvalid)
    for (std::size_t k = 0; k < n; ++k)
      if (patch.sides[k] == side) {
        const double param = partition.vertex_param[v];
        return patch_boundary_point(n, k, patch.side_forward[k] ? param : 1 - param);
      }
  return std::nullopt;
}

}  // namespace

LaplaceSystem morse_dirichlet_system(const Mesh& mesh, Index minimum, Index maximum) {
  assert(mesh.has_corner_table() && minimum != maximum);
  const Index nv = mesh.num_vertices();
  LaplaceSystem system;
  std::vector<Index> unknown(nv, kInvalid);
  for (Index v = 0; v < nv; ++v)
    if (v != minimum && v != maximum) {
      unknown[v] = Index(system.vertex.size());
      system.vertex.push_back(v);
    }
  const Index n = Index(system.vertex.size());
  std::vector<double> cot(mesh.num_corners());
  for (Index c = 0; c < mesh.num_corners(); ++c) cot[c] = morse_cotangent(mesh, c);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(7 * std::size_t(n));
  system.rhs = Eigen::MatrixXd::Zero(n, 1);
  for (Index i = 0; i < n; ++i) {
    const Index start = mesh.vertex_corner(system.vertex[i]);
    double diagonal = 0, rhs = 0;
    for (Index c = start;;) {
      // Edge vertex(c) -> vertex(next(c)), opposite prev(c) here and opposite(prev(c)) across it.
      const Index u = mesh.vertex(Mesh::next(c));
      const Index e = Mesh::prev(c);
      const double raw = 0.5 * (cot[e] + cot[mesh.opposite(e)]);
      const double w = raw >= kMorseMinWeight ? raw : kMorseMinWeight;  // also replaces NaN
      diagonal += w;
      if (u == maximum)
        rhs += w;
      else if (u != minimum)
        entries.emplace_back(int(i), int(unknown[u]), -w);
      c = mesh.swing_next(c);
      if (c == start) break;
    }
    entries.emplace_back(int(i), int(i), diagonal);
    system.rhs(i, 0) = rhs;
  }
  system.matrix.resize(n, n);
  system.matrix.setFromTriplets(entries.begin(), entries.end());
  return system;
}

LaplaceSystem tutte_system(const Mesh& mesh, const BasePartition& partition, std::size_t p) {
  assert(mesh.has_corner_table() && p < partition.patches.size());
  const BasePatch& patch = partition.patches[p];
  LaplaceSystem system;
  std::vector<double> cot(mesh.num_corners(), 0.0);
  std::vector<Index> local(mesh.num_vertices(), kInvalid);
  double sum = 0;
  std::size_t boundary_edges = 0;
  for (const Index f : patch.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      sum += cot[c] = tutte_cotangent(mesh, c);
      const Index o = mesh.opposite(c);
      if (o == kInvalid || partition.face_patch[Mesh::face(o)] != p) ++boundary_edges;
      const Index v = mesh.vertex(c);
      if (is_interior(partition, v) && local[v] == kInvalid) {
        local[v] = Index(system.vertex.size());
        system.vertex.push_back(v);
      }
    }
  // The mean edge weight counts a boundary edge with its one half (3 F = 2 E - B).
  const std::size_t edges = (3 * patch.faces.size() + boundary_edges) / 2;
  const double mean = 0.5 * sum / double(edges);
  const double floor = kCotangentWeightFloor * (std::isfinite(mean) && mean > 0 ? mean : 1.0);

  const Index n = Index(system.vertex.size());
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(7 * std::size_t(n));
  system.rhs = Eigen::MatrixXd::Zero(n, 2);
  for (Index i = 0; i < n; ++i) {
    const Index v = system.vertex[i];
    double diagonal = 0;
    const Index start = mesh.vertex_corner(v);
    Index c = start;
    do {
      const Index j = mesh.vertex(Mesh::next(c));
      const double w = std::max(0.5 * (cot[Mesh::prev(c)] + cot[mesh.opposite(Mesh::prev(c))]), floor);
      diagonal += w;
      if (local[j] != kInvalid)
        entries.emplace_back(int(i), int(local[j]), -w);  // a double edge sums, as in the engine
      else
        system.rhs.row(i) += w * boundary_uv(partition, patch, j).value().transpose();
      c = mesh.swing_next(c);
    } while (c != start && c != kInvalid);
    entries.emplace_back(int(i), int(i), diagonal);
  }
  system.matrix.resize(n, n);
  system.matrix.setFromTriplets(entries.begin(), entries.end());
  return system;
}

}  // namespace genusmap::bench
