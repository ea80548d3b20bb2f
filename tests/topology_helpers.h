#pragma once
// Shared by the topology tests: SoS ranks of a height function, and the independent checks of
// Jacobi loops (simple, closed, disjoint, and cutting along all of them leaves one genus-0 surface).
#include <algorithm>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "jacobi_loops.h"
#include "mesh.h"
#include "mesh_validation.h"

namespace genusmap::test {

/// Ranks of the height function h = dot(direction, p), ties by vertex index.
inline std::vector<Index> height_ranks(const Mesh& mesh,
                                       const Eigen::Vector3d& direction = Eigen::Vector3d::UnitY()) {
  std::vector<Index> order(mesh.num_vertices());
  std::iota(order.begin(), order.end(), Index{0});
  std::vector<double> h(mesh.num_vertices());
  for (Index v = 0; v < mesh.num_vertices(); ++v) h[v] = direction.dot(mesh.position(v));
  std::sort(order.begin(), order.end(),
            [&](Index a, Index b) { return std::pair(h[a], a) < std::pair(h[b], b); });
  std::vector<Index> rank(mesh.num_vertices());
  for (Index i = 0; i < order.size(); ++i) rank[order[i]] = i;
  return rank;
}

/// Empty when every loop is a simple closed edge path of `mesh`, the loops are pairwise
/// vertex-disjoint, and cutting along all of them leaves one connected surface of genus 0 with two
/// boundary loops per loop (counted by validate_mesh, not read from the tracer's bookkeeping).
inline std::string loop_defect(const Mesh& mesh, const std::vector<std::vector<Index>>& loops, int genus) {
  if (int(loops.size()) != genus)
    return "expected " + std::to_string(genus) + " loops, got " + std::to_string(loops.size());
  std::set<Index> used;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const auto& loop = loops[l];
    if (loop.size() < 3) return "loop " + std::to_string(l) + " has fewer than 3 vertices";
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Index a = loop[i], b = loop[(i + 1) % loop.size()];
      if (!used.insert(a).second) return "loop " + std::to_string(l) + " reuses vertex " + std::to_string(a);
      if (mesh.find_half_edge(a, b) == kInvalid && mesh.find_half_edge(b, a) == kInvalid)
        return "loop " + std::to_string(l) + " has a non-edge " + std::to_string(a) + "-" + std::to_string(b);
    }
  }
  Mesh cut = mesh;
  for (const auto& loop : loops) cut.cut_along_loop(loop);
  const TopologyReport r = validate_mesh(cut);
  if (r.components != 1)
    return "cutting along the loops separates the surface into " + std::to_string(r.components);
  if (r.boundary_loops != 2 * loops.size())
    return "cut has " + std::to_string(r.boundary_loops) + " boundary loops";
  if (r.genus != 0) return "cut surface has genus " + std::to_string(r.genus.value_or(-1));
  return {};
}

inline std::vector<std::vector<Index>> loop_vertices(const JacobiLoops& loops) {
  std::vector<std::vector<Index>> out;
  for (const auto& loop : loops.loops) out.push_back(loop.vertices);
  return out;
}

}  // namespace genusmap::test
