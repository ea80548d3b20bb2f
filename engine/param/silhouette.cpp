#include "silhouette.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <queue>
#include <span>
#include <string>
#include <unordered_set>
#include <utility>

#include "errors.h"
#include "face_paths.h"
#include "portable_math.h"
#include "predicates.h"

namespace genusmap {

// ---- Jacobi set ----------------------------------------------------------------------------

namespace {

/// +1 when face f is counter-clockwise on screen (faces the viewer), -1 otherwise; never 0.
int screen_facing(const Mesh& mesh, const ScreenCoordinates& screen, Index f) {
  const Index u = mesh.vertex(3 * f), v = mesh.vertex(3 * f + 1), w = mesh.vertex(3 * f + 2);
  const double pu[2] = {screen.x[u], screen.y[u]}, pv[2] = {screen.x[v], screen.y[v]},
               pw[2] = {screen.x[w], screen.y[w]};
  return orient2d_sos(pu, u, pv, v, pw, w);
}

}  // namespace

std::vector<char> jacobi_set_corners(const Mesh& mesh, const ScreenCoordinates& screen) {
  assert(mesh.has_corner_table());
  assert(screen.x.size() == mesh.num_vertices() && screen.y.size() == mesh.num_vertices());
  // For edge u -> v of face (w, u, v) and its neighbour (d, v, u): orient(u, v, w) is the facing of
  // the first face and orient(u, v, d) minus that of the second (an odd permutation), so the
  // Edelsbrunner-Harer rule "w and d on the same side of uv" is "the two faces face opposite
  // ways". Both are the same symbolically perturbed determinants, so the rule holds exactly.
  const Index nf = mesh.num_faces();
  std::vector<signed char> facing(nf);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 4096), [&](const tbb::blocked_range<Index>& r) {
    for (Index f = r.begin(); f != r.end(); ++f)
      facing[f] = static_cast<signed char>(screen_facing(mesh, screen, f));
  });
  std::vector<char> jacobi(mesh.num_corners(), 0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, mesh.num_corners(), 4096),
                    [&](const tbb::blocked_range<Index>& r) {
                      for (Index c = r.begin(); c != r.end(); ++c) {
                        const Index o = mesh.opposite(c);
                        assert(o != kInvalid);
                        jacobi[c] = facing[Mesh::face(c)] != facing[Mesh::face(o)];
                      }
                    });
  return jacobi;
}

// ---- Constrained silhouette ----------------------------------------------------------------

