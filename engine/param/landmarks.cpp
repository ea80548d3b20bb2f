#include "landmarks.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <queue>
#include <tuple>
#include <utility>

#include <tbb/parallel_for.h>

#include "face_paths.h"
#include "geometry.h"
#include "parallel_tasks.h"

namespace genusmap {

namespace {

constexpr double kUnreachable = std::numeric_limits<double>::infinity();

std::string landmark_name(std::size_t k) { return "landmark " + std::to_string(k); }

std::vector<Index> faces_around(const Mesh& mesh, Index v) {
  std::vector<Index> out;
  const Index start = mesh.vertex_corner(v);
  if (start == kInvalid) return out;
  Index c = start;
  do {
    out.push_back(Mesh::face(c));
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
  return out;
}

/// One mesh of the pair while landmarks are inserted.
struct Layout {
  ParameterizedMesh* m;
  const char* role;  // "source" / "target"

  const Mesh& mesh() const { return m->reduction.mesh; }
  BasePartition& partition() const { return m->partition; }
  bool usable(Index f, Index patch) const {
    return m->partition.face_patch[f] == patch && !m->reduction.scaffold_face[f];
  }
};

/// Where a path may go: faces of `patch` off every scaffold, minus `blocked` faces, never across
/// the edge `blocked_edge`.
struct Region {
  const Layout& layout;
  Index patch;
  const std::vector<char>* blocked = nullptr;
  std::pair<Index, Index> blocked_edge{kInvalid, kInvalid};

  bool open(Index f) const { return layout.usable(f, patch) && !(blocked && (*blocked)[f]); }
  bool crossable(Index c) const {
    const Mesh& mesh = layout.mesh();
    const Index o = mesh.opposite(c);
    if (o == kInvalid || !open(Mesh::face(o))) return false;
    const Index u = mesh.vertex(Mesh::next(c)), w = mesh.vertex(Mesh::prev(c));
    return !((u == blocked_edge.first && w == blocked_edge.second) ||
             (u == blocked_edge.second && w == blocked_edge.first));
  }
  std::vector<Index> open_faces_around(Index v) const {
    std::vector<Index> out;
    for (Index f : faces_around(layout.mesh(), v))
      if (open(f)) out.push_back(f);
    return out;
  }
};

/// Centroid-to-centroid distance from the faces around `from` to every corner of the patch (the
/// nearest of its open faces); the ranking of corner choices.
std::vector<double> corner_distances(const Region& region, Index from, const std::vector<Index>& corners) {
  const Mesh& mesh = region.layout.mesh();
  std::vector<double> distance(mesh.num_faces(), kUnreachable);
  // Faces next to a corner: the search stops once every one of them is settled.
  std::vector<char> wanted(mesh.num_faces(), 0), settled(mesh.num_faces(), 0);
  std::size_t pending = 0;
  for (Index corner_vertex : corners)
    for (Index f : region.open_faces_around(corner_vertex)) pending += !wanted[f], wanted[f] = 1;
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (Index f : region.open_faces_around(from)) {
    distance[f] = (detail::centroid(mesh, f) - mesh.position(from)).norm();
    queue.emplace(distance[f], f);
  }
  while (!queue.empty() && pending > 0) {
    const auto [d, f] = queue.top();
    queue.pop();
    if (d > distance[f] || settled[f]) continue;
    settled[f] = 1;
    pending -= wanted[f];
    const Eigen::Vector3d cf = detail::centroid(mesh, f);
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      if (!region.crossable(c)) continue;
      const Index g = Mesh::face(mesh.opposite(c));
      const double nd = d + (detail::centroid(mesh, g) - cf).norm();
      if (nd < distance[g]) {
        distance[g] = nd;
        queue.emplace(nd, g);
      }
    }
  }
  std::vector<double> out;
  for (Index corner_vertex : corners) {
    double best = kUnreachable;
    for (Index f : region.open_faces_around(corner_vertex))
      best = std::min(best, distance[f] + (detail::centroid(mesh, f) - mesh.position(corner_vertex)).norm());
    out.push_back(best);
  }
  return out;
}

/// A path from a landmark to a corner, before the mesh is refined: a direct edge, or a face path.
struct Trace {
  bool direct = false;
  detail::FacePath path;
  std::vector<char> faces;  // #F: faces the path runs through
};

std::optional<Trace> trace(const Region& region, Index from, Index to) {
  const Mesh& mesh = region.layout.mesh();
  Trace out;
  out.faces.assign(mesh.num_faces(), 0);
  // An edge from the landmark (inside the patch, so on no side) to the corner.
  Index c = mesh.find_half_edge(from, to);
  if (c == kInvalid) c = mesh.find_half_edge(to, from);
  if (c != kInvalid && region.layout.usable(Mesh::face(c), region.patch) &&
      region.layout.usable(Mesh::face(mesh.opposite(c)), region.patch) &&
      std::pair<Index, Index>(std::minmax(from, to)) !=
          std::pair<Index, Index>(std::minmax(region.blocked_edge.first, region.blocked_edge.second))) {
    out.direct = true;
    return out;
  }
  const std::vector<Index> starts = region.open_faces_around(from);
  std::vector<char> target(mesh.num_faces(), 0);
  for (Index f : region.open_faces_around(to)) target[f] = 1;
  if (starts.empty()) return std::nullopt;
  out.path = detail::shortest_face_path(mesh, starts, target,
                                        [&](Index corner) { return region.crossable(corner); });
  if (out.path.reached == kInvalid || out.path.crossed.empty()) return std::nullopt;
  for (const auto& [u, w] : out.path.crossed) {
    Index e = mesh.find_half_edge(u, w);
    out.faces[Mesh::face(e)] = 1;
    out.faces[Mesh::face(mesh.opposite(e))] = 1;
  }
  return out;
}

/// Refines the mesh along a traced path and returns its edge path, keeping every per-face and
/// per-vertex table of the parameterized mesh in step.
std::vector<Index> embed(const Layout& layout, Index from, Index to, const Trace& t) {
  std::vector<Index> path{from};
  if (!t.direct) {
    Mesh& mesh = layout.m->reduction.mesh;
    GenusReduction& r = layout.m->reduction;
    for (const auto& [u, w] : t.path.crossed) {
      const Index corner = mesh.find_half_edge(u, w);
      const Index fa = Mesh::face(corner), fb = Mesh::face(mesh.opposite(corner));
      const Index v = split_edge_in_partition(mesh, layout.m->partition, corner, 0.5);
      r.scaffold_face.push_back(r.scaffold_face[fa]);
      r.scaffold_face.push_back(r.scaffold_face[fb]);
      r.scaffold_vertex.push_back(0);
      r.original_vertex.push_back(kInvalid);
      layout.m->silhouette.front_face.push_back(layout.m->silhouette.front_face[fa]);
      layout.m->silhouette.front_face.push_back(layout.m->silhouette.front_face[fb]);
      path.push_back(v);
    }
  }
  path.push_back(to);
  return path;
}

/// Appends side `from` -> `to` along an edge path (parameters by arc length) and records its inner
/// vertices in the per-vertex tables.
void add_side(const Mesh& mesh, BasePartition& partition, Index from, Index to,
              const std::vector<Index>& path) {
  BaseSide side;
  side.from = from;
  side.to = to;
  side.vertices = path;
  side.param = arc_length_params(mesh, side.vertices);
  const Index s = Index(partition.sides.size());
  for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i) {
    partition.vertex_side[side.vertices[i]] = s;
    partition.vertex_param[side.vertices[i]] = side.param[i];
  }
  partition.sides.push_back(std::move(side));
  if (!partition.twin_side.empty()) partition.twin_side.push_back(kInvalid);
}

/// Joins the layout across `patch`: a new side from1 -> corner a and a new side from2 -> corner b,
/// traced through the patch (the second avoiding the first), after which the patch is split in two
/// (the half left of the side towards a keeps the index). from1 and from2 are the vertices of base
/// corners corner1 and corner2 (the same vertex for a landmark vertex; a hole's two corners for a
/// landmark tunnel). False when the paths cannot be traced or do not split the patch.
bool join(const Layout& layout, Index patch, Index from1, Index corner1, Index a, Index from2, Index corner2,
          Index b) {
  BasePartition& partition = layout.partition();
  const Index va = partition.corner_vertex[a], vb = partition.corner_vertex[b];
  const Region free{layout, patch};
  const std::optional<Trace> first = trace(free, from1, va);
  if (!first) return false;
  Region avoiding{layout, patch, &first->faces};
  if (first->direct) avoiding.blocked_edge = {from1, va};
  const std::optional<Trace> second = trace(avoiding, from2, vb);
  if (!second) return false;

  const std::vector<Index> to_a = embed(layout, from1, va, *first);
  const std::vector<Index> to_b = embed(layout, from2, vb, *second);
  const Mesh& mesh = layout.mesh();
  std::vector<std::pair<Index, Index>> side_edges;
  add_side(mesh, partition, corner1, a, to_a);
  add_side(mesh, partition, corner2, b, to_b);
  for (const std::vector<Index>* path : {&to_a, &to_b})
    for (std::size_t i = 0; i + 1 < path->size(); ++i)
      side_edges.push_back(std::minmax((*path)[i], (*path)[i + 1]));
  std::sort(side_edges.begin(), side_edges.end());
  auto on_new_side = [&](Index u, Index w) {
    return std::binary_search(side_edges.begin(), side_edges.end(),
                              std::pair<Index, Index>(std::minmax(u, w)));
  };

  // The half left of the first edge towards a, by a flood over the patch's faces.
  const Index seed = Mesh::face(mesh.find_half_edge(to_a[0], to_a[1]));
  const Index split_off = Index(partition.patches.size());
  std::vector<char> left(mesh.num_faces(), 0);
  std::vector<Index> stack{seed};
  left[seed] = 1;
  while (!stack.empty()) {
    const Index f = stack.back();
    stack.pop_back();
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index o = mesh.opposite(c);
      if (o == kInvalid) continue;
      const Index g = Mesh::face(o);
      if (left[g] || partition.face_patch[g] != patch) continue;
      if (on_new_side(mesh.vertex(Mesh::next(c)), mesh.vertex(Mesh::prev(c)))) continue;
      left[g] = 1;
      stack.push_back(g);
    }
  }
  bool any_right = false;
  for (Index f = 0; f < mesh.num_faces(); ++f)
    if (partition.face_patch[f] == patch && !left[f]) {
      partition.face_patch[f] = split_off;
      any_right = true;
    }
  partition.patches.emplace_back();
  if (!partition.tunnel_patch.empty()) partition.tunnel_patch.push_back(0);
  rebuild_patch_boundaries(mesh, partition);
  return any_right;
}

