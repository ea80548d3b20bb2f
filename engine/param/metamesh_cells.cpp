#include "metamesh_cells.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <queue>
#include <set>
#include <span>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "portable_math.h"
#include "predicates.h"

namespace genusmap::detail {

double min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  auto angle = [](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
    const Eigen::Vector3d u = q - p, v = r - p;
    return portable::atan2(u.cross(v).norm(), u.dot(v));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

double sin_min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double ab = (b - a).squaredNorm(), bc = (c - b).squaredNorm(), ca = (a - c).squaredNorm();
  const double shortest = std::min({ab, bc, ca});
  const double longer = ab * bc * ca / shortest;  // product of the two longer edges, squared
  const double area2 = (b - a).cross(c - a).norm();
  return longer > 0 ? area2 / std::sqrt(longer) : 0.0;
}

double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  // Voronoi regions of the triangle's features (Ericson, Real-Time Collision Detection, 5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = va + vb + vc;
  if (!(denom > 0)) return std::min({ap.norm(), bp.norm(), cp.norm()});  // degenerate triangle
  return (p - (a + ab * (vb / denom) + ac * (vc / denom))).norm();
}

namespace {

struct Tri {
  std::array<Index, 3> v{};
  std::array<Index, 3> nb{kInvalid, kInvalid, kInvalid};  ///< across the edge opposite corner k
  std::array<char, 3> fixed{1, 1, 1};                     ///< the edge must stay
  char scaffold = 0;
};

/// An edge of a replaced triangle seen from outside the replaced set.
struct OuterEdge {
  Index from, to, neighbour;
  char fixed;
};

/// Below this sine of its smallest angle a face counts as a sliver (1 degree); below
/// kDegenerateAngle as degenerate, never made by a flip.
constexpr double kSliverAngle = 0.0174524;
constexpr double kDegenerateAngle = 1e-6;
/// Points one target edge may get in one cell (crossings with inner edges).
constexpr int kCrossingsPerEdge = 2;
/// A crossing point this fraction of an inner edge away from its ends (at both ends of the
/// morph) makes no sliver worse than the faces it splits.
constexpr double kCrossingMargin = 0.1;

class CellTriangulation {
public:
  CellTriangulation(const CellInput& in, const CellOptions& options)
      : in_(in), options_(options), points_(in.points) {
    const std::size_t n = in.triangles.size();
    tris_.resize(n);
    bucket_.resize(n);
    version_.assign(n, 0);
    for (std::size_t t = 0; t < n; ++t) {
      tris_[t].v = in.triangles[t];
      tris_[t].scaffold = in.scaffold[t];
    }
    // Neighbours inside the cell by matching half-edges; unmatched ones are the cell's boundary.
    std::vector<std::pair<std::uint64_t, Index>> half;
    half.reserve(3 * n);
    for (Index t = 0; t < n; ++t)
      for (int k = 0; k < 3; ++k)
        half.push_back({directed(tris_[t].v[(k + 1) % 3], tris_[t].v[(k + 2) % 3]), 3 * t + k});
    std::sort(half.begin(), half.end());
    for (Index t = 0; t < n; ++t)
      for (int k = 0; k < 3; ++k) {
        const std::uint64_t reverse = directed(tris_[t].v[(k + 2) % 3], tris_[t].v[(k + 1) % 3]);
        const auto it = std::lower_bound(half.begin(), half.end(), std::pair{reverse, Index{0}});
        if (it != half.end() && it->first == reverse) {
          tris_[t].nb[k] = it->second / 3;
          tris_[t].fixed[k] = in.fixed[t][k];
        }
      }
    candidates_begin_ = in.existing + in.boundary_points;
    const std::size_t candidates = in.points.size() - candidates_begin_;
    state_.assign(candidates, 0);
    where_.assign(candidates, kInvalid);
    for (std::size_t k = 0; k < candidates; ++k) {
      bucket_[in.candidate_triangle[k]].push_back(Index(candidates_begin_ + k));
      where_[k] = in.candidate_triangle[k];
    }
    budget_ = 4 * (in.points.size() + n) + 64;
    for (std::size_t k = 0; k < candidates; ++k)
      by_target_.push_back({in.candidate_target[k], Index(candidates_begin_ + k)});
    std::sort(by_target_.begin(), by_target_.end());
  }