namespace {

using detail::centroid;
using detail::extract_edge_path;
using detail::FacePath;
using detail::Refinement;
using detail::shortest_face_path;

std::uint64_t edge_key(Index a, Index b) {
  return a < b ? (std::uint64_t{a} << 32 | b) : (std::uint64_t{b} << 32 | a);
}

template <class F>
void for_each_face_around(const Mesh& mesh, Index v, F&& visit) {
  const Index start = mesh.vertex_corner(v);
  if (start == kInvalid) return;
  Index c = start;
  do {
    visit(Mesh::face(c));
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
}

/// Corner labels in the order they are chosen, each the extreme of one screen coordinate.
struct CornerRule {
  ScreenCorner label;
  const char* name;
  bool use_x;    ///< compare screen x (else y)
  bool largest;  ///< the largest value wins (else the smallest)
};
constexpr std::array<CornerRule, 4> kCornerRules = {{{kXMin, "x_min", true, false},
                                                     {kYMax, "y_max", false, true},
                                                     {kXMax, "x_max", true, true},
                                                     {kYMin, "y_min", false, false}}};

/// Closed, connected and V - E + F = 2, or a TopologyError naming what is wrong.
void require_sphere(const Mesh& mesh) {
  const Index nf = mesh.num_faces();
  if (nf == 0) throw TopologyError("the reduced mesh has no faces");
  for (Index c = 0; c < mesh.num_corners(); ++c)
    if (mesh.opposite(c) == kInvalid)
      throw TopologyError(
          "the reduced mesh is not closed: a constrained silhouette needs a closed genus-0 surface");
  long long vertices = 0;
  for (Index v = 0; v < mesh.num_vertices(); ++v) vertices += mesh.vertex_corner(v) != kInvalid;
  const long long chi = vertices - 3LL * nf / 2 + nf;
  // One component: flood fill across edges.
  std::vector<char> seen(nf, 0);
  std::vector<Index> stack{0};
  seen[0] = 1;
  Index reached = 1;
  while (!stack.empty()) {
    const Index f = stack.back();
    stack.pop_back();
    for (Index c = 3 * f; c < 3 * f + 3; ++c)
      if (const Index g = Mesh::face(mesh.opposite(c)); !seen[g]) {
        seen[g] = 1;
        ++reached;
        stack.push_back(g);
      }
  }
  if (reached != nf)
    throw TopologyError(
        "the reduced mesh has more than one component: a constrained silhouette needs one genus-0 surface");
  if (chi != 2) {
    std::string message = "the reduced mesh is not genus 0 (V - E + F = ";
    message += std::to_string(chi);
    message += ", genus ";
    message += std::to_string((2 - chi) / 2);
    message += "): reduce every tunnel before tracing the constrained silhouette";
    throw TopologyError(message);
  }
}

/// Cost factor of a silhouette path step far inside the outline (outline_face_path): a step
/// through the centre of the view costs 1 + kInnerPenalty times one along the outline.
constexpr double kInnerPenalty = 24;
/// Cost factor added to a step outside its path's screen sector (outline_face_path).
constexpr double kOffSectorPenalty = 48;
/// Angular sectors of the outline estimate (ViewOutline).
constexpr int kOutlineBins = 180;

/// The outline of the view, estimated per direction about the centre of the screen bounding box:
/// in each of kOutlineBins sectors of angle, the largest screen distance of a vertex from the
/// centre (over the sector and its two neighbours, so that a sparse sector does not take its few
/// vertices for the outline).
class ViewOutline {
public:
  ViewOutline(std::span<const double> x, std::span<const double> y) : reach_(kOutlineBins, 0) {
    double lo_x = std::numeric_limits<double>::infinity(), hi_x = -lo_x, lo_y = lo_x, hi_y = -lo_x;
    for (std::size_t v = 0; v < x.size(); ++v) {
      lo_x = std::min(lo_x, x[v]);
      hi_x = std::max(hi_x, x[v]);
      lo_y = std::min(lo_y, y[v]);
      hi_y = std::max(hi_y, y[v]);
    }
    cx_ = 0.5 * (lo_x + hi_x);
    cy_ = 0.5 * (lo_y + hi_y);
    std::vector<double> largest(kOutlineBins, 0);
    for (std::size_t v = 0; v < x.size(); ++v) {
      double& l = largest[sector(x[v], y[v])];
      l = std::max(l, portable::hypot(x[v] - cx_, y[v] - cy_));
    }
    for (int b = 0; b < kOutlineBins; ++b)
      reach_[b] = std::max(
          {largest[(b + kOutlineBins - 1) % kOutlineBins], largest[b], largest[(b + 1) % kOutlineBins]});
  }

  /// 1 on the outline, 0 at the centre.
  double outerness(double x, double y) const {
    const double r = reach_[sector(x, y)];
    return r > 0 ? std::min(1.0, portable::hypot(x - cx_, y - cy_) / r) : 1.0;
  }
  /// Screen angle about the centre, counter-clockwise, in (-pi, pi].
  double angle(double x, double y) const { return portable::atan2(y - cy_, x - cx_); }

private:
  int sector(double x, double y) const {
    const double turn = (angle(x, y) + std::numbers::pi) / (2 * std::numbers::pi);
    return std::clamp(int(turn * kOutlineBins), 0, kOutlineBins - 1);
  }
  double cx_ = 0, cy_ = 0;
  std::vector<double> reach_;
};

/// Clockwise angle from a to b, in [0, 2 pi).
double clockwise_from(double a, double b) {
  double d = a - b;
  while (d < 0) d += 2 * std::numbers::pi;
  while (d >= 2 * std::numbers::pi) d -= 2 * std::numbers::pi;
  return d;
}

/// The four refined paths and the bookkeeping that tracing them keeps in sync.
class SilhouetteTracer {
public:
  SilhouetteTracer(GenusReduction& reduction, std::vector<char> near_jacobi, const ScreenCoordinates& screen)
      : r_(reduction),
        mesh_(reduction.mesh),
        near_jacobi_(std::move(near_jacobi)),
        x_(screen.x),
        y_(screen.y),
        outline_(screen.x, screen.y) {}

  /// Path from -> to (vertex list), or empty when none crosses only admissible edges.
  std::vector<Index> trace(Index from, Index to, bool restricted) {
    std::vector<Index> starts;
    for_each_face_around(mesh_, from, [&](Index f) {
      if (!r_.scaffold_face[f]) starts.push_back(f);
    });
    std::vector<char> target(mesh_.num_faces(), 0);
    for_each_face_around(mesh_, to, [&](Index f) { target[f] = 1; });
    const auto crossable = [&](Index c) {
      const Index a = mesh_.vertex(Mesh::next(c)), b = mesh_.vertex(Mesh::prev(c));
      if (cut_loop_edge(c) || blocked_.count(edge_key(a, b)) != 0) return false;
      return !restricted || near_jacobi_[a] || near_jacobi_[b];
    };
    const FacePath face_path = outline_face_path(from, to, starts, target, crossable);
    if (face_path.reached == kInvalid) return {};
    std::vector<Index> path = extract_edge_path(mesh_, from, to, face_path, [&](const Refinement& step) {
      r_.scaffold_vertex.push_back(0);
      r_.original_vertex.push_back(kInvalid);
      // A new vertex is near the Jacobi set when the edge (or face) it splits was crossable in the
      // restricted phase, so that later paths may still follow the refined band.
      bool near = false;
      if (step.split[0] != kInvalid) {
        near = near_jacobi_[step.split[0]] || near_jacobi_[step.split[1]];
      } else {
        // The split face's three vertices are those of its pieces other than the new one.
        for (const auto& piece : step.faces)
          for (Index k = 0; k < 3; ++k)
            if (const Index v = mesh_.vertex(3 * piece.first + k); v != step.vertex)
              near = near || near_jacobi_[v];
      }
      near_jacobi_.push_back(near);
      // Screen position of the new vertex: the split edge's midpoint, or the split face's centroid.
      double sx = 0, sy = 0;
      int count = 0;
      const auto add = [&](Index v) {
        sx += x_[v];
        sy += y_[v];
        ++count;
      };
      if (step.split[0] != kInvalid) {
        add(step.split[0]);
        add(step.split[1]);
      } else {
        std::vector<Index> corners;
        for (const auto& piece : step.faces)
          for (Index k = 0; k < 3; ++k)
            if (const Index v = mesh_.vertex(3 * piece.first + k);
                v != step.vertex && std::find(corners.begin(), corners.end(), v) == corners.end())
              corners.push_back(v);
        for (const Index v : corners) add(v);
      }
      x_.push_back(sx / std::max(count, 1));
      y_.push_back(sy / std::max(count, 1));
      for (const auto& [face, parent] : step.faces) {
        assert(face == r_.scaffold_face.size());
        r_.scaffold_face.push_back(r_.scaffold_face[parent]);
      }
    });
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      if (mesh_.find_half_edge(path[i], path[i + 1]) == kInvalid &&
          mesh_.find_half_edge(path[i + 1], path[i]) == kInvalid)
        throw TopologyError("internal error: an extracted silhouette path is not an edge path");
      blocked_.insert(edge_key(path[i], path[i + 1]));
    }
    return path;
  }

private:
  /// Dijkstra on the dual graph (as detail::shortest_face_path), each step's centroid distance
  /// times a cost factor at the crossed edge's screen midpoint m: 1 + kInnerPenalty (1 - o)^2, o
  /// its outerness (ViewOutline), plus kOffSectorPenalty times min(1, e / (pi / 8)), e how far
  /// (in angle about the screen centre) m lies outside the clockwise sector from `from` to `to`.
  /// So among the admissible routes the path takes the one along the outline of the view, on its
  /// own side of it. The Jacobi set of a real mesh also holds inner contours (around a face,
  /// between legs, inside ears, along a back seen from the side), and the shortest route through
  /// them cuts across the body or runs beside an earlier path: a cow seen from the side had its
  /// nose -> hoof path run back along the spine next to the tail -> horn path, a cow seen from
  /// the front had three corners on its head and its two long paths down its chest side by side,
  /// each making a front patch a strip a few faces wide, which no embedding of the disk maps
  /// without stretching it by its aspect ratio.
  template <class Crossable>
  FacePath outline_face_path(Index from, Index to, std::span<const Index> starts,
                             const std::vector<char>& target, const Crossable& crossable) const {
    const double start = outline_.angle(x_[from], y_[from]);
    const double span = clockwise_from(start, outline_.angle(x_[to], y_[to]));
    const auto factor = [&](Index a, Index b) {
      const double mx = 0.5 * (x_[a] + x_[b]), my = 0.5 * (y_[a] + y_[b]);
      const double inner = 1 - outline_.outerness(mx, my);
      const double cw = clockwise_from(start, outline_.angle(mx, my));
      const double outside = cw <= span ? 0.0 : std::min(cw - span, 2 * std::numbers::pi - cw);
      return 1 + kInnerPenalty * inner * inner +
             kOffSectorPenalty * std::min(1.0, outside / (std::numbers::pi / 8));
    };
    const Index nf = mesh_.num_faces();
    std::vector<double> distance(nf, std::numeric_limits<double>::infinity());
    std::vector<Index> entry(nf, kInvalid);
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
      const Eigen::Vector3d cf = detail::centroid(mesh_, f);
      for (Index c = 3 * f; c < 3 * f + 3; ++c) {
        const Index o = mesh_.opposite(c);
        if (o == kInvalid || !crossable(c)) continue;
        const Index g = Mesh::face(o);
        const double nd = d + (detail::centroid(mesh_, g) - cf).norm() *
                                  factor(mesh_.vertex(Mesh::next(c)), mesh_.vertex(Mesh::prev(c)));
        if (nd < distance[g]) {
          distance[g] = nd;
          entry[g] = c;
          queue.emplace(nd, g);
        }
      }
    }
    if (path.reached == kInvalid) return path;
    for (Index f = path.reached; entry[f] != kInvalid; f = Mesh::face(entry[f]))
      path.crossed.emplace_back(mesh_.vertex(Mesh::next(entry[f])), mesh_.vertex(Mesh::prev(entry[f])));
    std::reverse(path.crossed.begin(), path.crossed.end());
    return path;
  }