/// Landmark `vertex` joined to corners a and b of `patch` as a new base corner.
bool insert(const Layout& layout, Index vertex, Index patch, Index a, Index b) {
  BasePartition& partition = layout.partition();
  const Index corner = Index(partition.corner_vertex.size());
  partition.corner_vertex.push_back(vertex);
  partition.vertex_corner[vertex] = corner;
  return join(layout, patch, vertex, corner, a, vertex, corner, b);
}

/// Patch of a vertex strictly inside a patch (every face around it in that patch).
Index patch_of(const Layout& layout, Index v) {
  return layout.partition().face_patch[faces_around(layout.mesh(), v).front()];
}

void check_vertex(const Layout& layout, std::size_t k, Index v) {
  const ParameterizedMesh& m = *layout.m;
  const std::string who = landmark_name(k) + ": " + layout.role + " vertex " + std::to_string(v);
  if (v == kInvalid || v >= m.input_vertices)
    throw LandmarkError(who + " is out of range (the " + layout.role + " has " +
                        std::to_string(m.input_vertices) + " vertices)");
  const BasePartition& p = m.partition;
  if (p.vertex_corner[v] != kInvalid && p.vertex_corner[v] >= 4)
    throw LandmarkError(who +
                        " is already a base corner (a silhouette landmark or a landmark tunnel's corner)");
  if (p.vertex_side[v] != kInvalid && p.twin_of_side(p.vertex_side[v]) != kInvalid)
    throw LandmarkError(who +
                        " lies on a landmark tunnel's loop; its landmarks are the loop's corners: choose a "
                        "vertex next to it");
  // A silhouette corner is checked against its partner by the caller.
  if (p.vertex_side[v] != kInvalid)
    throw LandmarkError(who +
                        " lies on the constrained silhouette as traced: make the pair a silhouette landmark "
                        "(\"on_silhouette\": true) or choose a vertex next to it");
  if (p.vertex_corner[v] != kInvalid) return;
  for (Index f : faces_around(m.reduction.mesh, v))
    if (m.reduction.scaffold_face[f])
      throw LandmarkError(who + " lies on a tunnel loop that is cut and filled; choose a vertex next to it");
}

