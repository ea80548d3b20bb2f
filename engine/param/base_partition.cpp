#include "base_partition.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace genusmap {

namespace {

std::string num(std::size_t i) { return std::to_string(i); }

std::string side_name(std::size_t s) { return "side " + num(s); }
std::string patch_name(std::size_t p) { return "patch " + num(p); }

}  // namespace

std::vector<double> arc_length_params(const Mesh& mesh, const std::vector<Index>& path) {
  const std::size_t n = path.size();
  std::vector<double> lengths(n - 1);
  double total = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    lengths[i] = (mesh.position(path[i + 1]) - mesh.position(path[i])).norm();
    total += lengths[i];
  }
  const double floor = total > 0 ? 1e-9 * total / double(n) : 1.0;
  std::vector<double> param(n, 0.0);
  double run = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) run += std::max(lengths[i], floor);
  const double sum = run;
  run = 0;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    run += std::max(lengths[i - 1], floor);
    param[i] = run / sum;
  }
  param[n - 1] = 1.0;
  return param;
}

namespace {

/// The sides around a patch, chained from `first_corner` through the half-edges of the patch's
/// own boundary: side s is traversed forward by patch p when the face left of its first edge
/// (the face holding the half-edge vertices[0] -> vertices[1]) is in p.
void chain_patch_sides(const Mesh& mesh, const BasePartition& partition, Index p, Index first_corner,
                       BasePatch& patch) {
  struct Directed {
    Index side, end;
    bool forward;
  };
  std::unordered_map<Index, Directed> leaving;  // start corner -> directed side
  for (Index s = 0; s < partition.sides.size(); ++s) {
    const BaseSide& side = partition.sides[s];
    const Index left = Mesh::face(mesh.find_half_edge(side.vertices[0], side.vertices[1]));
    const Index right = Mesh::face(mesh.find_half_edge(side.vertices[1], side.vertices[0]));
    if (partition.face_patch[left] == p) leaving[side.from] = {s, side.to, true};
    if (partition.face_patch[right] == p) leaving[side.to] = {s, side.from, false};
  }
  // Once around the boundary that holds first_corner: all of it on a disk; on a patch that still
  // holds a landmark tunnel's hole (an annulus, while the tunnels are being joined to the layout)
  // the boundary through first_corner only.
  Index corner = first_corner;
  for (std::size_t k = 0; k < leaving.size(); ++k) {
    const auto it = leaving.find(corner);
    assert(it != leaving.end());
    patch.corners.push_back(corner);
    patch.sides.push_back(it->second.side);
    patch.side_forward.push_back(it->second.forward);
    corner = it->second.end;
    if (corner == first_corner) break;
  }
  assert(corner == first_corner);
}

}  // namespace

void rebuild_patch_boundaries(const Mesh& mesh, BasePartition& partition) {
  for (BasePatch& patch : partition.patches) patch = BasePatch{};
  for (Index f = 0; f < mesh.num_faces(); ++f) partition.patches[partition.face_patch[f]].faces.push_back(f);
  std::vector<Index> lowest(partition.patches.size(), kInvalid);
  for (const BaseSide& side : partition.sides) {
    for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i)
      if (mesh.find_half_edge(side.vertices[i], side.vertices[i + 1]) == kInvalid ||
          mesh.find_half_edge(side.vertices[i + 1], side.vertices[i]) == kInvalid)
        throw TopologyError("internal error: a base side runs between two vertices that share no edge");
    const Index left =
        partition.face_patch[Mesh::face(mesh.find_half_edge(side.vertices[0], side.vertices[1]))];
    const Index right =
        partition.face_patch[Mesh::face(mesh.find_half_edge(side.vertices[1], side.vertices[0]))];
    for (const Index p : {left, right}) lowest[p] = std::min(lowest[p], std::min(side.from, side.to));
  }
  for (Index p = 0; p < partition.patches.size(); ++p)
    chain_patch_sides(mesh, partition, p, lowest[p], partition.patches[p]);
}