  /// E_T: the edges of cut loops, the only ones with a scaffold face on exactly one side.
  bool cut_loop_edge(Index c) const {
    return r_.scaffold_face[Mesh::face(c)] != r_.scaffold_face[Mesh::face(mesh_.opposite(c))];
  }

  GenusReduction& r_;
  Mesh& mesh_;
  std::vector<char> near_jacobi_;              // per vertex: touches a Jacobi edge; E_J = edges touching one
  std::unordered_set<std::uint64_t> blocked_;  // edges of the paths extracted so far
  std::vector<double> x_, y_;                  // per vertex: screen position (new ones interpolated)
  ViewOutline outline_;
};

std::string vertex_pair_text(const char* what, Index a, Index b) {
  std::string s = what;
  s += " from vertex ";
  s += std::to_string(a);
  s += " to vertex ";
  s += std::to_string(b);
  return s;
}

/// Per vertex: 1 when it may become a corner, an original vertex on no cut loop. Waypoints are
/// checked against the same rule and then taken out (a waypoint is never a corner).
/// \throw WaypointError for a waypoint out of range, inadmissible, or given twice.
std::vector<char> admissible_corners(const GenusReduction& reduction, std::span<const Index> waypoints) {
  const Mesh& mesh = reduction.mesh;
  const Index nv = mesh.num_vertices();
  std::vector<char> admissible(nv, 0);
  for (Index v = 0; v < nv; ++v)
    admissible[v] = !reduction.scaffold_vertex[v] && reduction.original_vertex[v] != kInvalid &&
                    mesh.vertex_corner(v) != kInvalid;
  for (const ScaffoldPatch& patch : reduction.patches)
    for (Index v : patch.boundary) admissible[v] = 0;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Index w = waypoints[i];
    const std::string who = "silhouette landmark " + std::to_string(i) + ": vertex " + std::to_string(w);
    if (w >= nv || !admissible[w]) {
      const bool twice =
          w < nv && std::find(waypoints.begin(), waypoints.begin() + i, w) != waypoints.begin() + i;
      throw WaypointError(
          who + (w >= nv ? " is out of range"
                 : twice
                     ? " is given twice"
                     : " lies on a tunnel loop that is cut, or on its scaffold; choose a vertex next to it"));
    }
    admissible[w] = 0;  // never a corner
  }
  return admissible;
}