/// With the constrained silhouette, both vertices of a pair must lie in the same region.
void check_regions(const std::array<Layout, 2>& layouts, std::span<const LandmarkPair> pairs) {
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Index vs = pairs[k].source, vt = pairs[k].target;
    if (vs >= layouts[0].m->input_vertices || vt >= layouts[1].m->input_vertices) continue;  // reported later
    const auto& fs = layouts[0].m->silhouette.front_face;
    const auto& ft = layouts[1].m->silhouette.front_face;
    const std::vector<Index> as = faces_around(layouts[0].mesh(), vs),
                             at = faces_around(layouts[1].mesh(), vt);
    if (as.empty() || at.empty()) continue;
    // On the silhouette (faces of both regions around it): reported by check_vertex.
    auto region_of = [](const std::vector<char>& front, const std::vector<Index>& faces) {
      int r = front[faces.front()] ? 0 : 1;
      for (Index f : faces)
        if ((front[f] ? 0 : 1) != r) return -1;
      return r;
    };
    const int rs = region_of(fs, as), rt = region_of(ft, at);
    if (rs < 0 || rt < 0 || rs == rt) continue;
    auto region = [](int r) { return r == 0 ? "front" : "back"; };
    throw LandmarkError(
        landmark_name(k) + ": in the " + region(rs) + " region on the source but the " + region(rt) +
        " region on the target (with the constrained silhouette, both vertices of a pair must lie "
        "in the same region)");
  }
}

std::string tunnel_name(std::size_t k) { return "landmark tunnel " + std::to_string(k); }

/// Distance from p to the polygon of a closed vertex loop.
double loop_distance(const Mesh& mesh, const std::vector<Index>& loop, const Eigen::Vector3d& p) {
  double best = kUnreachable;
  for (std::size_t j = 0; j < loop.size(); ++j) {
    const Eigen::Vector3d a = mesh.position(loop[j]), b = mesh.position(loop[(j + 1) % loop.size()]);
    const Eigen::Vector3d d = b - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * d - p).norm());
  }
  return best;
}

/// The loop vertices highest and lowest on screen (ties: the lower loop position; a loop at one
/// height takes the vertex half way round as its low one).
std::pair<std::size_t, std::size_t> extreme_positions(const Mesh& mesh, const std::vector<Index>& loop,
                                                      const Orientation& orientation) {
  const Eigen::Vector3d up = orientation.rotation.row(1).transpose();
  std::size_t hi = 0, lo = 0;
  for (std::size_t j = 1; j < loop.size(); ++j) {
    const double y = up.dot(mesh.position(loop[j]));
    if (y > up.dot(mesh.position(loop[hi]))) hi = j;
    if (y < up.dot(mesh.position(loop[lo]))) lo = j;
  }
  if (hi == lo) lo = (hi + loop.size() / 2) % loop.size();
  return {hi, lo};
}