BasePartition silhouette_partition(const Mesh& mesh, const ConstrainedSilhouette& silhouette) {
  assert(mesh.has_corner_table());
  assert(silhouette.front_face.size() == mesh.num_faces());
  BasePartition out;
  out.corner_vertex.assign(silhouette.corners.begin(), silhouette.corners.end());
  out.corner_vertex.insert(out.corner_vertex.end(), silhouette.waypoints.begin(), silhouette.waypoints.end());
  for (Index k = 0; k < 4; ++k) {
    // Path k, cut at its waypoints (corners 4 + i) into sides.
    std::vector<std::pair<std::size_t, Index>> stops;  // position on the path, corner
    const std::vector<Index>& path = silhouette.paths[k];
    std::size_t at = 0;
    for (std::size_t i : silhouette.segment_waypoints[k]) {
      while (at < path.size() && path[at] != silhouette.waypoints[i]) ++at;
      assert(at < path.size());
      stops.emplace_back(at, Index(4 + i));
    }
    stops.emplace_back(path.size() - 1, (k + 1) % 4);
    std::size_t begin = 0;
    Index from = k;
    for (const auto& [end, to] : stops) {
      BaseSide side;
      side.from = from;
      side.to = to;
      side.vertices.assign(path.begin() + std::ptrdiff_t(begin), path.begin() + std::ptrdiff_t(end) + 1);
      side.param = arc_length_params(mesh, side.vertices);
      out.sides.push_back(std::move(side));
      begin = end;
      from = to;
    }
  }
  const Index nf = mesh.num_faces();
  out.face_patch.resize(nf);
  out.patches.resize(2);
  for (Index f = 0; f < nf; ++f) {
    const Index p = silhouette.front_face[f] ? 0 : 1;
    out.face_patch[f] = p;
    out.patches[p].faces.push_back(f);
  }
  for (Index p = 0; p < 2; ++p) chain_patch_sides(mesh, out, p, 0, out.patches[p]);

  const Index nv = mesh.num_vertices();
  out.vertex_corner.assign(nv, kInvalid);
  out.vertex_side.assign(nv, kInvalid);
  out.vertex_param.assign(nv, 0.0);
  for (Index k = 0; k < out.corner_vertex.size(); ++k) out.vertex_corner[out.corner_vertex[k]] = k;
  for (Index s = 0; s < out.sides.size(); ++s) {
    const BaseSide& side = out.sides[s];
    for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i) {
      out.vertex_side[side.vertices[i]] = s;
      out.vertex_param[side.vertices[i]] = side.param[i];
    }
  }
  return out;
}

namespace {

std::string sides_defect(const Mesh& mesh, const BasePartition& partition) {
  const Index nv = mesh.num_vertices();
  const std::size_t corners = partition.corner_vertex.size();
  std::vector<Index> corner_of(nv, kInvalid);
  for (std::size_t k = 0; k < corners; ++k) {
    const Index v = partition.corner_vertex[k];
    if (v >= nv) return "corner " + num(k) + " is vertex " + num(v) + ", out of range";
    if (corner_of[v] != kInvalid)
      return "corners " + num(corner_of[v]) + " and " + num(k) + " are the same vertex";
    corner_of[v] = Index(k);
  }
  std::vector<Index> side_of(nv, kInvalid);  // side holding the vertex strictly inside
  for (std::size_t s = 0; s < partition.sides.size(); ++s) {
    const BaseSide& side = partition.sides[s];
    const std::string name = side_name(s);
    if (side.from >= corners || side.to >= corners) return name + " has an end that is not a base corner";
    const std::size_t n = side.vertices.size();
    if (n < 2) return name + " has fewer than 2 vertices";
    if (side.vertices.front() != partition.corner_vertex[side.from] ||
        side.vertices.back() != partition.corner_vertex[side.to])
      return name + " does not run from its corner's vertex to its other corner's vertex";
    if (side.param.size() != n)
      return name + " has " + num(side.param.size()) + " parameters for " + num(n) + " vertices";
    if (side.param.front() != 0.0 || side.param.back() != 1.0)
      return name + "'s parameters do not run from 0 to 1";
    for (std::size_t i = 0; i < n; ++i) {
      const Index v = side.vertices[i];
      if (v >= nv) return name + " has a vertex out of range";
      if (i > 0 && !(side.param[i] > side.param[i - 1]))
        return name + "'s parameters are not strictly increasing at vertex " + num(i);
      if (i + 1 < n) {
        const Index w = side.vertices[i + 1];
        if (w >= nv || (mesh.find_half_edge(v, w) == kInvalid && mesh.find_half_edge(w, v) == kInvalid))
          return name + " is not an edge path at its vertex " + num(i);
      }
      if (i == 0 || i + 1 == n) continue;
      if (corner_of[v] != kInvalid) return name + " passes through corner " + num(corner_of[v]);
      if (side_of[v] != kInvalid)
        return name + " meets " + (side_of[v] == s ? std::string("itself") : side_name(side_of[v])) +
               " at vertex " + num(v);
      side_of[v] = Index(s);
    }
    if (n == 2 && side.from == side.to) return name + " is a loop of one edge";
  }
  // Per-vertex tables.
  if (partition.vertex_corner.size() != nv || partition.vertex_side.size() != nv ||
      partition.vertex_param.size() != nv)
    return "the per-vertex tables do not have one entry per vertex";
  for (Index v = 0; v < nv; ++v) {
    if (partition.vertex_corner[v] != corner_of[v]) return "vertex_corner is wrong at vertex " + num(v);
    if (partition.vertex_side[v] != side_of[v]) return "vertex_side is wrong at vertex " + num(v);
    if (side_of[v] == kInvalid && partition.vertex_param[v] != 0.0)
      return "vertex_param is not 0 at vertex " + num(v) + ", which is inside no side";
  }
  for (std::size_t s = 0; s < partition.sides.size(); ++s) {
    const BaseSide& side = partition.sides[s];
    for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i)
      if (partition.vertex_param[side.vertices[i]] != side.param[i])
        return "vertex_param of vertex " + num(side.vertices[i]) + " differs from its parameter on " +
               side_name(s);
  }
  return {};
}

