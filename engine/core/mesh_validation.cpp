#include "mesh_validation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include "disjoint_sets.h"
#include "half_edge_buckets.h"

namespace genusmap {

namespace {

using detail::DisjointSets;

/// Per corner: the undirected edge opposite it, classified.
struct EdgeUse {
  Index same = 0;               ///< half-edges with this corner's direction (itself included)
  Index reverse = 0;            ///< half-edges in the other direction
  Index partner = kInvalid;     ///< the other corner when the edge has exactly two faces
  bool representative = false;  ///< smallest corner on the edge: counts the edge once
};

std::vector<EdgeUse> classify_edges(std::span<const Index> tri, const detail::HalfEdgeBuckets& b,
                                    std::span<const char> skip) {
  const Index nc = static_cast<Index>(tri.size());
  std::vector<EdgeUse> uses(nc);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nc, 4096), [&](const tbb::blocked_range<Index>& r) {
    for (Index c = r.begin(); c != r.end(); ++c) {
      if (skip[c / 3]) continue;
      const Index a = tri[Mesh::next(c)], z = tri[Mesh::prev(c)];
      EdgeUse& u = uses[c];
      Index smallest = c;
      for (Index o : b.leaving(a))
        if (tri[Mesh::prev(o)] == z) {
          ++u.same;
          smallest = std::min(smallest, o);
          if (o != c) u.partner = o;
        }
      for (Index o : b.leaving(z))
        if (tri[Mesh::prev(o)] == a) {
          ++u.reverse;
          smallest = std::min(smallest, o);
          u.partner = o;
        }
      if (u.same + u.reverse != 2) u.partner = kInvalid;
      u.representative = smallest == c;
    }
  });
  return uses;
}

/// Faces that repeat a vertex or index one out of range: counted, then left out of every other
/// count. Returns 1 per such face.
std::vector<char> skipped_faces(std::span<const Index> tri, Index nv, TopologyReport& r) {
  const Index nf = static_cast<Index>(tri.size() / 3);
  std::vector<char> skip(nf, 0);
  for (Index f = 0; f < nf; ++f) {
    const Index a = tri[3 * f], b = tri[3 * f + 1], c = tri[3 * f + 2];
    if (a >= nv || b >= nv || c >= nv || a == b || b == c || c == a) {
      skip[f] = 1;
      ++r.degenerate_faces;
    }
  }
  return skip;
}

/// Unreferenced and non-finite vertices, and the bounding box of the referenced finite ones.
/// Returns the number of referenced vertices.
Index scan_vertices(const Mesh& mesh, std::span<const char> referenced, TopologyReport& r) {
  const Index nv = mesh.num_vertices();
  const auto X = mesh.x(), Y = mesh.y(), Z = mesh.z();
  r.bbox_min.fill(std::numeric_limits<double>::infinity());
  r.bbox_max.fill(-std::numeric_limits<double>::infinity());
  Index referenced_count = 0;
  for (Index v = 0; v < nv; ++v) {
    const double p[3] = {X[v], Y[v], Z[v]};
    const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
    r.nonfinite_vertices += !finite;
    if (!referenced[v]) {
      ++r.unreferenced_vertices;
      continue;
    }
    ++referenced_count;
    if (!finite) continue;
    for (int k = 0; k < 3; ++k) {
      r.bbox_min[k] = std::min(r.bbox_min[k], p[k]);
      r.bbox_max[k] = std::max(r.bbox_max[k], p[k]);
    }
  }
  if (!(r.bbox_min[0] <= r.bbox_max[0])) r.bbox_min = r.bbox_max = {0, 0, 0};
  return referenced_count;
}

Index count_zero_area_faces(const Mesh& mesh, std::span<const char> skip) {
  const auto tri = mesh.triangles();
  return tbb::parallel_reduce(
      tbb::blocked_range<Index>(0, mesh.num_faces(), 4096), Index{0},
      [&](const tbb::blocked_range<Index>& range, Index count) {
        for (Index f = range.begin(); f != range.end(); ++f) {
          if (skip[f]) continue;
          const Eigen::Vector3d a = mesh.position(tri[3 * f]), b = mesh.position(tri[3 * f + 1]),
                                c = mesh.position(tri[3 * f + 2]);
          const double longest =
              std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
          // Relative to the longest edge, so the test does not depend on the model's scale.
          count += (b - a).cross(c - a).norm() <= 1e-12 * longest;
        }
        return count;
      },
      std::plus<>());
}

