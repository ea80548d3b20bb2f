#pragma once
/// Paths on the dual mesh and their edge paths (seed s.5, Figure 6), shared by the Jacobi loops and
/// the constrained silhouette: Dijkstra from face to face, then the crossed edges are split at their
/// midpoints (or the single face at its centroid), so the edge path runs through new vertices only
/// and later paths that may not cross it stay vertex-disjoint from it, however coarse the mesh.
#include <algorithm>
#include <array>
#include <cassert>
#include <functional>
#include <limits>
#include <queue>
#include <span>
#include <utility>
#include <vector>

#include "mesh.h"

namespace genusmap::detail {

inline Eigen::Vector3d centroid(const Mesh& mesh, Index f) {
  return (mesh.position(mesh.vertex(3 * f)) + mesh.position(mesh.vertex(3 * f + 1)) +
          mesh.position(mesh.vertex(3 * f + 2))) /
         3.0;
}

/// The edges a dual shortest path crosses, in order, as vertex pairs (splitting one never changes
/// another's ends), and the face it ends in. `reached` is kInvalid when there is no path.
struct FacePath {
  Index reached = kInvalid;
  std::vector<std::pair<Index, Index>> crossed;
};

/// Dijkstra on the dual graph, centroid-to-centroid distances (seed s.5, "Jacobi Loops"): from
/// the faces `starts` to the first face with target[f] set, crossing only the edges (given by a
/// corner) that crossable(c) accepts.
template <class Crossable>
FacePath shortest_face_path(const Mesh& mesh, std::span<const Index> starts, const std::vector<char>& target,
                            Crossable&& crossable) {
  const Index nf = mesh.num_faces();
  std::vector<double> distance(nf, std::numeric_limits<double>::infinity());
  std::vector<Index> entry(nf, kInvalid);  // corner of the previous face across which a face was reached
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (Index f : starts) {
    distance[f] = 0;
    queue.emplace(0.0, f);
  }
  FacePath path;
  while (!queue.empty()) {
    const auto [d, f] = queue.top();
    queue.pop();
    if (d > distance[f]) continue;
    if (target[f]) {
      path.reached = f;
      break;
    }
    const Eigen::Vector3d cf = centroid(mesh, f);
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index o = mesh.opposite(c);
      if (o == kInvalid || !crossable(c)) continue;
      const Index g = Mesh::face(o);
      const double nd = d + (centroid(mesh, g) - cf).norm();
      if (nd < distance[g]) {
        distance[g] = nd;
        entry[g] = c;
        queue.emplace(nd, g);
      }
    }
  }
  if (path.reached == kInvalid) return path;
  for (Index f = path.reached; entry[f] != kInvalid; f = Mesh::face(entry[f]))
    path.crossed.emplace_back(mesh.vertex(Mesh::next(entry[f])), mesh.vertex(Mesh::prev(entry[f])));
  std::reverse(path.crossed.begin(), path.crossed.end());
  return path;
}

/// What a refinement step added: a vertex, and new faces with the face each was cut from.
struct Refinement {
  Index vertex = kInvalid;
  std::array<Index, 2> split{kInvalid, kInvalid};  ///< the split edge's ends, or kInvalid (a face split)
  std::vector<std::pair<Index, Index>> faces;      ///< (new face, parent face)
};

/// Turns a face path from a vertex of its first face to a vertex of its last face into an edge
/// path (seed s.5, Figure 6): every crossed edge is split at its midpoint, or the single face is
/// split at its centroid. Each refinement is reported to `added` as it happens.
template <class Added>
std::vector<Index> extract_edge_path(Mesh& mesh, Index from, Index to, const FacePath& face_path,
                                     Added&& added) {
  std::vector<Index> path{from};
  Refinement step;
  if (face_path.crossed.empty()) {
    const Index faces = mesh.num_faces();
    step.vertex = mesh.split_face(face_path.reached, 1.0 / 3, 1.0 / 3, 1.0 / 3);
    for (Index f = faces; f < mesh.num_faces(); ++f) step.faces.emplace_back(f, face_path.reached);
    added(step);
    path.push_back(step.vertex);
  } else {
    for (const auto& [u, w] : face_path.crossed) {
      Index corner = mesh.find_half_edge(u, w);
      if (corner == kInvalid) corner = mesh.find_half_edge(w, u);
      assert(corner != kInvalid);
      const Index faces = mesh.num_faces();
      // split_edge appends the piece of face(corner) first, then that of the face across.
      const std::array<Index, 2> parents = {Mesh::face(corner), Mesh::face(mesh.opposite(corner))};
      step.vertex = mesh.split_edge(corner, 0.5);
      step.split = {u, w};
      step.faces.clear();
      for (Index f = faces; f < mesh.num_faces(); ++f) step.faces.emplace_back(f, parents[f - faces]);
      added(step);
      path.push_back(step.vertex);
    }
  }
  path.push_back(to);
  return path;
}

}  // namespace genusmap::detail