/// Corners: extremal admissible vertices, chosen in label order, each distinct (`admissible` loses
/// every corner taken). \throw TopologyError when fewer than four are admissible.
std::array<Index, 4> choose_corners(const ScreenCoordinates& screen, std::vector<char>& admissible) {
  const Index nv = static_cast<Index>(admissible.size());
  std::array<Index, 4> corners{kInvalid, kInvalid, kInvalid, kInvalid};
  for (const CornerRule& rule : kCornerRules) {
    const std::vector<double>& value = rule.use_x ? screen.x : screen.y;
    Index best = kInvalid;
    for (Index v = 0; v < nv; ++v) {
      if (!admissible[v]) continue;
      if (best == kInvalid || (rule.largest ? value[v] > value[best] : value[v] < value[best])) best = v;
    }
    if (best == kInvalid) {
      std::string message =
          "the reduced mesh has fewer than four vertices that are neither scaffold nor on a cut loop (none "
          "left for ";
      message += rule.name;
      message += "): a constrained silhouette needs four distinct extremal vertices";
      throw TopologyError(message);
    }
    corners[rule.label] = best;
    admissible[best] = 0;
  }
  return corners;
}

/// E_J: per vertex, 1 when it touches an edge of the Jacobi set of screen x and y (so E_J is every
/// edge sharing a vertex with the set); `jacobi_edges` counts the set's edges.
std::vector<char> near_jacobi_vertices(const Mesh& mesh, const ScreenCoordinates& screen,
                                       std::size_t& jacobi_edges) {
  const std::vector<char> jacobi = jacobi_set_corners(mesh, screen);
  std::vector<char> near_jacobi(mesh.num_vertices(), 0);
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    if (!jacobi[c]) continue;
    near_jacobi[mesh.vertex(Mesh::next(c))] = 1;
    near_jacobi[mesh.vertex(Mesh::prev(c))] = 1;
    jacobi_edges += c < mesh.opposite(c);
  }
  return near_jacobi;
}