  CellOutput run() {
    CellOutput out;
    insert_boundary_points();
    // The cell's own faces first: the fans the target seams left are flipped towards better angles.
    std::vector<Index> all(tris_.size());
    for (Index t = 0; t < all.size(); ++t) all[t] = t;
    legalize(all);
    refine(out);
    out.flips = flips_;
    out.triangles.reserve(tris_.size());
    for (const Tri& t : tris_) {
      out.triangles.push_back(t.v);
      out.scaffold.push_back(t.scaffold);
      if (!t.scaffold && folded(t.v)) ++out.folded;
    }
    out.changed =
        flips_ > 0 || !out.inserted.empty() || in_.boundary_points > 0 || !out.crossing_points.empty();
    std::sort(out.inserted.begin(), out.inserted.end());
    for (const Index c : out.inserted) out.inserted_p0.push_back(point(c).p0);
    return out;
  }

private:
  static std::uint64_t directed(Index a, Index b) { return std::uint64_t{a} << 32 | b; }
  static std::uint64_t undirected(Index a, Index b) { return a < b ? directed(a, b) : directed(b, a); }

  const CellPoint& point(Index i) const { return points_[i]; }
  bool is_candidate(Index i) const { return i >= candidates_begin_ && i < in_.points.size(); }
  Index candidate(Index point_index) const { return point_index - Index(candidates_begin_); }

  bool folded(const std::array<Index, 3>& v) const {
    const CellPoint &a = point(v[0]), &b = point(v[1]), &c = point(v[2]);
    const Eigen::Vector3d n = (b.p1 - a.p1).cross(c.p1 - a.p1);
    return !(n.dot(a.n1 + b.n1 + c.n1) > 0);
  }

  double angle_t0(const std::array<Index, 3>& v) const {
    return sin_min_angle(point(v[0]).p0, point(v[1]).p0, point(v[2]).p0);
  }

  /// The worst crossing of the cell's segment a-b with the target's edges (cached per edge).
  const CellCrossing& crossing(Index a, Index b) {
    const std::uint64_t key = undirected(a, b);
    if (const auto it = cache_.find(key); it != cache_.end()) return it->second;
    CellCrossing found;  // s from the lower point index
    if (options_.worst_crossing)
      found =
          a < b ? options_.worst_crossing(point(a), point(b)) : options_.worst_crossing(point(b), point(a));
    return cache_.emplace(key, found).first->second;
  }
  /// The crossing's parameter measured from a.
  double crossing_param(Index a, Index b) {
    const double s = crossing(a, b).s;
    return a < b ? s : 1 - s;
  }

  /// Smallest angle (its sine) at both ends (at t = 0 only inside the target's scaffold); lowered below any
  /// faithful triangle's when an inner edge crosses the target beyond the tolerance (the farther,
  /// the lower), and below any unfolded triangle's when the triangle folds at t = 1. `fixed`: its edges that
  /// stay (their crossings were settled with the neighbouring cell).
  double quality(const std::array<Index, 3>& v, char scaffold, const std::array<char, 3>& fixed) {
    const CellPoint &a = point(v[0]), &b = point(v[1]), &c = point(v[2]);
    double q = sin_min_angle(a.p0, b.p0, c.p0);
    if (scaffold) return q;
    q = std::min(q, sin_min_angle(a.p1, b.p1, c.p1));
    if (folded(v)) return q - 64;
    double error = 0;
    for (int k = 0; k < 3; ++k)
      if (!fixed[k]) error = std::max(error, crossing(v[(k + 1) % 3], v[(k + 2) % 3]).error);
    // Beyond the tolerance the farther crossing is the worse face, whatever its angles.
    if (error > options_.tolerance) return q - 2 - std::min(portable::log2(error / options_.tolerance), 32.0);
    return q;
  }

  /// Orientation at t = 0 in the cell's plane: +1, or 0 when not clearly counter-clockwise.
  int orient0(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) const {
    const Eigen::Vector3d u = b - a, v = c - a;
    return u.cross(v).dot(in_.normal0) > 1e-12 * u.norm() * v.norm() ? 1 : 0;
  }
  int orient0(Index a, Index b, Index c) const { return orient0(point(a).p0, point(b).p0, point(c).p0); }

