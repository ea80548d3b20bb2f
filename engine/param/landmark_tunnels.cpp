#include "landmarks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>

#include "geometry.h"
#include "landmark_joining.h"
#include "parallel_tasks.h"

namespace genusmap {

namespace {

using detail::add_side;
using detail::kUnreachable;
using detail::Layout;
using detail::Region;

std::string tunnel_name(std::size_t k) { return "landmark tunnel " + std::to_string(k); }
std::string hole_name(std::size_t k) { return "landmark hole " + std::to_string(k); }

/// The scaffold patch (index into r.patches) of hole disk `hole` (ScaffoldPatch::hole).
Index hole_patch(const GenusReduction& r, Index hole) {
  for (Index i = 0; i < r.patches.size(); ++i)
    if (r.patches[i].hole == hole) return i;
  return kInvalid;
}

Index hole_count(const GenusReduction& r) {
  return Index(std::count_if(r.patches.begin(), r.patches.end(),
                             [](const ScaffoldPatch& p) { return p.hole != kInvalid; }));
}

/// Distance from p to the closed polygon through the points point(0) ... point(n - 1).
template <class Point>
double polygon_distance(std::size_t n, const Point& point, const Eigen::Vector3d& p) {
  double best = kUnreachable;
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Vector3d a = point(j), d = point((j + 1) % n) - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * d - p).squaredNorm());
  }
  return std::sqrt(best);
}