/// Waypoints into the paths: by clockwise screen angle about the corners' centroid, from x_min.
/// Sets out.waypoint_segment and out.segment_waypoints. \pre out.corners chosen.
void assign_waypoints(const ScreenCoordinates& screen, std::span<const Index> waypoints,
                      ConstrainedSilhouette& out) {
  double cx = 0, cy = 0;
  for (Index c : out.corners) cx += screen.x[c] / 4, cy += screen.y[c] / 4;
  const double start = portable::atan2(screen.y[out.corners[0]] - cy, screen.x[out.corners[0]] - cx);
  auto clockwise = [&](Index v) {
    double a = start - portable::atan2(screen.y[v] - cy, screen.x[v] - cx);
    while (a < 0) a += 2 * M_PI;
    while (a >= 2 * M_PI) a -= 2 * M_PI;
    return a;
  };
  std::array<double, 5> corner_angle{};
  for (int k = 1; k < 4; ++k) corner_angle[k] = std::max(corner_angle[k - 1], clockwise(out.corners[k]));
  corner_angle[4] = 2 * M_PI;
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < waypoints.size(); ++i) order.emplace_back(clockwise(waypoints[i]), i);
  std::sort(order.begin(), order.end());
  out.waypoint_segment.assign(waypoints.size(), 0);
  for (const auto& [angle, i] : order) {
    int k = 0;
    while (k < 3 && angle >= corner_angle[k + 1]) ++k;
    out.waypoint_segment[i] = k;
    out.segment_waypoints[k].push_back(i);
  }
}

/// The four paths corner -> waypoints -> next corner, each piece near the Jacobi set when it can
/// be (out.restricted), refining the mesh as they go. \throw TopologyError when a piece has no path.
void trace_paths(GenusReduction& reduction, std::vector<char> near_jacobi, const ScreenCoordinates& screen,
                 std::span<const Index> waypoints, ConstrainedSilhouette& out) {
  SilhouetteTracer tracer(reduction, std::move(near_jacobi), screen);
  for (int k = 0; k < 4; ++k) {
    std::vector<Index> stops{out.corners[k]};
    for (std::size_t i : out.segment_waypoints[k]) stops.push_back(waypoints[i]);
    stops.push_back(out.corners[(k + 1) % 4]);
    out.restricted[k] = true;
    for (std::size_t j = 0; j + 1 < stops.size(); ++j) {
      const Index from = stops[j], to = stops[j + 1];
      std::vector<Index> piece = tracer.trace(from, to, true);
      if (piece.empty()) {
        out.restricted[k] = false;
        piece = tracer.trace(from, to, false);
      }
      if (piece.empty())
        throw TopologyError(vertex_pair_text("no constrained silhouette path", from, to) +
                            " avoids the cut loops and the paths traced before it");
      out.paths[k].insert(out.paths[k].end(), piece.begin() + (out.paths[k].empty() ? 0 : 1), piece.end());
    }
  }
}