std::string patch_defect(const Mesh& mesh, const BasePartition& partition, std::size_t p) {
  const BasePatch& patch = partition.patches[p];
  const std::string name = patch_name(p);
  const std::size_t n = patch.corners.size();
  if (n == 0) return name + " has no corners";
  if (patch.sides.size() != n || patch.side_forward.size() != n)
    return name + " does not have one side and one direction per corner";
  if (patch.faces.empty()) return name + " has no faces";
  // Sides chain corner to corner.
  std::unordered_set<std::uint64_t> boundary;  // half-edges a -> b the sides give the patch
  for (std::size_t k = 0; k < n; ++k) {
    const Index s = patch.sides[k];
    if (s >= partition.sides.size()) return name + " refers to a side that does not exist";
    const BaseSide& side = partition.sides[s];
    const Index start = patch.side_forward[k] ? side.from : side.to,
                end = patch.side_forward[k] ? side.to : side.from;
    if (start != patch.corners[k] || end != patch.corners[(k + 1) % n])
      return name + "'s side " + num(k) + " (" + side_name(s) + ") does not run from corner " +
             num(patch.corners[k]) + " to corner " + num(patch.corners[(k + 1) % n]);
    for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i) {
      Index a = side.vertices[i], b = side.vertices[i + 1];
      if (!patch.side_forward[k]) std::swap(a, b);
      if (!boundary.insert(std::uint64_t{a} << 32 | b).second)
        return name + " traverses the edge " + num(a) + " -> " + num(b) + " twice";
    }
  }
  // Its boundary half-edges are exactly those.
  std::size_t boundary_edges = 0;
  std::unordered_set<Index> vertices;
  std::size_t edges2 = 0;  // twice the interior edges plus the boundary edges
  for (Index f : patch.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      vertices.insert(mesh.vertex(c));
      ++edges2;
      const Index o = mesh.opposite(c);
      if (o != kInvalid && partition.face_patch[Mesh::face(o)] == p) continue;
      ++boundary_edges;
      ++edges2;
      const Index a = mesh.vertex(Mesh::next(c)), b = mesh.vertex(Mesh::prev(c));
      if (boundary.count(std::uint64_t{a} << 32 | b) == 0)
        return name + " has the boundary edge " + num(a) + " -> " + num(b) +
               ", which is on none of its sides";
    }
  if (boundary_edges != boundary.size())
    return name + "'s sides hold " + num(boundary.size()) + " edges but its boundary has " +
           num(boundary_edges);
  // A topological disk: connected across its own edges, V - E + F = 1.
  std::unordered_set<Index> seen{patch.faces.front()};
  std::vector<Index> stack{patch.faces.front()};
  while (!stack.empty()) {
    const Index f = stack.back();
    stack.pop_back();
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index o = mesh.opposite(c);
      if (o == kInvalid || partition.face_patch[Mesh::face(o)] != p) continue;
      if (seen.insert(Mesh::face(o)).second) stack.push_back(Mesh::face(o));
    }
  }
  if (seen.size() != patch.faces.size()) return name + " is not connected";
  const long long chi = (long long)vertices.size() - (long long)(edges2 / 2) + (long long)patch.faces.size();
  if (chi != 1) return name + " has Euler characteristic " + std::to_string(chi) + ", not 1 (not a disk)";
  return {};
}

}  // namespace