/// Counts the edges by kind and joins corners into fans (corner_sets: corners at one vertex are
/// joined across each two-face edge at that vertex) and the vertices of boundary edges into loops
/// (boundary_sets, over vertices: the two ends of every boundary edge). The loops are cycles of
/// boundary edges whatever the faces' winding: a face wound the wrong way reverses its boundary
/// half-edge, not the cycle it lies on.
void count_edges_and_join(std::span<const Index> tri, std::span<const EdgeUse> uses,
                          std::span<const char> skip, DisjointSets& corner_sets, DisjointSets& boundary_sets,
                          TopologyReport& r) {
  const Index nc = static_cast<Index>(tri.size());
  for (Index c = 0; c < nc; ++c) {
    if (skip[c / 3]) continue;
    const EdgeUse& u = uses[c];
    const Index total = u.same + u.reverse;
    if (u.representative) {
      ++r.edges;
      r.boundary_edges += total == 1;
      r.nonmanifold_edges += total > 2;
      r.inconsistent_edges += total == 2 && u.same == 2;
    }
    if (total == 2) {
      const Index o = u.partner;
      // Corner c's edge is vertex(next(c)) -> vertex(prev(c)). In o's face, the same two vertices
      // sit at next(o)/prev(o) in either order.
      const Index a = tri[Mesh::next(c)];
      const Index o_at_a = tri[Mesh::next(o)] == a ? Mesh::next(o) : Mesh::prev(o);
      const Index o_at_b = tri[Mesh::next(o)] == a ? Mesh::prev(o) : Mesh::next(o);
      corner_sets.unite(Mesh::next(c), o_at_a);
      corner_sets.unite(Mesh::prev(c), o_at_b);
    } else if (total == 1) {
      boundary_sets.unite(tri[Mesh::next(c)], tri[Mesh::prev(c)]);
    }
  }
}

/// Orientability: breadth-first two-colouring of faces; a face reached with both colours means
/// a Moebius-like band (marked in `conflict`, one per face).
bool two_colourable(std::span<const EdgeUse> uses, std::span<const char> skip, std::vector<char>& conflict) {
  const Index nf = static_cast<Index>(skip.size());
  std::vector<char> parity(nf, 0), parity_known(nf, 0);
  conflict.assign(nf, 0);
  bool orientable = true;
  std::vector<Index> queue;
  for (Index seed = 0; seed < nf; ++seed) {
    if (skip[seed] || parity_known[seed]) continue;
    parity_known[seed] = 1;
    queue.assign(1, seed);
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const Index f = queue[head];
      for (Index c = 3 * f; c < 3 * f + 3; ++c) {
        const EdgeUse& u = uses[c];
        if (u.partner == kInvalid) continue;
        const Index g = u.partner / 3;
        const char want = parity[f] ^ char(u.same == 2);
        if (!parity_known[g]) {
          parity_known[g] = 1;
          parity[g] = want;
          queue.push_back(g);
        } else if (parity[g] != want) {
          orientable = false;
          conflict[g] = 1;
        }
      }
    }
  }
  return orientable;
}

/// Non-manifold vertices: more than one fan among a vertex's corners (marked in `multiple_fans`).
Index count_nonmanifold_vertices(std::span<const Index> tri, Index nv, std::span<const char> skip,
                                 DisjointSets& corner_sets, std::vector<char>& multiple_fans) {
  const Index nc = static_cast<Index>(tri.size());
  std::vector<Index> fan_root(nv, kInvalid);
  multiple_fans.assign(nv, 0);
  for (Index c = 0; c < nc; ++c) {
    if (skip[c / 3]) continue;
    const Index v = tri[c], root = corner_sets.find(c);
    if (fan_root[v] == kInvalid)
      fan_root[v] = root;
    else if (fan_root[v] != root)
      multiple_fans[v] = 1;
  }
  return static_cast<Index>(std::count(multiple_fans.begin(), multiple_fans.end(), 1));
}