/// A tunnel's corners on one mesh as positions on its loop (patches[2 loop].boundary), in the
/// order given (chosen points snapped to the nearest loop vertex), or the automatic two.
std::vector<std::size_t> corner_positions(const GenusReduction& r, Index loop,
                                          const std::optional<std::vector<Eigen::Vector3d>>& chosen,
                                          const Orientation& orientation, std::size_t tunnel,
                                          const char* role) {
  const std::vector<Index>& b0 = r.patches[2 * loop].boundary;
  if (!chosen) {
    const auto [hi, lo] = extreme_positions(r.mesh, b0, orientation);
    return {hi, lo};
  }
  if (chosen->size() < 2)
    throw LandmarkError(tunnel_name(tunnel) + ": a tunnel has at least two " + role + " corners");
  std::vector<std::size_t> out;
  for (const Eigen::Vector3d& p : *chosen) {
    std::size_t best = 0;
    for (std::size_t j = 1; j < b0.size(); ++j)
      if ((r.mesh.position(b0[j]) - p).squaredNorm() < (r.mesh.position(b0[best]) - p).squaredNorm())
        best = j;
    if (std::find(out.begin(), out.end(), best) != out.end())
      throw LandmarkError(tunnel_name(tunnel) + ": two " + role +
                          " corners snap to the same vertex of the loop");
    out.push_back(best);
  }
  return out;
}

/// The corners (indices into `positions`) in the order the disk of copy `copy` meets them along its
/// own boundary, from corner 0: copy 0's disk runs down the loop order, copy 1's up it.
std::vector<std::size_t> disk_order(const std::vector<std::size_t>& positions, std::size_t n,
                                    std::size_t copy) {
  std::vector<std::size_t> order(positions.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto key = [&](std::size_t i) {
    return copy == 0 ? (positions[0] + n - positions[i]) % n : (positions[i] + n - positions[0]) % n;
  };
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return key(x) < key(y); });
  return order;
}

/// Carves the two scaffold disks of loop `loop` out of their regions as patches of their own.
/// roles[r]: the copy playing role r (the pairing with the other mesh). Per role, in role order:
/// its corners (corner i of `positions` is corner base + m r + i), its sides around its disk from
/// corner 0 (each stored from its lower-numbered corner, so a side and its twin on the other copy
/// have the same vertex positions in the same order), its disk patch.
void carve_tunnel(ParameterizedMesh& m, Index loop, const std::vector<std::size_t>& positions,
                  const std::array<std::size_t, 2>& roles) {
  GenusReduction& r = m.reduction;
  BasePartition& partition = m.partition;
  const Mesh& mesh = r.mesh;
  r.patches[2 * loop].landmark = r.patches[2 * loop + 1].landmark = true;
  const std::vector<Index>& b0 = r.patches[2 * loop].boundary;
  const std::vector<Index>& b1 = r.patches[2 * loop + 1].boundary;
  const std::size_t n = b0.size(), corners = positions.size();
  auto at = [&](std::size_t copy, std::size_t j) { return copy == 0 ? b0[j] : b1[(n - j) % n]; };
  if (partition.twin_side.empty()) partition.twin_side.assign(partition.sides.size(), kInvalid);
  if (partition.tunnel_patch.empty()) partition.tunnel_patch.assign(partition.patches.size(), 0);
  const Index base = Index(partition.corner_vertex.size());
  std::array<std::vector<Index>, 2>
      side_of_arc;  // per role, per arc (named by the corner it starts at, down the loop)
  for (std::size_t role = 0; role < 2; ++role) {
    const std::size_t copy = roles[role];
    for (std::size_t i = 0; i < corners; ++i) {
      const Index v = at(copy, positions[i]);
      partition.vertex_corner[v] = Index(partition.corner_vertex.size());
      partition.corner_vertex.push_back(v);
    }
    const std::vector<std::size_t> order = disk_order(positions, n, copy);
    side_of_arc[role].assign(corners, kInvalid);
    for (std::size_t t = 0; t < corners; ++t) {
      // The arc from corner a to corner b along this disk: down the loop on copy 0, up on copy 1.
      const std::size_t a = order[t], b = order[(t + 1) % corners];
      const int step = copy == 0 ? -1 : +1;
      std::vector<Index> path;
      for (std::size_t j = positions[a];; j = (j + n + step) % n) {
        path.push_back(at(copy, j));
        if (j == positions[b]) break;
      }
      // Stored from the lower-numbered corner, on both copies and both meshes alike; named by the
      // corner it starts at down the loop (the same arc on the other copy has the same name).
      if (a > b) std::reverse(path.begin(), path.end());
      side_of_arc[role][copy == 0 ? a : b] = Index(partition.sides.size());
      add_side(mesh, partition, base + Index(corners * role + std::min(a, b)),
               base + Index(corners * role + std::max(a, b)), path);
    }
    const ScaffoldPatch& disk = r.patches[2 * loop + copy];
    const Index patch = Index(partition.patches.size());
    partition.patches.emplace_back();
    partition.tunnel_patch.push_back(1);
    for (Index f = disk.first_face; f < disk.first_face + disk.face_count; ++f)
      partition.face_patch[f] = patch;
  }
  for (std::size_t a = 0; a < corners; ++a) {
    partition.twin_side[side_of_arc[0][a]] = side_of_arc[1][a];
    partition.twin_side[side_of_arc[1][a]] = side_of_arc[0][a];
  }
}

/// The patch around a hole: the one across its disk's first side.
Index patch_around(const Layout& layout, Index disk_patch) {
  const BasePartition& partition = layout.partition();
  const Index s = partition.patches[disk_patch].sides.front();
  const BaseSide& side = partition.sides[s];
  const Mesh& mesh = layout.mesh();
  const Index left = Mesh::face(mesh.find_half_edge(side.vertices[0], side.vertices[1]));
  const Index right = Mesh::face(mesh.find_half_edge(side.vertices[1], side.vertices[0]));
  return partition.face_patch[left] == disk_patch ? partition.face_patch[right] : partition.face_patch[left];
}

}  // namespace

