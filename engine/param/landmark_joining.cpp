#include "landmark_joining.h"

#include <algorithm>
#include <optional>
#include <queue>

#include "face_paths.h"
#include "geometry.h"
#include "parallel_tasks.h"

namespace genusmap::detail {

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
    distance[f] = (centroid(mesh, f) - mesh.position(from)).norm();
    queue.emplace(distance[f], f);
  }
  while (!queue.empty() && pending > 0) {
    const auto [d, f] = queue.top();
    queue.pop();
    if (d > distance[f] || settled[f]) continue;
    settled[f] = 1;
    pending -= wanted[f];
    const Eigen::Vector3d cf = centroid(mesh, f);
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      if (!region.crossable(c)) continue;
      const Index g = Mesh::face(mesh.opposite(c));
      const double nd = d + (centroid(mesh, g) - cf).norm();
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
      best = std::min(best, distance[f] + (centroid(mesh, f) - mesh.position(corner_vertex)).norm());
    out.push_back(best);
  }
  return out;
}

namespace {

/// A path from a landmark to a corner, before the mesh is refined: a direct edge, or a face path.
struct Trace {
  bool direct = false;
  FacePath path;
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
  out.path = shortest_face_path(mesh, starts, target, [&](Index corner) { return region.crossable(corner); });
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

}  // namespace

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
  // The second path's refinement can split an edge of the first when the first is a single edge
  // the second runs along (seen joining two landmark holes of a 100k-face plate): not a side, so
  // the choice is not taken (the caller tries the next, on copies).
  for (const std::vector<Index>* path : {&to_a, &to_b})
    for (std::size_t i = 0; i + 1 < path->size(); ++i)
      if (mesh.find_half_edge((*path)[i], (*path)[i + 1]) == kInvalid) return false;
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

bool try_on_copies(const std::array<Layout, 2>& layouts,
                   const std::function<bool(const Layout&, std::size_t)>& change,
                   const std::function<bool(const std::array<Layout, 2>&)>& consistent) {
  std::array<ParameterizedMesh, 2> copies;
  std::array<Layout, 2> trial = layouts;
  std::array<char, 2> changed{0, 0};
  auto attempt = [&](std::size_t side) {
    copies[side] = *layouts[side].m;
    trial[side].m = &copies[side];
    changed[side] = change(trial[side], side);
  };
  invoke_both([&] { attempt(0); }, [&] { attempt(1); });
  if (!(changed[0] && changed[1] && consistent(trial))) return false;
  for (std::size_t side = 0; side < 2; ++side) *layouts[side].m = std::move(copies[side]);
  return true;
}

}  // namespace genusmap::detail