/// Components (vertex-connected) with their Euler characteristics and boundary loops; sets
/// r.components, r.component_reports, r.boundary_loops and r.loops (numbered in the order of their
/// first boundary edge in face order) and, for a manifold orientable mesh with finite coordinates,
/// r.genus as the sum over components of (2 - chi - b) / 2.
/// A component's genus is set when it is manifold, orientable and finite; the mesh's when every
/// component's is and no face is degenerate. conflict: per face (two_colourable()); multiple_fans:
/// per vertex (count_nonmanifold_vertices()).
void count_components(const Mesh& mesh, std::span<const char> referenced, std::span<const char> skip,
                      std::span<const EdgeUse> uses, DisjointSets& boundary_sets,
                      std::span<const char> conflict, std::span<const char> multiple_fans,
                      TopologyReport& r) {
  const auto tri = mesh.triangles();
  const Index nv = static_cast<Index>(referenced.size()), nc = static_cast<Index>(tri.size());
  DisjointSets vertex_sets(nv);
  for (Index c = 0; c < nc; ++c)
    if (!skip[c / 3]) vertex_sets.unite(tri[c], tri[Mesh::next(c)]);

  std::vector<Index> component_of(nv, kInvalid);
  std::vector<long long> chi;
  std::vector<long long> loops_in;
  for (Index v = 0; v < nv; ++v) {
    if (!referenced[v]) continue;
    const Index root = vertex_sets.find(v);
    if (component_of[root] == kInvalid) {
      component_of[root] = static_cast<Index>(chi.size());
      chi.push_back(0);
      loops_in.push_back(0);
    }
    component_of[v] = component_of[root];
    ++chi[component_of[v]];
  }
  r.components = static_cast<Index>(chi.size());
  r.component_reports.assign(chi.size(), {});
  for (Index v = 0; v < nv; ++v)
    if (referenced[v]) ++r.component_reports[component_of[v]].vertices;
  // Components whose genus is not defined: a non-manifold edge or vertex, a Moebius-like band, a
  // coordinate that is not finite.
  std::vector<char> defective(chi.size(), 0);
  for (Index v = 0; v < nv; ++v)
    if (referenced[v] && (multiple_fans[v] || !std::isfinite(mesh.x()[v]) || !std::isfinite(mesh.y()[v]) ||
                          !std::isfinite(mesh.z()[v])))
      defective[component_of[v]] = 1;
  std::vector<Index> loop_of(nv, kInvalid);  // by the loop's root vertex
  std::vector<char> loop_vertex_seen(nv, 0);
  for (Index c = 0; c < nc; ++c) {
    if (skip[c / 3]) continue;
    const Index comp = component_of[tri[c]];
    if (uses[c].same + uses[c].reverse > 2 || conflict[c / 3]) defective[comp] = 1;
    if (c % 3 == 0) {
      ++chi[comp];
      ++r.component_reports[comp].faces;
    }
    if (uses[c].representative) --chi[comp];
    if (uses[c].same + uses[c].reverse != 1) continue;
    const Index a = tri[Mesh::next(c)], b = tri[Mesh::prev(c)], root = boundary_sets.find(a);
    if (loop_of[root] == kInvalid) {
      loop_of[root] = static_cast<Index>(r.loops.size());
      BoundaryLoop loop;
      loop.component = comp;
      loop.face = c / 3;
      loop.point = {mesh.x()[a], mesh.y()[a], mesh.z()[a]};
      r.loops.push_back(loop);
      ++loops_in[comp];
    }
    BoundaryLoop& loop = r.loops[loop_of[root]];
    ++loop.edges;
    loop.length += (mesh.position(b) - mesh.position(a)).norm();
    for (const Index v : {a, b})
      if (!loop_vertex_seen[v]) {
        loop_vertex_seen[v] = 1;
        ++loop.vertices;
      }
  }
  r.boundary_loops = static_cast<Index>(r.loops.size());
  for (std::size_t i = 0; i < chi.size(); ++i) r.component_reports[i].boundary_loops = Index(loops_in[i]);
  for (std::size_t i = 0; i < chi.size(); ++i)
    if (!defective[i]) r.component_reports[i].genus = static_cast<int>((2 - chi[i] - loops_in[i]) / 2);
  if (r.manifold() && r.orientable && r.nonfinite_vertices == 0 && r.degenerate_faces == 0) {
    long long genus = 0;
    for (const ComponentReport& c : r.component_reports) genus += *c.genus;
    r.genus = static_cast<int>(genus);
  }
}