  int orient(Index a, Index b, Index c) const {
    return orient2d_exact(point(a).uv.data(), point(b).uv.data(), point(c).uv.data());
  }
  int orient_point(Index a, Index b, const Eigen::Vector2d& p) const {
    return orient2d_exact(point(a).uv.data(), point(b).uv.data(), p.data());
  }

  bool contains(const Tri& t, const Eigen::Vector2d& p) const {
    for (int k = 0; k < 3; ++k)
      if (orient_point(t.v[(k + 1) % 3], t.v[(k + 2) % 3], p) < 0) return false;
    return true;
  }

  /// Replaces triangles `old` by `fresh` (the first in old's slots, the rest appended), linking
  /// them to each other and to old's outside neighbours; an edge of fresh matched neither way is a
  /// boundary edge (half of a split boundary edge). The halves of a split edge a-b (at x) keep its
  /// fixed flag. Candidates of old go to the fresh triangle holding them. Returns fresh's slots.
  std::vector<Index> replace(std::span<const Index> old, std::span<const std::array<Index, 3>> fresh,
                             std::span<const char> scaffold, Index split_a = kInvalid,
                             Index split_b = kInvalid, Index x = kInvalid, char split_fixed = 1) {
    std::vector<OuterEdge> outer;
    std::vector<Index> moved;
    for (const Index t : old) {
      for (int k = 0; k < 3; ++k) {
        const Index n = tris_[t].nb[k];
        if (n == kInvalid || std::find(old.begin(), old.end(), n) == old.end())
          outer.push_back({tris_[t].v[(k + 1) % 3], tris_[t].v[(k + 2) % 3], n, tris_[t].fixed[k]});
      }
      moved.insert(moved.end(), bucket_[t].begin(), bucket_[t].end());
      bucket_[t].clear();
    }
    std::vector<Index> slot(fresh.size());
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      if (i < old.size()) {
        slot[i] = old[i];
      } else {
        slot[i] = Index(tris_.size());
        tris_.emplace_back();
        bucket_.emplace_back();
        version_.push_back(0);
      }
      tris_[slot[i]].v = fresh[i];
      tris_[slot[i]].scaffold = scaffold[i];
      ++version_[slot[i]];
    }
    const auto half_of_split = [&](Index p, Index q) {
      return (p == x && (q == split_a || q == split_b)) || (q == x && (p == split_a || p == split_b));
    };
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      Tri& t = tris_[slot[i]];
      for (int k = 0; k < 3; ++k) {
        const Index p = t.v[(k + 1) % 3], q = t.v[(k + 2) % 3];
        t.nb[k] = kInvalid;
        t.fixed[k] = 1;
        bool found = false;
        for (std::size_t j = 0; j < fresh.size() && !found; ++j)
          for (int l = 0; l < 3 && !found; ++l)
            if (fresh[j][(l + 1) % 3] == q && fresh[j][(l + 2) % 3] == p) {
              t.nb[k] = slot[j];
              t.fixed[k] = half_of_split(p, q) ? split_fixed : 0;
              found = true;
            }
        for (const OuterEdge& e : outer)
          if (!found && e.from == p && e.to == q) {
            t.nb[k] = e.neighbour;
            t.fixed[k] = e.fixed;
            found = true;
            if (e.neighbour != kInvalid) {
              Tri& n = tris_[e.neighbour];
              for (int l = 0; l < 3; ++l)
                if (n.v[(l + 1) % 3] == q && n.v[(l + 2) % 3] == p) n.nb[l] = slot[i];
            }
          }
      }
    }
    for (const Index c : moved) {
      const Eigen::Vector2d& p = point(c).uv;
      Index best = slot[0];
      double best_margin = -1e300;
      for (const Index s : slot) {
        if (contains(tris_[s], p)) {
          best = s;
          break;
        }
        // Not inside any (rounding at a fixed edge): the triangle it is least outside of.
        double margin = 1e300;
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector2d a = point(tris_[s].v[(k + 1) % 3]).uv, b = point(tris_[s].v[(k + 2) % 3]).uv;
          const Eigen::Vector2d e = b - a;
          margin = std::min(margin, (e.x() * (p - a).y() - e.y() * (p - a).x()) / std::max(e.norm(), 1e-300));
        }
        if (margin > best_margin) best_margin = margin, best = s;
      }
      bucket_[best].push_back(c);
      where_[candidate(c)] = best;
    }
    touched_.insert(touched_.end(), slot.begin(), slot.end());
    return slot;
  }

  /// Splits the edge opposite corner k of triangle t at point x (on it).
  std::vector<Index> split_edge(Index t, int k, Index x) {
    const Tri tri = tris_[t];
    const Index c = tri.v[k], a = tri.v[(k + 1) % 3], b = tri.v[(k + 2) % 3];
    const Index u = tri.nb[k];
    if (u == kInvalid) {
      const std::array<std::array<Index, 3>, 2> fresh = {{{c, a, x}, {c, x, b}}};
      const std::array<char, 2> flags = {tri.scaffold, tri.scaffold};
      return replace(std::array{t}, fresh, flags, a, b, x, tri.fixed[k]);
    }
    const Tri& other = tris_[u];
    int j = 0;
    while (other.nb[j] != t) ++j;
    const Index d = other.v[j];
    const std::array<std::array<Index, 3>, 4> fresh = {{{c, a, x}, {d, b, x}, {c, x, b}, {d, x, a}}};
    const std::array<char, 4> flags = {tri.scaffold, other.scaffold, tri.scaffold, other.scaffold};
    return replace(std::array{t, u}, fresh, flags, a, b, x, tri.fixed[k]);
  }

  std::vector<Index> split_triangle(Index t, Index x) {
    const Tri tri = tris_[t];
    const auto& v = tri.v;
    const std::array<std::array<Index, 3>, 3> fresh = {{{x, v[1], v[2]}, {v[0], x, v[2]}, {v[0], v[1], x}}};
    const std::array<char, 3> flags = {tri.scaffold, tri.scaffold, tri.scaffold};
    return replace(std::array{t}, fresh, flags);
  }

  /// The boundary points on their boundary edges, each edge's points in order.
  void insert_boundary_points() {
    std::vector<std::pair<std::uint64_t, Index>> last;  // edge (from, to) -> last point put on it
    for (std::size_t i = 0; i < in_.boundary_points; ++i) {
      const Index x = Index(in_.existing + i);
      const CellInput::OnEdge& on = in_.boundary[i];
      const std::uint64_t edge = directed(on.from, on.to);
      auto at = std::find_if(last.begin(), last.end(), [&](const auto& e) { return e.first == edge; });
      const Index from = at == last.end() ? on.from : at->second;
      bool done = false;
      for (Index t = 0; t < tris_.size() && !done; ++t)
        for (int k = 0; k < 3 && !done; ++k)
          if (tris_[t].nb[k] == kInvalid && tris_[t].v[(k + 1) % 3] == from &&
              tris_[t].v[(k + 2) % 3] == on.to) {
            split_edge(t, k, x);
            done = true;
          }
      assert(done);
      if (at == last.end())
        last.push_back({edge, x});
      else
        at->second = x;
    }
  }

  /// Lawson flips from the given triangles: an edge off the fixed ones is flipped when the quad
  /// around it is strictly convex in the domain (t = 0 stays exact), the flip makes no sliver at
  /// t = 0 worse than the pair had, and it raises the smaller quality of its two triangles. Every
  /// flip raises the sorted vector of qualities lexicographically, so this ends; a cap guards
  /// against rounding.
  void legalize(std::vector<Index> stack) {
    legalize(stack, true);
    legalize(std::move(stack), false);
  }

  /// d strictly inside the domain circumcircle of the counter-clockwise (c, a, b), with a margin
  /// against rounding (no exact predicate needed: a wrong answer costs a flip, not validity).
  bool in_circle(Index c, Index a, Index b, Index d) const {
    const Eigen::Vector2d pc = point(c).uv - point(d).uv, pa = point(a).uv - point(d).uv,
                          pb = point(b).uv - point(d).uv;
    const double det = pc.squaredNorm() * (pa.x() * pb.y() - pa.y() * pb.x()) -
                       pa.squaredNorm() * (pc.x() * pb.y() - pc.y() * pb.x()) +
                       pb.squaredNorm() * (pc.x() * pa.y() - pc.y() * pa.x());
    const double scale = pc.squaredNorm() * pa.norm() * pb.norm() + pa.squaredNorm() * pc.norm() * pb.norm() +
                         pb.squaredNorm() * pc.norm() * pa.norm();
    return det > 1e-10 * scale;
  }

  /// Delaunay flips in the domain first (Lawson's flips reach the constrained Delaunay
  /// triangulation from any start, so a cell that is a long thin strip in the domain gets edges
  /// across it rather than fans along it), then flips by quality.
  void legalize(std::vector<Index> stack, bool delaunay) {
    std::size_t budget = 64 * tris_.size() + 256;
    while (!stack.empty() && budget > 0) {
      const Index t = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        if (tris_[t].fixed[k] || tris_[t].nb[k] == kInvalid) continue;
        const Index u = tris_[t].nb[k];
        const Tri a_tri = tris_[t], b_tri = tris_[u];
        int j = 0;
        while (b_tri.nb[j] != t) ++j;
        const Index c = a_tri.v[k], a = a_tri.v[(k + 1) % 3], b = a_tri.v[(k + 2) % 3], d = b_tri.v[j];
        if (orient(c, a, d) <= 0 || orient(d, b, c) <= 0 || !orient0(c, a, d) || !orient0(d, b, c)) continue;
        if (point(c).seam && point(d).seam) continue;
        // Rounding lets the orientation test pass for points along one source edge: a flip never
        // makes a degenerate face, nor a sliver at t = 0 worse than the pair had.
        const double t0_before = std::min(angle_t0(a_tri.v), angle_t0(b_tri.v));
        const double t0_after = std::min(angle_t0({c, a, d}), angle_t0({d, b, c}));
        if (!(t0_after > kDegenerateAngle)) continue;
        if (delaunay) {
          if (!in_circle(c, a, b, d)) continue;
        } else if (t0_after < std::min(kSliverAngle, t0_before)) {
          continue;
        }
        const double before = std::min(quality(a_tri.v, a_tri.scaffold, a_tri.fixed),
                                       quality(b_tri.v, b_tri.scaffold, b_tri.fixed));
        // The new faces' edges: (c, a) and (b, c) of t, (a, d) and (d, b) of u, and (c, d).
        const std::array<char, 3> fixed_cad = {b_tri.fixed[(j + 1) % 3], 0, a_tri.fixed[(k + 2) % 3]};
        const std::array<char, 3> fixed_dbc = {a_tri.fixed[(k + 1) % 3], 0, b_tri.fixed[(j + 2) % 3]};
        const double after = std::min(quality({c, a, d}, a_tri.scaffold, fixed_cad),
                                      quality({d, b, c}, b_tri.scaffold, fixed_dbc));
        if (!delaunay && !(after > before + 1e-9)) continue;
        const std::array<std::array<Index, 3>, 2> fresh = {{{c, a, d}, {d, b, c}}};
        const std::array<char, 2> flags = {a_tri.scaffold, b_tri.scaffold};
        const std::vector<Index> slots = replace(std::array{t, u}, fresh, flags);
        ++flips_;
        --budget;
        stack.insert(stack.end(), slots.begin(), slots.end());
        break;
      }
    }
  }

  /// Distance at t = 1 from candidate c to triangle t. Not the distance to the triangle's point at
  /// c's domain point: the map may slide along the surface; what shows is how far the target is
  /// from the metamesh (and, when every target point over a face is this close to it, how far the
  /// face is from the target).
  double error(Index c, Index t) const {
    const Tri& tri = tris_[t];
    return point_triangle_distance(point(c).p1, point(tri.v[0]).p1, point(tri.v[1]).p1, point(tri.v[2]).p1);
  }

  /// A point that would only make a sliver: near a vertex of its triangle or an edge of it that
  /// must stay, relative to the target's own spacing there (r0 in the domain, r1 at t = 1).
  bool would_make_sliver(const CellPoint& x, const Tri& t, double r0, double r1) const {
    for (int j = 0; j < 3; ++j) {
      const CellPoint &v = point(t.v[j]), &a = point(t.v[(j + 1) % 3]), &b = point(t.v[(j + 2) % 3]);
      if ((x.uv - v.uv).norm() < r0 || (x.p1 - v.p1).norm() < r1) return true;
      if (t.fixed[j] &&
          (point_segment_distance(x.uv, a.uv, b.uv) < r0 || point_segment_distance(x.p1, a.p1, b.p1) < r1))
        return true;
    }
    return false;
  }

  /// Folded at t = 1 or a sliver at either end: its worst point is inserted whatever its error.
  bool bad_triangle(const std::array<Index, 3>& v) const {
    const CellPoint &a = point(v[0]), &b = point(v[1]), &c = point(v[2]);
    return folded(v) || sin_min_angle(a.p0, b.p0, c.p0) < kSliverAngle ||
           sin_min_angle(a.p1, b.p1, c.p1) < kSliverAngle;
  }

  /// Per triangle, the point it needs most: a pending candidate inside (item = its point index)
  /// or the worst crossing of an inner edge (item = kEdge + the edge's corner).
  static constexpr Index kEdge = ~Index{3};
  using Entry = std::tuple<int, double, Index, Index, Index>;  // bad, error, triangle, version, item

  void push(std::priority_queue<Entry>& queue, Index t) {
    if (tris_[t].scaffold) {
      // Inside the target's scaffold only t = 0 shows: a sliver there takes the candidate
      // farthest from its corners (the scaffold's own vertices are candidates there).
      if (!(angle_t0(tris_[t].v) < kSliverAngle)) return;
      double farthest = 0;
      Index item = kInvalid;
      for (const Index c : bucket_[t]) {
        if (state_[candidate(c)] != 0 || !in_.candidate_scaffold[candidate(c)]) continue;
        double nearest = std::numeric_limits<double>::infinity();
        for (const Index v : tris_[t].v) nearest = std::min(nearest, (point(c).uv - point(v).uv).norm());
        if (nearest > farthest) farthest = nearest, item = c;
      }
      if (item != kInvalid) queue.push({1, farthest, t, version_[t], item});
      return;
    }
    double worst = 0;
    Index item = kInvalid;
    for (const Index c : bucket_[t])
      if (state_[candidate(c)] == 0 && !in_.candidate_scaffold[candidate(c)])
        if (const double e = error(c, t); e > worst) worst = e, item = c;
    for (int k = 0; k < 3; ++k) {
      if (tris_[t].fixed[k] || unfixable_.count(undirected(tris_[t].v[(k + 1) % 3], tris_[t].v[(k + 2) % 3])))
        continue;
      if (const double e = crossing(tris_[t].v[(k + 1) % 3], tris_[t].v[(k + 2) % 3]).error; e > worst)
        worst = e, item = kEdge + Index(k);
    }
    if (item == kInvalid) return;
    const bool bad = bad_triangle(tris_[t].v);
    if (!bad && worst <= options_.tolerance) return;
    queue.push({bad ? 1 : 0, worst, t, version_[t], item});
  }

  /// Inserts candidate c (in its triangle) with flips around it, unless it would only make a
  /// sliver (then it is dropped, kept in its bucket: its error still counts).
  bool insert_candidate(Index c, CellOutput& out) {
    const Index k = candidate(c);
    const Index t = where_[k];
    const Tri& tri = tris_[t];
    int on_edge = -1, outside = 0;
    for (int j = 0; j < 3; ++j) {
      const int o = orient_point(tri.v[(j + 1) % 3], tri.v[(j + 2) % 3], point(c).uv);
      if (o == 0) on_edge = j;
      if (o < 0) ++outside;
    }
    // Needed by the tolerance, it goes in unless it all but coincides with what is there.
    const double radius =
        error(c, t) > options_.tolerance ? 0.1 * options_.drop_radius : options_.drop_radius;
    if (would_make_sliver(point(c), tri, radius * in_.candidate_spacing0[k],
                          radius * in_.candidate_spacing1[k]) ||
        outside > 0 || (on_edge >= 0 && tri.fixed[on_edge])) {
      state_[k] = 2;
      return false;
    }
    // Its point at t = 0: where its domain point lies in this triangle (in several faces of the
    // prepared source mesh the domain is a piecewise-linear image of the input face, so the point
    // first found for it may lie in another triangle at t = 0).
    {
      const Eigen::Vector2d &x = point(c).uv, &u0 = point(tri.v[0]).uv, &u1 = point(tri.v[1]).uv,
                            &u2 = point(tri.v[2]).uv;
      auto cross = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
        return p.x() * q.y() - p.y() * q.x();
      };
      const double area = cross(u1 - u0, u2 - u0);
      double b0 = cross(u1 - x, u2 - x) / area, b1 = cross(u2 - x, u0 - x) / area;
      if (on_edge == 0) b0 = 0;
      if (on_edge == 1) b1 = 0;
      double b2 = 1 - b0 - b1;
      if (on_edge == 2) b2 = 0, b1 = 1 - b0;
      points_[c].p0 = b0 * point(tri.v[0]).p0 + b1 * point(tri.v[1]).p0 + b2 * point(tri.v[2]).p0;
    }
    state_[k] = 1;
    out.inserted.push_back(c);
    auto& b = bucket_[t];
    b.erase(std::find(b.begin(), b.end(), c));
    --budget_;
    legalize(on_edge >= 0 ? split_edge(t, on_edge, c) : split_triangle(t, c));
    return true;
  }

  /// Whether splitting the edge opposite corner k of triangle t at p makes faces no thinner than
  /// twice the sliver angle, at t = 0 and (off the target's scaffold) at t = 1.
  bool splits_well(Index t, int k, const CellPoint& p) const {
    const Index c = tris_[t].v[k], a = tris_[t].v[(k + 1) % 3], b = tris_[t].v[(k + 2) % 3];
    std::vector<std::pair<Index, char>> apex = {{c, tris_[t].scaffold}};
    if (const Index u = tris_[t].nb[k]; u != kInvalid) {
      int j = 0;
      while (tris_[u].nb[j] != t) ++j;
      apex.push_back({tris_[u].v[j], tris_[u].scaffold});
    }
    for (const auto& [d, scaffold] : apex)
      for (const Index e : {a, b}) {
        if (sin_min_angle(point(d).p0, point(e).p0, p.p0) < 2 * kSliverAngle) return false;
        if (!scaffold && sin_min_angle(point(d).p1, point(e).p1, p.p1) < 2 * kSliverAngle) return false;
      }
    return true;
  }

  /// Splits the inner edge opposite corner k of triangle t at its crossing x with a target edge,
  /// when that makes no sliver.
  bool insert_crossing(Index t, int k, const CellCrossing& x, CellOutput& out) {
    const Index a = tris_[t].v[(k + 1) % 3], b = tris_[t].v[(k + 2) % 3];
    const CellPoint &pa = point(a), &pb = point(b);
    const double s = a < b ? x.s : 1 - x.s;  // from a
    CellPoint p;
    p.uv = (1 - s) * pa.uv + s * pb.uv;
    p.p0 = (1 - s) * pa.p0 + s * pb.p0;
    p.p1 = x.p1;
    p.n1 = x.n1;
    p.on_target = x.on_target;
    // At most kCrossingsPerEdge points per target edge and cell (the points on a target edge are
    // not a finite set, and the edges a point makes cross the same target edges again), and only
    // where it makes no sliver
    // (away from the edge's ends, the second only twice beyond the tolerance, or where the faces
    // it makes are no slivers at either end).
    auto& count = crossed_[undirected(x.u, x.w)];
    const double l1 = (pb.p1 - pa.p1).norm();
    const bool away = s >= kCrossingMargin && s <= 1 - kCrossingMargin &&
                      std::min((p.p1 - pa.p1).norm(), (p.p1 - pb.p1).norm()) >= kCrossingMargin * l1;
    if (count >= kCrossingsPerEdge ||
        !((away && (count == 0 || x.error > 2 * options_.tolerance)) || splits_well(t, k, p)))
      return false;
    ++count;
    const Index id = Index(points_.size());
    points_.push_back(p);
    out.crossing_points.push_back(p);
    out.crossing_targets.push_back(p.on_target);
    --budget_;
    legalize(split_edge(t, k, id));
    return true;
  }

  /// Inserts, worst first, the target points farther than the tolerance from the cell at t = 1,
  /// and the worst point of triangles folded at t = 1 or slivers; each insertion is followed by
  /// flips around it. At most budget_ insertions.
  void refine(CellOutput& out) {
    std::priority_queue<Entry> queue;
    for (Index t = 0; t < tris_.size(); ++t) push(queue, t);
    while (!queue.empty() && budget_ > 0) {
      const auto [bad, e, t, version, item] = queue.top();
      queue.pop();
      if (version != version_[t]) continue;
      touched_.clear();
      if (item >= kEdge) {
        // An inner edge crossing a target edge too far from the target: the end of that target
        // edge nearer the crossing goes in (else the other), when it is a candidate of this cell.
        const int k = int(item - kEdge);
        const Index a = tris_[t].v[(k + 1) % 3], b = tris_[t].v[(k + 2) % 3];
        const CellCrossing x = crossing(a, b);
        bool done = false;
        for (const Index q : {x.lambda <= 0.5 ? x.u : x.w, x.lambda <= 0.5 ? x.w : x.u, x.z0, x.z1}) {
          const auto it = std::lower_bound(by_target_.begin(), by_target_.end(), std::pair{q, Index{0}});
          if (done || it == by_target_.end() || it->first != q || state_[candidate(it->second)] != 0 ||
              in_.candidate_scaffold[candidate(it->second)])
            continue;
          done = insert_candidate(it->second, out);
        }
        // A crossing point only where the tolerance needs it: for a poor face it would make more.
        if (!done && options_.insert_crossings && x.error > options_.tolerance)
          done = insert_crossing(t, k, x, out);
        if (!done) {
          unfixable_.insert(undirected(a, b));
          residual_ = std::max(residual_, x.error);
          push(queue, t);
          continue;
        }
      } else if (!insert_candidate(item, out)) {
        push(queue, t);
        continue;
      }
      std::sort(touched_.begin(), touched_.end());
      touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
      for (const Index s : touched_) push(queue, s);
    }
    out.max_error = residual_;
    for (Index t = 0; t < tris_.size(); ++t) {
      if (tris_[t].scaffold) continue;
      for (const Index c : bucket_[t])
        if (!in_.candidate_scaffold[candidate(c)]) out.max_error = std::max(out.max_error, error(c, t));
      for (int k = 0; k < 3; ++k)
        if (!tris_[t].fixed[k]) {
          const Index a = tris_[t].v[(k + 1) % 3], b = tris_[t].v[(k + 2) % 3];
          const CellCrossing& x = crossing(a, b);
          out.max_error = std::max(out.max_error, x.error);
        }
    }
  }

  const CellInput& in_;
  const CellOptions& options_;
  std::vector<CellPoint> points_;
  std::size_t candidates_begin_ = 0;
  std::vector<Tri> tris_;
  std::vector<std::vector<Index>> bucket_;  // per triangle: the candidates inside it
  std::vector<Index> version_;              // per triangle slot: bumped when replaced
  std::vector<char> state_;     // per candidate: 0 pending, 1 inserted, 2 dropped (kept in its bucket)
  std::vector<Index> where_;    // per candidate: the triangle whose bucket holds it
  std::vector<Index> touched_;  // triangles replaced since the last insertion
  std::vector<std::pair<Index, Index>> by_target_;         // (target vertex, point index) of the candidates
  std::unordered_map<std::uint64_t, CellCrossing> cache_;  // per edge (lookups only: no order)
  std::set<std::uint64_t> unfixable_;     // inner edges whose worst crossing would only make a sliver
  std::map<std::uint64_t, int> crossed_;  // per target edge: the crossing points put on it
  double residual_ = 0;
  std::size_t budget_ = 0;
  std::size_t flips_ = 0;
};

}  // namespace

CellOutput triangulate_cell(const CellInput& cell, const CellOptions& options) {
  return CellTriangulation(cell, options).run();
}

}  // namespace genusmap::detail