/// Front and back: per face, which of the two sides of the closed loop of `paths` it lies on (0 or
/// 1, numbered by lowest face). \throw TopologyError unless the loop cuts the surface in two.
std::vector<Index> silhouette_regions(const Mesh& mesh, const std::array<std::vector<Index>, 4>& paths) {
  const Index nf = mesh.num_faces();
  std::vector<char> on_silhouette(mesh.num_corners(), 0);
  for (const auto& path : paths)
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const Index c = mesh.find_half_edge(path[i], path[i + 1]);
      on_silhouette[c] = on_silhouette[mesh.opposite(c)] = 1;
    }
  std::vector<Index> region(nf, kInvalid);
  Index regions = 0;
  std::vector<Index> stack;
  for (Index seed = 0; seed < nf; ++seed) {
    if (region[seed] != kInvalid) continue;
    region[seed] = regions;
    stack.push_back(seed);
    while (!stack.empty()) {
      const Index f = stack.back();
      stack.pop_back();
      for (Index c = 3 * f; c < 3 * f + 3; ++c) {
        const Index g = Mesh::face(mesh.opposite(c));
        if (on_silhouette[c] || region[g] != kInvalid) continue;
        region[g] = regions;
        stack.push_back(g);
      }
    }
    ++regions;
  }
  if (regions != 2) {
    std::string message = "internal error: the constrained silhouette cuts the surface into ";
    message += std::to_string(regions);
    message += " regions instead of 2";
    throw TopologyError(message);
  }
  return region;
}

/// The region right of the paths' direction, checked along every path edge.
/// \throw TopologyError when the paths do not all run one way around it.
Index front_region(const Mesh& mesh, const std::array<std::vector<Index>, 4>& paths,
                   const std::vector<Index>& region) {
  // Right of path[i] -> path[i + 1] is the face holding the half-edge path[i + 1] -> path[i].
  const Index front = region[Mesh::face(mesh.find_half_edge(paths[0][1], paths[0][0]))];
  for (const auto& path : paths)
    for (std::size_t i = 0; i + 1 < path.size(); ++i)
      if (region[Mesh::face(mesh.find_half_edge(path[i + 1], path[i]))] != front ||
          region[Mesh::face(mesh.find_half_edge(path[i], path[i + 1]))] == front)
        throw TopologyError(
            "internal error: the constrained silhouette paths do not run one way around the front");
  return front;
}

/// out.front_face and out.front_projected_area on the refined mesh.
void mark_front(const Mesh& mesh, const Orientation& orientation, const std::vector<Index>& region,
                Index front, ConstrainedSilhouette& out) {
  const Index nf = mesh.num_faces();
  const ScreenCoordinates refined = screen_coordinates(mesh, orientation);
  out.front_face.assign(nf, 0);
  for (Index f = 0; f < nf; ++f) {
    if (region[f] != front) continue;
    out.front_face[f] = 1;
    const Index a = mesh.vertex(3 * f), b = mesh.vertex(3 * f + 1), c = mesh.vertex(3 * f + 2);
    out.front_projected_area += 0.5 * ((refined.x[b] - refined.x[a]) * (refined.y[c] - refined.y[a]) -
                                       (refined.y[b] - refined.y[a]) * (refined.x[c] - refined.x[a]));
  }
}

}  // namespace

ConstrainedSilhouette trace_constrained_silhouette(GenusReduction& reduction, const Orientation& orientation,
                                                   std::span<const Index> waypoints) {
  Mesh& mesh = reduction.mesh;
  if (!mesh.has_corner_table()) mesh.build_corner_table();
  assert(reduction.scaffold_face.size() == mesh.num_faces());
  assert(reduction.scaffold_vertex.size() == mesh.num_vertices());
  assert(reduction.original_vertex.size() == mesh.num_vertices());
  require_sphere(mesh);

  ConstrainedSilhouette out;
  const ScreenCoordinates screen = screen_coordinates(mesh, orientation);
  out.waypoints.assign(waypoints.begin(), waypoints.end());
  std::vector<char> admissible = admissible_corners(reduction, waypoints);
  out.corners = choose_corners(screen, admissible);
  std::vector<char> near_jacobi = near_jacobi_vertices(mesh, screen, out.jacobi_edges);
  assign_waypoints(screen, waypoints, out);
  trace_paths(reduction, std::move(near_jacobi), screen, waypoints, out);

  const std::vector<Index> region = silhouette_regions(mesh, out.paths);
  const Index front = front_region(mesh, out.paths, region);
  mark_front(mesh, orientation, region, front, out);
  return out;
}

}  // namespace genusmap