/// Faces on the same three vertices as an earlier face, either way round.
Index count_duplicate_faces(std::span<const Index> tri, std::span<const char> skip) {
  const Index nf = static_cast<Index>(skip.size());
  std::vector<std::array<Index, 3>> keys;
  keys.reserve(nf);
  for (Index f = 0; f < nf; ++f) {
    if (skip[f]) continue;
    std::array<Index, 3> k{tri[3 * f], tri[3 * f + 1], tri[3 * f + 2]};
    std::sort(k.begin(), k.end());
    keys.push_back(k);
  }
  tbb::parallel_sort(keys.begin(), keys.end());
  Index duplicates = 0;
  for (std::size_t i = 1; i < keys.size(); ++i) duplicates += keys[i] == keys[i - 1];
  return duplicates;
}

}  // namespace

TopologyReport validate_mesh(const Mesh& mesh) {
  TopologyReport r;
  const Index nv = mesh.num_vertices(), nf = mesh.num_faces(), nc = mesh.num_corners();
  const auto tri = mesh.triangles();
  r.vertices = nv;
  r.faces = nf;

  const std::vector<char> skip = skipped_faces(tri, nv, r);
  std::vector<char> referenced(nv, 0);
  for (Index c = 0; c < nc; ++c)
    if (!skip[c / 3]) referenced[tri[c]] = 1;
  const Index referenced_count = scan_vertices(mesh, referenced, r);
  r.zero_area_faces = count_zero_area_faces(mesh, skip);

  const auto buckets = detail::bucket_half_edges(tri, nv, [&](Index f) { return skip[f] != 0; });
  const auto uses = classify_edges(tri, buckets, skip);
  DisjointSets corner_sets(nc);
  DisjointSets boundary_sets(nv);
  count_edges_and_join(tri, uses, skip, corner_sets, boundary_sets, r);
  std::vector<char> conflict, multiple_fans;
  r.orientable = two_colourable(uses, skip, conflict);
  r.nonmanifold_vertices = count_nonmanifold_vertices(tri, nv, skip, corner_sets, multiple_fans);
  count_components(mesh, referenced, skip, uses, boundary_sets, conflict, multiple_fans, r);
  r.euler_characteristic = static_cast<long long>(referenced_count) - r.edges + (nf - r.degenerate_faces);
  // A repeated face is the usual cause of an edge with more than two faces; it gets its own name.
  // Only looked for then: every repeated face on a surface makes such edges.
  if (r.nonmanifold_edges) r.duplicate_faces = count_duplicate_faces(tri, skip);
  return r;
}

EdgeKinds count_edge_kinds(std::span<const Index> triangles, Index num_vertices) {
  TopologyReport unused;
  const std::vector<char> skip = skipped_faces(triangles, num_vertices, unused);
  const auto buckets =
      detail::bucket_half_edges(triangles, num_vertices, [&](Index f) { return skip[f] != 0; });
  const auto uses = classify_edges(triangles, buckets, skip);
  EdgeKinds k;
  for (std::size_t c = 0; c < uses.size(); ++c) {
    const EdgeUse& u = uses[c];
    if (skip[c / 3] || !u.representative) continue;
    const Index total = u.same + u.reverse;
    ++k.edges;
    k.boundary_edges += total == 1;
    k.nonmanifold_edges += total > 2;
  }
  return k;
}