std::string base_partition_defect(const Mesh& mesh, const BasePartition& partition) {
  const Index nf = mesh.num_faces();
  if (partition.face_patch.size() != nf) return "face_patch does not have one entry per face";
  std::vector<char> listed(nf, 0);
  for (std::size_t p = 0; p < partition.patches.size(); ++p) {
    const auto& faces = partition.patches[p].faces;
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const Index f = faces[i];
      if (f >= nf) return patch_name(p) + " has a face out of range";
      if (i > 0 && !(faces[i - 1] < f)) return patch_name(p) + "'s faces are not ascending";
      if (listed[f]) return "face " + num(f) + " is listed twice";
      listed[f] = 1;
      if (partition.face_patch[f] != p)
        return "face_patch of face " + num(f) + " is not " + patch_name(p) + ", which lists it";
    }
  }
  for (Index f = 0; f < nf; ++f)
    if (!listed[f]) return "face " + num(f) + " is in no patch";
  if (std::string d = sides_defect(mesh, partition); !d.empty()) return d;
  // Every side separates two patches (or borders the mesh boundary): none runs inside a patch.
  for (std::size_t s = 0; s < partition.sides.size(); ++s) {
    const BaseSide& side = partition.sides[s];
    for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i) {
      Index c = mesh.find_half_edge(side.vertices[i], side.vertices[i + 1]);
      if (c == kInvalid) c = mesh.opposite(mesh.find_half_edge(side.vertices[i + 1], side.vertices[i]));
      const Index o = c == kInvalid ? kInvalid : mesh.opposite(c);
      if (c != kInvalid && o != kInvalid &&
          partition.face_patch[Mesh::face(c)] == partition.face_patch[Mesh::face(o)])
        return side_name(s) + " runs inside " + patch_name(partition.face_patch[Mesh::face(c)]) +
               " at its edge " + num(i);
    }
  }
  for (std::size_t p = 0; p < partition.patches.size(); ++p)
    if (std::string d = patch_defect(mesh, partition, p); !d.empty()) return d;
  return {};
}

std::string layout_mismatch(const BasePartition& a, const BasePartition& b) {
  if (a.corner_vertex.size() != b.corner_vertex.size())
    return num(a.corner_vertex.size()) + " base corners against " + num(b.corner_vertex.size());
  if (a.sides.size() != b.sides.size()) return num(a.sides.size()) + " sides against " + num(b.sides.size());
  if (a.patches.size() != b.patches.size())
    return num(a.patches.size()) + " patches against " + num(b.patches.size());
  for (std::size_t s = 0; s < a.sides.size(); ++s)
    if (a.sides[s].from != b.sides[s].from || a.sides[s].to != b.sides[s].to)
      return side_name(s) + " joins corners " + num(a.sides[s].from) + " -> " + num(a.sides[s].to) +
             " against " + num(b.sides[s].from) + " -> " + num(b.sides[s].to);
  for (std::size_t p = 0; p < a.patches.size(); ++p) {
    const BasePatch &x = a.patches[p], &y = b.patches[p];
    if (x.corners != y.corners) return patch_name(p) + " has different corners";
    if (x.sides != y.sides) return patch_name(p) + " has different sides";
    if (x.side_forward != y.side_forward)
      return patch_name(p) + " traverses its sides in different directions";
    if (a.is_tunnel_patch(Index(p)) != b.is_tunnel_patch(Index(p)))
      return patch_name(p) + " is a landmark tunnel's disk on one mesh only";
  }
  for (std::size_t s = 0; s < a.sides.size(); ++s)
    if (a.twin_of_side(Index(s)) != b.twin_of_side(Index(s)))
      return side_name(s) + " has different twins on a landmark tunnel";
  return {};
}