std::vector<TunnelPair> resolve_landmark_tunnels(std::span<const LandmarkTunnel> tunnels,
                                                 const GenusReduction& source, const GenusReduction& target) {
  std::vector<TunnelPair> out;
  for (const GenusReduction* r : {&source, &target}) {
    const std::size_t loops = r->patches.size() / 2;
    if (tunnels.size() > loops)
      throw LandmarkError(std::to_string(tunnels.size()) + " landmark tunnel" +
                          (tunnels.size() == 1 ? "" : "s") + " but the " +
                          (r == &source ? "source" : "target") + " has " + std::to_string(loops) +
                          " tunnel loop" + (loops == 1 ? "" : "s") + " (genus " + std::to_string(loops) +
                          "): a landmark tunnel needs a tunnel on each mesh");
  }
  for (std::size_t k = 0; k < tunnels.size(); ++k) {
    TunnelPair pair;
    for (int side = 0; side < 2; ++side) {
      const GenusReduction& r = side == 0 ? source : target;
      const TunnelRef& ref = side == 0 ? tunnels[k].source : tunnels[k].target;
      const char* role = side == 0 ? "source" : "target";
      const Index loops = Index(r.patches.size() / 2);
      Index loop = ref.loop;
      if (ref.point) {
        const double diagonal = bounding_box_diagonal(r.mesh);
        double best = kUnreachable;
        for (Index i = 0; i < loops; ++i) {
          const double d = loop_distance(r.mesh, r.patches[2 * i].boundary, *ref.point);
          if (d < best) best = d, loop = i;
        }
        if (best > kTunnelPointTolerance * diagonal)
          throw LandmarkError(tunnel_name(k) + ": the " + role + " point is " + std::to_string(best) +
                              " from the nearest tunnel loop, farther than the tolerance " +
                              std::to_string(kTunnelPointTolerance * diagonal) +
                              " (10% of the bounding-box diagonal)");
      } else if (loop >= loops) {
        throw LandmarkError(tunnel_name(k) + ": " + role + " loop " + std::to_string(loop) +
                            " is out of range (the " + role + " has " + std::to_string(loops) +
                            " tunnel loop" + (loops == 1 ? "" : "s") +
                            ", numbered as `genusmap loops` prints them)");
      }
      (side == 0 ? pair.source : pair.target) = loop;
      (side == 0 ? pair.source_corners : pair.target_corners) = ref.corners;
      for (std::size_t j = 0; j < out.size(); ++j)
        if ((side == 0 ? out[j].source : out[j].target) == loop)
          throw LandmarkError("landmark tunnels " + std::to_string(j) + " and " + std::to_string(k) +
                              ": the same " + role + " loop " + std::to_string(loop) + " twice");
    }
    out.push_back(pair);
  }
  return out;
}