/// Distance from p to the polygon of a closed vertex loop.
double loop_distance(const Mesh& mesh, const std::vector<Index>& loop, const Eigen::Vector3d& p) {
  return polygon_distance(
      loop.size(), [&](std::size_t j) { return mesh.position(loop[j]); }, p);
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

/// A tunnel's or hole's corners on one mesh as positions on its loop (b0: patches[2 loop].boundary,
/// or the hole disk's), in the order given (chosen points snapped to the nearest loop vertex), or
/// the automatic two. `name` names the landmark in messages.
std::vector<std::size_t> corner_positions(const GenusReduction& r, const std::vector<Index>& b0,
                                          const std::optional<std::vector<Eigen::Vector3d>>& chosen,
                                          const Orientation& orientation, const std::string& name,
                                          const char* role) {
  if (!chosen) {
    const auto [hi, lo] = extreme_positions(r.mesh, b0, orientation);
    return {hi, lo};
  }
  if (chosen->size() < 2) throw LandmarkError(name + ": at least two " + role + " corners are needed");
  std::vector<std::size_t> out;
  for (const Eigen::Vector3d& p : *chosen) {
    std::size_t best = 0;
    for (std::size_t j = 1; j < b0.size(); ++j)
      if ((r.mesh.position(b0[j]) - p).squaredNorm() < (r.mesh.position(b0[best]) - p).squaredNorm())
        best = j;
    if (std::find(out.begin(), out.end(), best) != out.end())
      throw LandmarkError(name + ": two " + role + " corners snap to the same vertex of the loop");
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

/// The faces of hole disk `disk` in the current mesh (the stages after close_holes, the loop
/// search's refinement and the silhouette, may have split some of them: the disk is the scaffold
/// faces reached from its first face across edges), and its rim as a vertex cycle in the disk's
/// boundary order (the faces outside hold rim[j] -> rim[j + 1]), from disk.boundary[0].
std::pair<std::vector<Index>, std::vector<Index>> current_disk(const GenusReduction& r,
                                                               const ScaffoldPatch& disk) {
  const Mesh& mesh = r.mesh;
  std::vector<char> inside(mesh.num_faces(), 0);
  std::vector<Index> faces{disk.first_face}, stack{disk.first_face};
  inside[disk.first_face] = 1;
  while (!stack.empty()) {
    const Index f = stack.back();
    stack.pop_back();
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index g = Mesh::face(mesh.opposite(c));
      if (inside[g] || !r.scaffold_face[g]) continue;
      inside[g] = 1;
      faces.push_back(g);
      stack.push_back(g);
    }
  }
  // Each rim edge as the disk holds it, w -> u: the outside face holds u -> w.
  std::vector<Index> next(mesh.num_vertices(), kInvalid);
  for (Index f : faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c)
      if (!inside[Mesh::face(mesh.opposite(c))])
        next[mesh.vertex(Mesh::prev(c))] = mesh.vertex(Mesh::next(c));
  std::vector<Index> rim{disk.boundary.front()};
  while (rim.size() <= mesh.num_vertices()) {
    const Index w = next[rim.back()];
    if (w == kInvalid) throw TopologyError("internal error: a hole disk's rim is not a cycle");
    if (w == rim.front()) break;
    rim.push_back(w);
  }
  std::sort(faces.begin(), faces.end());
  return {faces, rim};
}

/// Carves hole disk `patch_index` (of r.patches) out of its region as a patch of its own, as
/// carve_tunnel does one copy of a loop: its corners (corner i of `positions` is corner base + i),
/// its sides round the disk from corner 0 (each stored from its lower-numbered corner), its patch.
void carve_hole(ParameterizedMesh& m, Index patch_index, const std::vector<std::size_t>& positions) {
  GenusReduction& r = m.reduction;
  BasePartition& partition = m.partition;
  ScaffoldPatch& disk = r.patches[patch_index];
  disk.landmark = true;
  const auto [faces, rim] = current_disk(r, disk);
  const std::size_t n = rim.size(), corners = positions.size();
  if (partition.twin_side.empty()) partition.twin_side.assign(partition.sides.size(), kInvalid);
  if (partition.tunnel_patch.empty()) partition.tunnel_patch.assign(partition.patches.size(), 0);
  const Index base = Index(partition.corner_vertex.size());
  for (std::size_t i = 0; i < corners; ++i) {
    partition.vertex_corner[rim[positions[i]]] = Index(partition.corner_vertex.size());
    partition.corner_vertex.push_back(rim[positions[i]]);
  }
  const std::vector<std::size_t> order = disk_order(positions, n, 0);
  for (std::size_t t = 0; t < corners; ++t) {
    const std::size_t a = order[t], b = order[(t + 1) % corners];
    std::vector<Index> path;  // down the rim's order, as the disk runs
    for (std::size_t j = positions[a];; j = (j + n - 1) % n) {
      path.push_back(rim[j]);
      if (j == positions[b]) break;
    }
    if (a > b) std::reverse(path.begin(), path.end());
    add_side(r.mesh, partition, base + Index(std::min(a, b)), base + Index(std::max(a, b)), path);
  }
  const Index patch = Index(partition.patches.size());
  partition.patches.emplace_back();
  partition.tunnel_patch.push_back(1);
  for (Index f : faces) partition.face_patch[f] = patch;
  disk.boundary = rim;  // the full rim, as the sides hold it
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

/// The copies of each tunnel's loop paired between the meshes by region: the copy of the source in
/// each region with the target's there. [tunnel][mesh][role] -> copy.
std::vector<std::array<std::array<std::size_t, 2>, 2>> pair_copies_by_region(
    const std::array<Layout, 2>& layouts, std::span<const TunnelPair> tunnels) {
  std::vector<std::array<std::array<std::size_t, 2>, 2>> roles(tunnels.size());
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
  return roles;
}

/// Corner positions on each loop, [tunnel][mesh]; both lists must run the same way round the tunnel.
std::vector<std::array<std::vector<std::size_t>, 2>> tunnel_corner_positions(
    const ParameterizedMesh& source, const ParameterizedMesh& target, std::span<const TunnelPair> tunnels,
    const Orientation& source_orientation, const Orientation& target_orientation,
    const std::vector<std::array<std::array<std::size_t, 2>, 2>>& roles) {
  std::vector<std::array<std::vector<std::size_t>, 2>> positions(tunnels.size());
  for (std::size_t k = 0; k < tunnels.size(); ++k) {
    positions[k][0] =
        corner_positions(source.reduction, source.reduction.patches[2 * tunnels[k].source].boundary,
                         tunnels[k].source_corners, source_orientation, tunnel_name(k), "source");
    positions[k][1] =
        corner_positions(target.reduction, target.reduction.patches[2 * tunnels[k].target].boundary,
                         tunnels[k].target_corners, target_orientation, tunnel_name(k), "target");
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
  return positions;
}

/// Carves every tunnel's disks on mesh `side` (0: source, 1: target) out of their regions.
void carve_tunnels(ParameterizedMesh& m, std::span<const TunnelPair> tunnels,
                   const std::vector<std::array<std::vector<std::size_t>, 2>>& positions,
                   const std::vector<std::array<std::array<std::size_t, 2>, 2>>& roles, std::size_t side) {
  for (std::size_t k = 0; k < tunnels.size(); ++k)
    carve_tunnel(m, side == 0 ? tunnels[k].source : tunnels[k].target, positions[k][side], roles[k][side]);
  rebuild_patch_boundaries(m.mesh(), m.partition);
}

/// Corner positions on each landmark hole's rim, [hole][mesh]: both lists must run the same way
/// round the rim. Both disks must lie in the same region (front or back).
std::vector<std::array<std::vector<std::size_t>, 2>> hole_corner_positions(
    const std::array<Layout, 2>& layouts, std::span<const HolePair> holes,
    const Orientation& source_orientation, const Orientation& target_orientation) {
  std::vector<std::array<std::vector<std::size_t>, 2>> positions(holes.size());
  for (std::size_t k = 0; k < holes.size(); ++k) {
    std::array<int, 2> region{};
    std::array<std::size_t, 2> n{};
    for (int side = 0; side < 2; ++side) {
      const ParameterizedMesh& m = *layouts[side].m;
      const ScaffoldPatch& disk =
          m.reduction.patches[hole_patch(m.reduction, side == 0 ? holes[k].source : holes[k].target)];
      region[side] = m.silhouette.front_face[disk.first_face] ? 0 : 1;
      const std::vector<Index> rim = current_disk(m.reduction, disk).second;
      n[side] = rim.size();
      positions[k][side] = corner_positions(
          m.reduction, rim, side == 0 ? holes[k].source_corners : holes[k].target_corners,
          side == 0 ? source_orientation : target_orientation, hole_name(k), layouts[side].role);
    }
    auto where = [](int r) { return std::string(r == 0 ? "the front region" : "the back region"); };
    if (region[0] != region[1])
      throw LandmarkError(hole_name(k) + ": the source's hole lies in " + where(region[0]) +
                          " but the target's in " + where(region[1]) +
                          "; the constrained silhouette must leave both in the same region (another view "
                          "orientation may)");
    if (positions[k][0].size() != positions[k][1].size())
      throw LandmarkError(hole_name(k) + ": " + std::to_string(positions[k][0].size()) +
                          " source corners but " + std::to_string(positions[k][1].size()) +
                          " target corners");
    if (disk_order(positions[k][0], n[0], 0) != disk_order(positions[k][1], n[1], 0))
      throw LandmarkError(hole_name(k) +
                          ": its corners run round the rim in a different order on the target than on "
                          "the source");
  }
  return positions;
}

/// Carves every landmark hole's disk on mesh `side` out of its region.
void carve_holes(ParameterizedMesh& m, std::span<const HolePair> holes,
                 const std::vector<std::array<std::vector<std::size_t>, 2>>& positions, std::size_t side) {
  for (std::size_t k = 0; k < holes.size(); ++k)
    carve_hole(m, hole_patch(m.reduction, side == 0 ? holes[k].source : holes[k].target), positions[k][side]);
  rebuild_patch_boundaries(m.mesh(), m.partition);
}

/// A disk to join to the layout: its first corner (its corners 0 and 1 join) and its name in
/// messages.
struct DiskJoin {
  Index first_corner;
  std::string name;
};

/// Per disk, in patch order (tunnel, then role; then the landmark holes): its first corner.
std::vector<DiskJoin> disk_joins(const BasePartition& partition,
                                 const std::vector<std::array<std::vector<std::size_t>, 2>>& tunnels,
                                 const std::vector<std::array<std::vector<std::size_t>, 2>>& holes) {
  std::vector<DiskJoin> joins;
  std::size_t total = 0;
  for (const auto& p : tunnels) total += 2 * p[0].size();
  for (const auto& p : holes) total += p[0].size();
  Index next = Index(partition.corner_vertex.size() - total);
  for (std::size_t k = 0; k < tunnels.size(); ++k)
    for (int role = 0; role < 2; ++role) {
      joins.push_back({next, tunnel_name(k) +
                                 " could not be connected consistently: no pair of paths from "
                                 "the corners of its loop's " +
                                 std::string(role == 0 ? "first" : "second") + " side"});
      next += Index(tunnels[k][0].size());
    }
  for (std::size_t k = 0; k < holes.size(); ++k) {
    joins.push_back({next, hole_name(k) + " could not be connected consistently: no pair of paths from the "
                                          "corners of its rim"});
    next += Index(holes[k][0].size());
  }
  return joins;
}

/// Every (corner a, corner b) of `region` a hole's corners hi and lo may join, a != b, shortest
/// combined length of the four paths first.
std::vector<std::tuple<double, Index, Index>> hole_choices(const std::array<Layout, 2>& layouts, Index region,
                                                           Index hi, Index lo) {
  const std::vector<Index> corners = layouts[0].partition().patches[region].corners;
  std::array<std::array<std::vector<double>, 2>, 2> distance;  // [mesh][hi/lo] -> per corner
  tbb::parallel_for(0, 4, [&](int job) {
    const Layout& layout = layouts[job / 2];
    std::vector<Index> corner_vertices;
    for (Index c : layout.partition().patches[region].corners)
      corner_vertices.push_back(layout.partition().corner_vertex[c]);
    const Index from = layout.partition().corner_vertex[job % 2 == 0 ? hi : lo];
    distance[job / 2][job % 2] = detail::corner_distances(Region{layout, region}, from, corner_vertices);
  });
  std::vector<std::tuple<double, Index, Index>> choices;
  for (std::size_t i = 0; i < corners.size(); ++i)
    for (std::size_t j = 0; j < corners.size(); ++j) {
      if (i == j) continue;
      const double length = distance[0][0][i] + distance[1][0][i] + distance[0][1][j] + distance[1][1][j];
      if (length < kUnreachable) choices.emplace_back(length, corners[i], corners[j]);
    }
  std::sort(choices.begin(), choices.end());
  return choices;
}

/// Whether every later hole and every landmark vertex still to come lies in the same patch on both
/// trial meshes.
bool same_patches(const std::array<Layout, 2>& trial, std::size_t h, std::size_t holes, Index first_disk,
                  std::span<const LandmarkPair> pending) {
  bool ok = true;
  for (std::size_t later = h + 1; later < holes && ok; ++later)
    ok = patch_around(trial[0], first_disk + Index(later)) ==
         patch_around(trial[1], first_disk + Index(later));
  for (const LandmarkPair& pair : pending) {
    if (!ok) break;
    if (pair.source >= trial[0].m->input_vertices || pair.target >= trial[1].m->input_vertices) continue;
    const std::vector<Index> fs = detail::faces_around(trial[0].mesh(), pair.source);
    const std::vector<Index> ft = detail::faces_around(trial[1].mesh(), pair.target);
    if (fs.empty() || ft.empty()) continue;
    ok = trial[0].partition().face_patch[fs.front()] == trial[1].partition().face_patch[ft.front()];
  }
  return ok;
}

/// Disk h (disk patch first_disk + h: a tunnel's copy or a landmark hole) joined by two sides from
/// its corners hi and hi + 1 to two distinct corners of the region around it: the first choice
/// after which the later disks and the pending landmark vertices stay in the same patch on both
/// meshes. \throw LandmarkError.
void join_hole(const std::array<Layout, 2>& layouts, std::size_t h, std::size_t holes, Index first_disk,
               const DiskJoin& disk_join, std::span<const LandmarkPair> pending) {
  const Index hi = disk_join.first_corner;
  const Index disk = first_disk + Index(h);
  const Index lo = hi + 1;
  const Index region = patch_around(layouts[0], disk);
  if (patch_around(layouts[1], disk) != region)
    throw TopologyError(
        "internal error: a landmark tunnel's hole lies in different patches on the two meshes");
  for (const auto& choice : hole_choices(layouts, region, hi, lo)) {
    const Index a = std::get<1>(choice), b = std::get<2>(choice);
    auto join_on = [&](const Layout& copy, std::size_t) {
      const BasePartition& p = copy.partition();
      return detail::join(copy, region, p.corner_vertex[hi], hi, a, p.corner_vertex[lo], lo, b);
    };
    auto consistent = [&](const std::array<Layout, 2>& trial) {
      return same_patches(trial, h, holes, first_disk, pending);
    };
    if (detail::try_on_copies(layouts, join_on, consistent)) return;
  }
  throw LandmarkError(disk_join.name +
                      " to two corners of the region around it can be traced on both meshes without "
                      "leaving another landmark in different patches");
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

std::vector<HolePair> resolve_landmark_holes(std::span<const LandmarkHole> holes,
                                             const GenusReduction& source, const GenusReduction& target) {
  std::vector<HolePair> out;
  for (std::size_t k = 0; k < holes.size(); ++k) {
    HolePair pair;
    for (int side = 0; side < 2; ++side) {
      const GenusReduction& r = side == 0 ? source : target;
      const TunnelRef& ref = side == 0 ? holes[k].source : holes[k].target;
      const char* role = side == 0 ? "source" : "target";
      const Index count = hole_count(r);
      Index hole = ref.loop;
      if (ref.point) {
        const double diagonal = bounding_box_diagonal(r.mesh);
        double best = kUnreachable;
        for (Index i = 0; i < count; ++i) {
          const double d = loop_distance(r.mesh, r.patches[hole_patch(r, i)].boundary, *ref.point);
          if (d < best) best = d, hole = i;
        }
        if (count == 0)
          throw LandmarkError(hole_name(k) + ": the " + role + " has no hole (it is a closed surface)");
        if (best > kTunnelPointTolerance * diagonal)
          throw LandmarkError(hole_name(k) + ": the " + role + " point is " + std::to_string(best) +
                              " from the nearest hole's rim, farther than the tolerance " +
                              std::to_string(kTunnelPointTolerance * diagonal) +
                              " (10% of the bounding-box diagonal)");
      } else if (hole >= count) {
        throw LandmarkError(hole_name(k) + ": " + role + " hole " + std::to_string(hole) +
                            " is out of range (the " + role + " has " + std::to_string(count) + " hole" +
                            (count == 1 ? "" : "s") +
                            ", numbered as `genusmap info --json` lists its holes)");
      }
      (side == 0 ? pair.source : pair.target) = hole;
      (side == 0 ? pair.source_corners : pair.target_corners) = ref.corners;
      for (std::size_t j = 0; j < out.size(); ++j)
        if ((side == 0 ? out[j].source : out[j].target) == hole)
          throw LandmarkError("landmark holes " + std::to_string(j) + " and " + std::to_string(k) +
                              ": the same " + role + " hole " + std::to_string(hole) + " twice");
    }
    out.push_back(pair);
  }
  return out;
}

namespace {

/// Every rim of `r` (hole order), its vertices moved and scaled with the mesh's bounding box onto
/// the unit-diagonal box at the origin.
std::vector<std::vector<Eigen::Vector3d>> unit_box_rims(const GenusReduction& r) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(kUnreachable), hi = -lo;
  for (Index v = 0; v < r.mesh.num_vertices(); ++v) {
    lo = lo.cwiseMin(r.mesh.position(v));
    hi = hi.cwiseMax(r.mesh.position(v));
  }
  const double diagonal = std::max((hi - lo).norm(), 1e-300);
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  std::vector<std::vector<Eigen::Vector3d>> out(hole_count(r));
  for (const ScaffoldPatch& patch : r.patches)
    if (patch.hole != kInvalid)
      for (Index v : patch.boundary) out[patch.hole].push_back((r.mesh.position(v) - centre) / diagonal);
  return out;
}

/// Mean distance from the points of a to the closed polygon b.
double mean_polygon_distance(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double sum = 0;
  for (const Eigen::Vector3d& p : a)
    sum += polygon_distance(
        b.size(), [&](std::size_t j) { return b[j]; }, p);
  return a.empty() ? kUnreachable : sum / double(a.size());
}

double rims_apart(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  return std::max(mean_polygon_distance(a, b), mean_polygon_distance(b, a));
}

}  // namespace

double rim_distance(const GenusReduction& source, Index a, const GenusReduction& target, Index b) {
  return rims_apart(unit_box_rims(source)[a], unit_box_rims(target)[b]);
}

HolePairing pair_holes_by_position(const GenusReduction& source, const GenusReduction& target) {
  const Index ns = hole_count(source), nt = hole_count(target);
  const std::vector<std::vector<Eigen::Vector3d>> rs = unit_box_rims(source), rt = unit_box_rims(target);
  std::vector<double> d(std::size_t(ns) * nt);
  tbb::parallel_for(Index(0), ns, [&](Index i) {
    for (Index j = 0; j < nt; ++j) d[std::size_t(i) * nt + j] = rims_apart(rs[i], rt[j]);
  });
  auto at = [&](Index i, Index j) { return d[std::size_t(i) * nt + j]; };
  // A pair is unambiguous when every other rim of either is at least twice as far and 0.02 farther.
  auto clear_of = [](double best, double other) { return other >= std::max(2 * best, best + 0.02); };
  HolePairing out;
  std::vector<char> paired_target(nt, 0);
  for (Index i = 0; i < ns; ++i) {
    Index j = kInvalid;
    for (Index c = 0; c < nt; ++c)
      if (j == kInvalid || at(i, c) < at(i, j)) j = c;
    if (j == kInvalid) {
      out.unpaired.push_back("source hole " + std::to_string(i) + ": the target has no hole");
      continue;
    }
    const double best = at(i, j);
    bool clear = best <= kHolePairingDistance;
    for (Index c = 0; c < nt && clear; ++c) clear = c == j || clear_of(best, at(i, c));
    for (Index c = 0; c < ns && clear; ++c) clear = c == i || clear_of(best, at(c, j));
    if (!clear) {
      char figure[32];
      std::snprintf(figure, sizeof figure, "%.3g", best);
      out.unpaired.push_back("source hole " + std::to_string(i) + ": nearest target hole " +
                             std::to_string(j) + " at " + figure +
                             (best <= kHolePairingDistance
                                  ? " (of the unit box), but another is about as near"
                                  : " (of the unit box), farther than 0.1"));
      continue;
    }
    HolePair pair;
    pair.source = i;
    pair.target = j;
    pair.automatic = true;
    pair.distance = best;
    out.pairs.push_back(pair);
    paired_target[j] = 1;
  }
  for (Index j = 0; j < nt; ++j)
    if (!paired_target[j])
      out.unpaired.push_back("target hole " + std::to_string(j) +
                             (ns == 0 ? ": the source has no hole" : ": no source hole paired with it"));
  return out;
}

void add_landmark_tunnels(ParameterizedMesh& source, ParameterizedMesh& target,
                          std::span<const TunnelPair> tunnels, std::span<const HolePair> holes,
                          const Orientation& source_orientation, const Orientation& target_orientation,
                          std::span<const LandmarkPair> pending) {
  if (tunnels.empty() && holes.empty()) return;
  const std::array<Layout, 2> layouts{Layout{&source, "source"}, Layout{&target, "target"}};
  detail::check_regions(layouts, pending);
  const auto roles = pair_copies_by_region(layouts, tunnels);
  const auto positions =
      tunnel_corner_positions(source, target, tunnels, source_orientation, target_orientation, roles);
  const auto rim_positions = hole_corner_positions(layouts, holes, source_orientation, target_orientation);
  detail::invoke_both(
      [&] {
        carve_tunnels(source, tunnels, positions, roles, 0);
        carve_holes(source, holes, rim_positions, 0);
      },
      [&] {
        carve_tunnels(target, tunnels, positions, roles, 1);
        carve_holes(target, holes, rim_positions, 1);
      });

  // Each disk in turn (tunnel, then role; then the landmark holes): joined by two sides to two
  // distinct corners of the region around it, shortest combined length first, keeping every disk
  // and vertex landmark still to come in the same patch on both meshes.
  const std::size_t disks = 2 * tunnels.size() + holes.size();
  const Index first_disk = Index(source.partition.patches.size() - disks);
  const std::vector<DiskJoin> joins = disk_joins(source.partition, positions, rim_positions);
  for (std::size_t h = 0; h < disks; ++h) join_hole(layouts, h, disks, first_disk, joins[h], pending);
}

}  // namespace genusmap