std::string closed_surface_defect(const TopologyReport& r, bool allow_holes) {
  auto n = [](Index v, const char* one, const char* many) {
    return std::to_string(v) + " " + (v == 1 ? one : many);
  };
  if (r.nonfinite_vertices)
    return "has " + n(r.nonfinite_vertices, "vertex", "vertices") + " with NaN or infinite coordinates";
  if (r.faces == 0) return "has no faces";
  if (r.degenerate_faces)
    return "has " + n(r.degenerate_faces, "face that repeats a vertex", "faces that repeat a vertex");
  // A surface without area has no screen height to speak of: every later stage would work on noise.
  if (r.zero_area_faces == r.faces)
    return "has zero area: " + std::string(r.faces == 1 ? "its face has" : "all its faces have") +
           " collinear corners";
  if (r.duplicate_faces)
    return "is not manifold: " + n(r.duplicate_faces, "face repeats", "faces repeat") +
           " the three vertices of another face (" + n(r.nonmanifold_edges, "edge is", "edges are") +
           " shared by more than two faces)";
  if (r.nonmanifold_edges)
    return "is not manifold: " + n(r.nonmanifold_edges, "edge is", "edges are") +
           " shared by more than two faces";
  if (r.nonmanifold_vertices)
    return "is not manifold: " + n(r.nonmanifold_vertices, "vertex joins", "vertices join") +
           " separate fans of faces";
  if (r.boundary_edges && !allow_holes)
    return "is not closed: " + n(r.boundary_edges, "boundary edge", "boundary edges") + " in " +
           n(r.boundary_loops, "open boundary loop", "open boundary loops");
  // Closed and manifold on three vertices is one triangle twice, front and back.
  if (!r.boundary_edges && r.vertices - r.unreferenced_vertices < 4)
    return "is one triangle seen from both sides (two faces on 3 vertices): a closed surface needs at least "
           "4 "
           "vertices";
  if (r.components > 1) return "has " + std::to_string(r.components) + " components (one surface expected)";
  // The constrained silhouette takes its four corners off the hole rims.
  if (r.boundary_edges) {
    Index rim = 0;
    for (const BoundaryLoop& loop : r.loops) rim += loop.vertices;
    if (const Index inner = r.vertices - r.unreferenced_vertices - rim; inner < 4)
      return "is open with " + n(inner, "vertex", "vertices") + " off its boundary: at least 4 are needed";
  }
  if (!r.orientable) return "is not orientable";
  if (r.inconsistent_edges)
    return "is inconsistently oriented: " + n(r.inconsistent_edges, "edge has", "edges have") +
           " faces facing opposite ways";
  return {};
}

Index orient_consistently(Mesh& mesh) {
  const Index nv = mesh.num_vertices(), nf = mesh.num_faces();
  const auto tri = mesh.triangles();
  std::vector<char> skip(nf, 0);
  const auto buckets = detail::bucket_half_edges(tri, nv, [](Index) { return false; });
  const auto uses = classify_edges(tri, buckets, skip);

  std::vector<char> flip(nf, 0), seen(nf, 0);
  std::vector<Index> queue;
  for (Index seed = 0; seed < nf; ++seed) {
    if (seen[seed]) continue;
    seen[seed] = 1;
    queue.assign(1, seed);
    bool closed = true;
    double volume = 0;
    for (std::size_t head = 0; head < queue.size(); ++head) {
      const Index f = queue[head];
      for (Index c = 3 * f; c < 3 * f + 3; ++c) {
        const EdgeUse& u = uses[c];
        closed = closed && u.same + u.reverse == 2;
        if (u.partner == kInvalid) continue;
        const Index g = u.partner / 3;
        if (!seen[g]) {
          seen[g] = 1;
          flip[g] = flip[f] ^ char(u.same == 2);
          queue.push_back(g);
        }
      }
      const Eigen::Vector3d a = mesh.position(tri[3 * f]), b = mesh.position(tri[3 * f + 1]),
                            c = mesh.position(tri[3 * f + 2]);
      volume += (flip[f] ? -1.0 : 1.0) * a.dot(b.cross(c));
    }
    if (closed && volume < 0)
      for (Index f : queue) flip[f] ^= 1;
  }
  Index flipped = 0;
  for (Index f = 0; f < nf; ++f)
    if (flip[f]) {
      mesh.flip_face(f);
      ++flipped;
    }
  return flipped;
}

}  // namespace genusmap