void add_landmark_tunnels(ParameterizedMesh& source, ParameterizedMesh& target,
                          std::span<const TunnelPair> tunnels, const Orientation& source_orientation,
                          const Orientation& target_orientation, std::span<const LandmarkPair> pending) {
  if (tunnels.empty()) return;
  const std::array<Layout, 2> layouts{Layout{&source, "source"}, Layout{&target, "target"}};
  check_regions(layouts, pending);
  // Pair the copies by region: the copy of the source in each region with the target's there.
  std::vector<std::array<std::array<std::size_t, 2>, 2>> roles(
      tunnels.size());  // [tunnel][mesh][role] -> copy
  for (std::size_t k = 0; k < tunnels.size(); ++k) {
    std::array<std::array<int, 2>, 2> region{};  // [mesh][copy]
    for (int side = 0; side < 2; ++side) {
      const ParameterizedMesh& m = *layouts[side].m;
      const Index loop = side == 0 ? tunnels[k].source : tunnels[k].target;
      for (int copy = 0; copy < 2; ++copy)
        region[side][copy] = m.silhouette.front_face[m.reduction.patches[2 * loop + copy].first_face] ? 0 : 1;
    }
    roles[k][0] = {0, 1};
    if (region[1] == region[0]) {
      roles[k][1] = {0, 1};
    } else if (region[1][0] == region[0][1] && region[1][1] == region[0][0]) {
      roles[k][1] = {1, 0};
    } else {
      auto where = [](const std::array<int, 2>& r) {
        return r[0] == r[1] ? std::string(r[0] == 0 ? "both in the front region" : "both in the back region")
                            : std::string("one in each region");
      };
      throw LandmarkError(
          tunnel_name(k) + ": the two sides of the cut loop lie " + where(region[0]) + " on the source but " +
          where(region[1]) +
          " on the target; the constrained silhouette must separate them alike on both meshes "
          "(another view orientation may)");
    }
  }
  // Corner positions on each loop; both lists must run the same way round the tunnel.
  std::vector<std::array<std::vector<std::size_t>, 2>> positions(tunnels.size());
  for (std::size_t k = 0; k < tunnels.size(); ++k) {
    positions[k][0] = corner_positions(source.reduction, tunnels[k].source, tunnels[k].source_corners,
                                       source_orientation, k, "source");
    positions[k][1] = corner_positions(target.reduction, tunnels[k].target, tunnels[k].target_corners,
                                       target_orientation, k, "target");
    if (positions[k][0].size() != positions[k][1].size())
      throw LandmarkError(tunnel_name(k) + ": " + std::to_string(positions[k][0].size()) +
                          " source corners but " + std::to_string(positions[k][1].size()) +
                          " target corners");
    const std::size_t ns = source.reduction.patches[2 * tunnels[k].source].boundary.size();
    const std::size_t nt = target.reduction.patches[2 * tunnels[k].target].boundary.size();
    if (disk_order(positions[k][0], ns, roles[k][0][0]) != disk_order(positions[k][1], nt, roles[k][1][0]))
      throw LandmarkError(tunnel_name(k) +
                          ": its corners run round the tunnel in a different order on the target "
                          "than on the source");
  }
  detail::invoke_both(
      [&] {
        for (std::size_t k = 0; k < tunnels.size(); ++k)
          carve_tunnel(source, tunnels[k].source, positions[k][0], roles[k][0]);
        rebuild_patch_boundaries(source.mesh(), source.partition);
      },
      [&] {
        for (std::size_t k = 0; k < tunnels.size(); ++k)
          carve_tunnel(target, tunnels[k].target, positions[k][1], roles[k][1]);
        rebuild_patch_boundaries(target.mesh(), target.partition);
      });

  // Each hole in turn (tunnel, then role): joined by two sides to two distinct corners of the
  // region around it, shortest combined length first, keeping every hole and vertex landmark still
  // to come in the same patch on both meshes.
  const std::size_t holes = 2 * tunnels.size();
  const Index first_disk = Index(source.partition.patches.size() - holes);
  std::vector<Index> hole_corner;  // per hole: its first corner (its corners 0 and 1 join the layout)
  {
    std::size_t total = 0;
    for (const auto& p : positions) total += 2 * p[0].size();
    Index next = Index(source.partition.corner_vertex.size() - total);
    for (const auto& p : positions)
      for (int role = 0; role < 2; ++role) {
        hole_corner.push_back(next);
        next += Index(p[0].size());
      }
  }
  for (std::size_t h = 0; h < holes; ++h) {
    const Index disk = first_disk + Index(h);
    const Index hi = hole_corner[h], lo = hi + 1;
    const Index region = patch_around(layouts[0], disk);
    if (patch_around(layouts[1], disk) != region)
      throw TopologyError(
          "internal error: a landmark tunnel's hole lies in different patches on the two meshes");
    const std::vector<Index> corners = source.partition.patches[region].corners;
    std::array<std::array<std::vector<double>, 2>, 2> distance;  // [mesh][hi/lo] -> per corner
    tbb::parallel_for(0, 4, [&](int job) {
      const Layout& layout = layouts[job / 2];
      std::vector<Index> corner_vertices;
      for (Index c : layout.partition().patches[region].corners)
        corner_vertices.push_back(layout.partition().corner_vertex[c]);
      const Index from = layout.partition().corner_vertex[job % 2 == 0 ? hi : lo];
      distance[job / 2][job % 2] = corner_distances(Region{layout, region}, from, corner_vertices);
    });
    std::vector<std::tuple<double, Index, Index>> choices;
    for (std::size_t i = 0; i < corners.size(); ++i)
      for (std::size_t j = 0; j < corners.size(); ++j) {
        if (i == j) continue;
        const double length = distance[0][0][i] + distance[1][0][i] + distance[0][1][j] + distance[1][1][j];
        if (length < kUnreachable) choices.emplace_back(length, corners[i], corners[j]);
      }
    std::sort(choices.begin(), choices.end());
    bool placed = false;
    for (const auto& choice : choices) {
      const Index a = std::get<1>(choice), b = std::get<2>(choice);
      std::array<ParameterizedMesh, 2> copies;
      std::array<Layout, 2> trial = layouts;
      std::array<char, 2> joined{0, 0};
      auto attempt = [&](std::size_t side) {
        copies[side] = *layouts[side].m;
        trial[side].m = &copies[side];
        const BasePartition& p = copies[side].partition;
        joined[side] = join(trial[side], region, p.corner_vertex[hi], hi, a, p.corner_vertex[lo], lo, b);
      };
      detail::invoke_both([&] { attempt(0); }, [&] { attempt(1); });
      bool ok = joined[0] && joined[1];
      for (std::size_t later = h + 1; later < holes && ok; ++later)
        ok = patch_around(trial[0], first_disk + Index(later)) ==
             patch_around(trial[1], first_disk + Index(later));
      for (const LandmarkPair& pair : pending) {
        if (!ok) break;
        if (pair.source >= source.input_vertices || pair.target >= target.input_vertices) continue;
        const std::vector<Index> fs = faces_around(trial[0].mesh(), pair.source);
        const std::vector<Index> ft = faces_around(trial[1].mesh(), pair.target);
        if (fs.empty() || ft.empty()) continue;
        ok = trial[0].partition().face_patch[fs.front()] == trial[1].partition().face_patch[ft.front()];
      }
      if (!ok) continue;
      for (std::size_t side = 0; side < 2; ++side) *layouts[side].m = std::move(copies[side]);
      placed = true;
      break;
    }
    if (!placed)
      throw LandmarkError(
          tunnel_name(h / 2) +
          " could not be connected consistently: no pair of paths from the corners of its loop's " +
          (h % 2 == 0 ? "first" : "second") +
          " side to two corners of the region around it can be traced on both meshes without "
          "leaving another landmark in different patches");
  }
}

