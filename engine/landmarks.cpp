#include "landmarks.h"

#include <algorithm>
#include <limits>
#include <optional>
#include <queue>
#include <tuple>
#include <utility>

#include <tbb/parallel_for.h>

#include "face_paths.h"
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
  out.path = detail::shortest_face_path(mesh, starts, target, [&](Index corner) { return region.crossable(corner); });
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

/// Landmark `vertex` joined to corners a and b of `patch`: the mesh refined, the corner and two
/// sides added, the patch split in two (the half left of the side towards a keeps the index).
/// False when the paths cannot be traced or do not split the patch.
bool insert(const Layout& layout, Index vertex, Index patch, Index a, Index b) {
  BasePartition& partition = layout.partition();
  const Index va = partition.corner_vertex[a], vb = partition.corner_vertex[b];
  const Region free{layout, patch};
  const std::optional<Trace> first = trace(free, vertex, va);
  if (!first) return false;
  Region avoiding{layout, patch, &first->faces};
  if (first->direct) avoiding.blocked_edge = {vertex, va};
  const std::optional<Trace> second = trace(avoiding, vertex, vb);
  if (!second) return false;

  const std::vector<Index> to_a = embed(layout, vertex, va, *first);
  const std::vector<Index> to_b = embed(layout, vertex, vb, *second);
  const Mesh& mesh = layout.mesh();
  const Index corner = Index(partition.corner_vertex.size());
  partition.corner_vertex.push_back(vertex);
  partition.vertex_corner[vertex] = corner;
  std::vector<std::pair<Index, Index>> side_edges;
  for (const auto& [path, end] : {std::pair{&to_a, a}, std::pair{&to_b, b}}) {
    BaseSide side;
    side.from = corner;
    side.to = end;
    side.vertices = *path;
    side.param = arc_length_params(mesh, side.vertices);
    const Index s = Index(partition.sides.size());
    for (std::size_t i = 1; i + 1 < side.vertices.size(); ++i) {
      partition.vertex_side[side.vertices[i]] = s;
      partition.vertex_param[side.vertices[i]] = side.param[i];
    }
    for (std::size_t i = 0; i + 1 < side.vertices.size(); ++i)
      side_edges.push_back(std::minmax(side.vertices[i], side.vertices[i + 1]));
    partition.sides.push_back(std::move(side));
  }
  std::sort(side_edges.begin(), side_edges.end());
  auto on_new_side = [&](Index u, Index w) {
    return std::binary_search(side_edges.begin(), side_edges.end(), std::pair<Index, Index>(std::minmax(u, w)));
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
  rebuild_patch_boundaries(mesh, partition);
  return any_right;
}

/// Patch of a vertex strictly inside a patch (every face around it in that patch).
Index patch_of(const Layout& layout, Index v) {
  return layout.partition().face_patch[faces_around(layout.mesh(), v).front()];
}

void check_vertex(const Layout& layout, std::size_t k, Index v) {
  const ParameterizedMesh& m = *layout.m;
  const std::string who = landmark_name(k) + ": " + layout.role + " vertex " + std::to_string(v);
  if (v == kInvalid || v >= m.input_vertices)
    throw LandmarkError(who + " is out of range (the " + layout.role + " has " + std::to_string(m.input_vertices) +
                        " vertices)");
  const BasePartition& p = m.partition;
  // A silhouette corner is checked against its partner by the caller.
  if (p.vertex_side[v] != kInvalid)
    throw LandmarkError(who + " lies on the constrained silhouette; landmarks on the silhouette are not supported "
                              "yet: choose a vertex next to it");
  if (p.vertex_corner[v] != kInvalid) return;
  for (Index f : faces_around(m.reduction.mesh, v))
    if (m.reduction.scaffold_face[f])
      throw LandmarkError(who + " lies on a tunnel loop that is cut and filled; choose a vertex next to it");
}

}  // namespace

void add_landmark_vertices(ParameterizedMesh& source, ParameterizedMesh& target, std::span<const LandmarkPair> pairs) {
  const std::array<Layout, 2> layouts{Layout{&source, "source"}, Layout{&target, "target"}};
  const std::size_t n = pairs.size();
  auto vertex_of = [&](std::size_t side, std::size_t k) { return side == 0 ? pairs[k].source : pairs[k].target; };
  for (std::size_t side = 0; side < 2; ++side) {
    std::vector<std::pair<Index, std::size_t>> used;
    for (std::size_t k = 0; k < n; ++k) {
      check_vertex(layouts[side], k, vertex_of(side, k));
      used.emplace_back(vertex_of(side, k), k);
    }
    std::sort(used.begin(), used.end());
    for (std::size_t i = 1; i < used.size(); ++i)
      if (used[i].first == used[i - 1].first)
        throw LandmarkError("landmarks " + std::to_string(used[i - 1].second) + " and " + std::to_string(used[i].second) +
                            ": the same " + layouts[side].role + " vertex " + std::to_string(used[i].first) + " twice");
  }
  std::vector<char> done(n, 0);
  // A pair of silhouette corners with the same screen label already maps exactly; any other use of
  // a silhouette corner would need the silhouette to pass through its partner.
  static constexpr const char* kCornerNames[4] = {"x_min", "y_max", "x_max", "y_min"};
  for (std::size_t k = 0; k < n; ++k) {
    const Index cs = source.partition.vertex_corner[pairs[k].source], ct = target.partition.vertex_corner[pairs[k].target];
    if (cs == kInvalid && ct == kInvalid) continue;
    if (cs != ct) {
      auto what = [&](const char* role, Index v, Index c) {
        return std::string(role) + " vertex " + std::to_string(v) +
               (c == kInvalid ? std::string(" is not a silhouette corner") : " is silhouette corner " + std::string(kCornerNames[c]));
      };
      throw LandmarkError(landmark_name(k) + ": the " + what("source", pairs[k].source, cs) + " but the " +
                          what("target", pairs[k].target, ct) +
                          "; landmarks on the silhouette are not supported yet: choose vertices next to it");
    }
    done[k] = 1;
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (done[k]) continue;
    const Index ps = patch_of(layouts[0], pairs[k].source), pt = patch_of(layouts[1], pairs[k].target);
    if (ps != pt) {
      auto region = [](Index p) { return p == 0 ? "front" : "back"; };
      throw LandmarkError(landmark_name(k) + ": in the " + region(ps) + " region on the source but the " + region(pt) +
                          " region on the target (with the constrained silhouette, both vertices of a pair must "
                          "lie in the same region)");
    }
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
      for (Index c : layout.partition().patches[patch].corners) corners.push_back(layout.partition().corner_vertex[c]);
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
          const double length = distances[k][0][i] + distances[k][0][j] + distances[k][1][i] + distances[k][1][j];
          if (length < kUnreachable) choices.emplace_back(length, k, std::min(corners[i], corners[j]), std::max(corners[i], corners[j]));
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
      throw LandmarkError(landmark_name(first_pending) +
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

}  // namespace genusmap