Index split_edge_in_partition(Mesh& mesh, BasePartition& partition, Index c, double t, double param) {
  assert(mesh.has_corner_table());
  const Index p = mesh.vertex(Mesh::next(c)), q = mesh.vertex(Mesh::prev(c));

  // The side holding p -> q (or q -> p) as consecutive vertices, and the position of the first.
  Index side = kInvalid;
  std::size_t at = 0;  // side.vertices[at], [at + 1] are the edge's ends
  const auto index_on = [&](Index s, Index v) -> std::size_t {
    const BaseSide& sd = partition.sides[s];
    if (partition.vertex_side[v] == s) {
      const auto it = std::lower_bound(sd.param.begin(), sd.param.end(), partition.vertex_param[v]);
      return std::size_t(it - sd.param.begin());
    }
    if (sd.vertices.front() == v) return 0;
    if (sd.vertices.back() == v) return sd.vertices.size() - 1;
    return std::numeric_limits<std::size_t>::max();
  };
  const auto try_side = [&](Index s) {
    if (side != kInvalid || s == kInvalid) return;
    const std::size_t i = index_on(s, p), j = index_on(s, q);
    const std::size_t none = std::numeric_limits<std::size_t>::max();
    if (i == none || j == none) return;
    const BaseSide& sd = partition.sides[s];
    if (i + 1 == j || j + 1 == i) {
      side = s;
      at = std::min(i, j);
    } else if (sd.from == sd.to && sd.vertices.size() > 2 && std::max(i, j) == sd.vertices.size() - 1 &&
               std::min(i, j) == 0) {
      // A closed side starts and ends at the same corner: vertex 0 is also its last vertex.
      const std::size_t other = i == 0 ? j : i;
      if (other == 1 || other + 2 == sd.vertices.size()) {
        side = s;
        at = other == 1 ? 0 : sd.vertices.size() - 2;
      }
    }
  };
  try_side(partition.vertex_side[p]);
  try_side(partition.vertex_side[q]);
  if (side == kInvalid && partition.vertex_corner[p] != kInvalid && partition.vertex_corner[q] != kInvalid)
    for (Index s = 0; s < partition.sides.size() && side == kInvalid; ++s)
      if (partition.sides[s].vertices.size() == 2) try_side(s);

  const Index o = mesh.opposite(c);
  const Index faces = mesh.num_faces();
  const std::array<Index, 2> parents = {Mesh::face(c), o == kInvalid ? kInvalid : Mesh::face(o)};
  const Index m = mesh.split_edge(c, t);
  for (Index f = faces; f < mesh.num_faces(); ++f) {
    const Index patch = partition.face_patch[parents[f - faces]];
    partition.face_patch.push_back(patch);
    partition.patches[patch].faces.push_back(f);  // new faces have the highest indices: still ascending
  }
  partition.vertex_corner.push_back(kInvalid);
  partition.vertex_side.push_back(kInvalid);
  partition.vertex_param.push_back(0.0);
  if (side == kInvalid) return m;

  BaseSide& sd = partition.sides[side];
  const double lo = sd.param[at], hi = sd.param[at + 1];
  // The new vertex is at fraction t from p; along the side it is at t from whichever end comes first.
  const double along = sd.vertices[at] == p ? t : 1.0 - t;
  double value = param >= 0 ? param : lo + along * (hi - lo);
  assert(param < 0 || (lo < param && param < hi));
  if (!(value > lo)) value = std::nextafter(lo, hi);
  if (!(value < hi)) value = std::nextafter(hi, lo);
  sd.vertices.insert(sd.vertices.begin() + std::ptrdiff_t(at + 1), m);
  sd.param.insert(sd.param.begin() + std::ptrdiff_t(at + 1), value);
  partition.vertex_side[m] = side;
  partition.vertex_param[m] = value;
  return m;
}

}  // namespace genusmap