void add_landmark_vertices(ParameterizedMesh& source, ParameterizedMesh& target,
                           std::span<const LandmarkPair> pairs) {
  const std::array<Layout, 2> layouts{Layout{&source, "source"}, Layout{&target, "target"}};
  const std::size_t n = pairs.size();
  auto vertex_of = [&](std::size_t side, std::size_t k) {
    return side == 0 ? pairs[k].source : pairs[k].target;
  };
  for (std::size_t side = 0; side < 2; ++side) {
    std::vector<std::pair<Index, std::size_t>> used;
    for (std::size_t k = 0; k < n; ++k) {
      check_vertex(layouts[side], k, vertex_of(side, k));
      used.emplace_back(vertex_of(side, k), k);
    }
    std::sort(used.begin(), used.end());
    for (std::size_t i = 1; i < used.size(); ++i)
      if (used[i].first == used[i - 1].first)
        throw LandmarkError("landmarks " + std::to_string(used[i - 1].second) + " and " +
                            std::to_string(used[i].second) + ": the same " + layouts[side].role + " vertex " +
                            std::to_string(used[i].first) + " twice");
  }
  check_regions(layouts, pairs);
  std::vector<char> done(n, 0);
  // A pair of silhouette corners with the same screen label already maps exactly; any other use of
  // a silhouette corner would need the silhouette to pass through its partner.
  static constexpr const char* kCornerNames[4] = {"x_min", "y_max", "x_max", "y_min"};
  for (std::size_t k = 0; k < n; ++k) {
    const Index cs = source.partition.vertex_corner[pairs[k].source],
                ct = target.partition.vertex_corner[pairs[k].target];
    if (cs == kInvalid && ct == kInvalid) continue;
    if (cs != ct) {
      auto what = [&](const char* role, Index v, Index c) {
        return std::string(role) + " vertex " + std::to_string(v) +
               (c == kInvalid ? std::string(" is not a silhouette corner")
                              : " is silhouette corner " + std::string(kCornerNames[c]));
      };
      throw LandmarkError(
          landmark_name(k) + ": the " + what("source", pairs[k].source, cs) + " but the " +
          what("target", pairs[k].target, ct) +
          "; make the pair a silhouette landmark (\"on_silhouette\": true) or choose vertices next to it");
    }
    done[k] = 1;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (done[k]) continue;
    const Index ps = patch_of(layouts[0], pairs[k].source), pt = patch_of(layouts[1], pairs[k].target);
    if (ps != pt)  // landmark tunnels keep every pair in one patch (add_landmark_tunnels)
      throw LandmarkError(landmark_name(k) + ": in patch " + std::to_string(ps) +
                          " on the source but patch " + std::to_string(pt) + " on the target");
  }

  const std::size_t corner_pairs = std::size_t(std::count(done.begin(), done.end(), 1));
  // Per landmark and mesh: distances to the corners of its patch (recomputed when the patch splits).
  std::vector<std::array<std::vector<double>, 2>> distances(n);
  std::vector<char> stale(n, 1);
  for (std::size_t inserted = corner_pairs; inserted < n; ++inserted) {
    tbb::parallel_for(std::size_t(0), 2 * n, [&](std::size_t job) {
      const std::size_t k = job / 2, side = job % 2;
      if (done[k] || !stale[k]) return;
      const Layout& layout = layouts[side];
      const Index patch = patch_of(layout, vertex_of(side, k));
      std::vector<Index> corners;
      for (Index c : layout.partition().patches[patch].corners)
        corners.push_back(layout.partition().corner_vertex[c]);
      distances[k][side] = corner_distances(Region{layout, patch}, vertex_of(side, k), corners);
    });
    for (std::size_t k = 0; k < n; ++k) stale[k] = 0;

    // Every (landmark, corner a, corner b) choice, shortest combined length first.
    std::vector<std::tuple<double, std::size_t, Index, Index>> choices;
    std::size_t first_pending = n;
    for (std::size_t k = 0; k < n; ++k) {
      if (done[k]) continue;
      first_pending = std::min(first_pending, k);
      const Index patch = patch_of(layouts[0], pairs[k].source);
      const auto& corners = source.partition.patches[patch].corners;
      for (std::size_t i = 0; i < corners.size(); ++i)
        for (std::size_t j = i + 1; j < corners.size(); ++j) {
          const double length =
              distances[k][0][i] + distances[k][0][j] + distances[k][1][i] + distances[k][1][j];
          if (length < kUnreachable)
            choices.emplace_back(length, k, std::min(corners[i], corners[j]),
                                 std::max(corners[i], corners[j]));
        }
    }
    std::sort(choices.begin(), choices.end());

    bool placed = false;
    for (const auto& choice : choices) {
      // Plain variables, not a structured binding: the lambdas below use them, which clang 14 refuses.
      const std::size_t k = std::get<1>(choice);
      const Index a = std::get<2>(choice), b = std::get<3>(choice);
      const Index patch = patch_of(layouts[0], pairs[k].source);
      std::vector<std::size_t> others;
      for (std::size_t j = 0; j < n; ++j)
        if (!done[j] && j != k && patch_of(layouts[0], pairs[j].source) == patch) others.push_back(j);
      // On copies, so that a discarded choice leaves both meshes as they were; the two meshes side
      // by side.
      std::array<ParameterizedMesh, 2> copies;
      std::array<Layout, 2> trial = layouts;
      std::array<char, 2> inserted{0, 0};
      auto attempt = [&](std::size_t side) {
        copies[side] = *layouts[side].m;
        trial[side].m = &copies[side];
        inserted[side] = insert(trial[side], vertex_of(side, k), patch, a, b);
      };
      detail::invoke_both([&] { attempt(0); }, [&] { attempt(1); });
      bool ok = inserted[0] && inserted[1];
      // The landmarks still to come must fall in the same half on both meshes.
      for (std::size_t j : others)
        ok = ok && patch_of(trial[0], pairs[j].source) == patch_of(trial[1], pairs[j].target);
      if (!ok) continue;
      for (std::size_t side = 0; side < 2; ++side) *layouts[side].m = std::move(copies[side]);
      done[k] = 1;
      for (std::size_t j : others) stale[j] = 1;
      placed = true;
      break;
    }
    if (!placed)
      throw LandmarkError(
          landmark_name(first_pending) +
          " could not be connected consistently: no pair of paths to two corners of its patch can "
          "be traced on both meshes without leaving another landmark in different halves");
  }
  // Corners were added in the greedy order; they are renumbered in the order of the pairs.
  std::vector<std::size_t> added;
  for (std::size_t k = 0; k < n; ++k)
    if (source.partition.vertex_corner[pairs[k].source] >= 4) added.push_back(k);
  for (std::size_t side = 0; side < 2; ++side) {
    BasePartition& partition = layouts[side].partition();
    const std::size_t first = partition.corner_vertex.size() - added.size();
    std::vector<Index> renumber(partition.corner_vertex.size());
    for (std::size_t c = 0; c < renumber.size(); ++c) renumber[c] = Index(c);
    for (std::size_t i = 0; i < added.size(); ++i)
      renumber[partition.vertex_corner[vertex_of(side, added[i])]] = Index(first + i);
    for (std::size_t i = 0; i < added.size(); ++i) {
      partition.corner_vertex[first + i] = vertex_of(side, added[i]);
      partition.vertex_corner[vertex_of(side, added[i])] = Index(first + i);
    }
    for (BaseSide& s : partition.sides) {
      s.from = renumber[s.from];
      s.to = renumber[s.to];
    }
    rebuild_patch_boundaries(layouts[side].mesh(), partition);
  }
}

