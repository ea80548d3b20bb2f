#include "landmarks.h"

#include <algorithm>
#include <array>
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

/// Per hole (tunnel, then role): its first corner (its corners 0 and 1 join the layout).
std::vector<Index> first_hole_corners(const BasePartition& partition,
                                      const std::vector<std::array<std::vector<std::size_t>, 2>>& positions) {
  std::vector<Index> hole_corner;
  std::size_t total = 0;
  for (const auto& p : positions) total += 2 * p[0].size();
  Index next = Index(partition.corner_vertex.size() - total);
  for (const auto& p : positions)
    for (int role = 0; role < 2; ++role) {
      hole_corner.push_back(next);
      next += Index(p[0].size());
    }
  return hole_corner;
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

/// Hole h (disk patch first_disk + h) joined by two sides from its corners hi and hi + 1 to two
/// distinct corners of the region around it: the first choice after which the later holes and
/// the pending landmark vertices stay in the same patch on both meshes. \throw LandmarkError.
void join_hole(const std::array<Layout, 2>& layouts, std::size_t h, std::size_t holes, Index first_disk,
               Index hi, std::span<const LandmarkPair> pending) {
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
  throw LandmarkError(
      tunnel_name(h / 2) +
      " could not be connected consistently: no pair of paths from the corners of its loop's " +
      (h % 2 == 0 ? "first" : "second") +
      " side to two corners of the region around it can be traced on both meshes without "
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

void add_landmark_tunnels(ParameterizedMesh& source, ParameterizedMesh& target,
                          std::span<const TunnelPair> tunnels, const Orientation& source_orientation,
                          const Orientation& target_orientation, std::span<const LandmarkPair> pending) {
  if (tunnels.empty()) return;
  const std::array<Layout, 2> layouts{Layout{&source, "source"}, Layout{&target, "target"}};
  detail::check_regions(layouts, pending);
  const auto roles = pair_copies_by_region(layouts, tunnels);
  const auto positions =
      tunnel_corner_positions(source, target, tunnels, source_orientation, target_orientation, roles);
  detail::invoke_both([&] { carve_tunnels(source, tunnels, positions, roles, 0); },
                      [&] { carve_tunnels(target, tunnels, positions, roles, 1); });

  // Each hole in turn (tunnel, then role): joined by two sides to two distinct corners of the
  // region around it, shortest combined length first, keeping every hole and vertex landmark still
  // to come in the same patch on both meshes.
  const std::size_t holes = 2 * tunnels.size();
  const Index first_disk = Index(source.partition.patches.size() - holes);
  const std::vector<Index> hole_corner = first_hole_corners(source.partition, positions);
  for (std::size_t h = 0; h < holes; ++h) join_hole(layouts, h, holes, first_disk, hole_corner[h], pending);
}

}  // namespace genusmap