namespace {

/// Removes side s (and the patch on its right, merged into the one on its left) from a partition,
/// renumbering the later sides and patches.
void remove_side(const Mesh& mesh, BasePartition& partition, Index s, Index keep, Index gone) {
  const BaseSide& side = partition.sides[s];
  for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i) {
    partition.vertex_side[side.vertices[i]] = kInvalid;
    partition.vertex_param[side.vertices[i]] = 0;
  }
  for (Index& p : partition.face_patch) {
    if (p == gone) p = keep;
    if (p > gone) --p;
  }
  partition.patches.erase(partition.patches.begin() + gone);
  if (!partition.tunnel_patch.empty()) partition.tunnel_patch.erase(partition.tunnel_patch.begin() + gone);
  partition.sides.erase(partition.sides.begin() + s);
  for (Index& v : partition.vertex_side)
    if (v != kInvalid && v > s) --v;
  if (!partition.twin_side.empty()) {
    partition.twin_side.erase(partition.twin_side.begin() + s);
    for (Index& t : partition.twin_side)
      if (t != kInvalid && t > s) --t;
  }
  rebuild_patch_boundaries(mesh, partition);
}

double path_length(const Mesh& mesh, const std::vector<Index>& path) {
  double length = 0;
  for (std::size_t i = 1; i < path.size(); ++i)
    length += (mesh.position(path[i]) - mesh.position(path[i - 1])).norm();
  return length;
}

}  // namespace

std::size_t merge_landmark_patches(ParameterizedMesh& source, ParameterizedMesh& target,
                                   std::size_t fixed_sides) {
  std::size_t removed = 0;
  for (;;) {
    const BasePartition& layout = source.partition;  // the same on both meshes
    const Mesh& mesh = source.mesh();
    std::vector<std::size_t> degree(layout.corner_vertex.size(), 0);
    for (const BaseSide& side : layout.sides) ++degree[side.from], ++degree[side.to];
    // The patches left and right of each side.
    auto patches_of = [&](Index s) {
      const auto& v = layout.sides[s].vertices;
      return std::pair{layout.face_patch[Mesh::face(mesh.find_half_edge(v[0], v[1]))],
                       layout.face_patch[Mesh::face(mesh.find_half_edge(v[1], v[0]))]};
    };
    Index best = kInvalid;
    double best_length = -1;
    for (Index s = Index(fixed_sides); s < layout.sides.size(); ++s) {
      const BaseSide& side = layout.sides[s];
      if (layout.twin_of_side(s) != kInvalid || degree[side.from] < 3 || degree[side.to] < 3) continue;
      const auto [left, right] = patches_of(s);
      if (left == right || layout.is_tunnel_patch(left) || layout.is_tunnel_patch(right)) continue;
      const BasePatch &a = layout.patches[left], &b = layout.patches[right];
      std::size_t shared_sides = 0, shared_corners = 0;
      for (Index t : a.sides) shared_sides += std::count(b.sides.begin(), b.sides.end(), t) > 0;
      for (Index c : a.corners) shared_corners += std::count(b.corners.begin(), b.corners.end(), c) > 0;
      if (shared_sides != 1 || shared_corners != 2) continue;
      const double length =
          path_length(mesh, side.vertices) + path_length(target.mesh(), target.partition.sides[s].vertices);
      if (length > best_length) best_length = length, best = s;
    }
    if (best == kInvalid) return removed;
    const auto [left, right] = patches_of(best);
    const Index keep = std::min(left, right), gone = std::max(left, right);
    for (ParameterizedMesh* m : {&source, &target}) remove_side(m->mesh(), m->partition, best, keep, gone);
    ++removed;
  }
}

}  // namespace genusmap
