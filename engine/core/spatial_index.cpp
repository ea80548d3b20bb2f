#include "spatial_index.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

namespace genusmap {

namespace {

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Leaves hold kLeafSize / 2 to kLeafSize triangles (a larger set is halved).
constexpr std::size_t kLeafSize = 6;
// Subtrees smaller than this are built by the task that reaches them.
constexpr std::size_t kParallelBuildSize = 8192;
// A median split halves the count, so the depth stays below 33 for any Index-sized input and a
// depth-first stack never holds more than depth + 1 entries.
constexpr int kStackSize = 64;

// ---- Bounding-volume hierarchy build, shared by both dimensions ---------------------------------

/// One triangle while the hierarchy is built: the key it is split on. Boxes are computed afterwards
/// from the reordered corners, so the build moves 24-32 bytes per triangle.
template <int D>
struct BuildItem {
  std::array<double, D> centroid;
  Index id;
};

/// Number of nodes of the hierarchy over n triangles. The shape depends on the count alone
/// (leaf at <= kLeafSize, else halves), so every subtree's node range is known before it is built
/// and the flat layout is the same whatever the number of threads. Only two counts occur per
/// level, so the table is short.
class NodeCounts {
public:
  explicit NodeCounts(std::size_t n) { count(n); }
  std::size_t operator()(std::size_t n) const {
    for (const auto& [size, nodes] : table_)
      if (size == n) return nodes;
    assert(false && "subtree size outside the precomputed table");
    return 0;
  }

private:
  std::size_t count(std::size_t n) {
    for (const auto& [size, nodes] : table_)
      if (size == n) return nodes;
    const std::size_t nodes = n <= kLeafSize ? 1 : 1 + count(n / 2) + count(n - n / 2);
    table_.emplace_back(n, nodes);
    return nodes;
  }
  std::vector<std::pair<std::size_t, std::size_t>> table_;
};

/// Splits items at the median centroid on the longer axis of the centroid bounds, recursively;
/// sets the nodes' links (boxes come later, from fit_boxes).
template <int D, class Node>
void build_subtree(std::span<BuildItem<D>> items, std::size_t first_slot, Index node_index,
                   std::span<Node> nodes, const NodeCounts& counts) {
  Node& node = nodes[node_index];
  const std::size_t n = items.size();
  if (n <= kLeafSize) {
    node.index = static_cast<Index>(first_slot);
    node.count = static_cast<Index>(n);
    return;
  }
  std::array<double, D> lo = items[0].centroid, hi = items[0].centroid;
  for (const BuildItem<D>& item : items.subspan(1))
    for (int k = 0; k < D; ++k) {
      lo[k] = std::min(lo[k], item.centroid[k]);
      hi[k] = std::max(hi[k], item.centroid[k]);
    }
  int axis = 0;
  for (int k = 1; k < D; ++k)
    if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
  const std::size_t half = n / 2;
  // Ties broken by triangle index, so equal centroids (duplicated triangles) split the same way
  // with any standard library.
  std::nth_element(
      items.begin(), items.begin() + half, items.end(), [axis](const BuildItem<D>& a, const BuildItem<D>& b) {
        return a.centroid[axis] < b.centroid[axis] || (a.centroid[axis] == b.centroid[axis] && a.id < b.id);
      });
  const Index left = node_index + 1;
  const Index right = static_cast<Index>(left + counts(half));
  const auto build_left = [&] { build_subtree<D>(items.first(half), first_slot, left, nodes, counts); };
  const auto build_right = [&] {
    build_subtree<D>(items.subspan(half), first_slot + half, right, nodes, counts);
  };
  if (n >= kParallelBuildSize) {
    tbb::parallel_invoke(build_left, build_right);
  } else {
    build_left();
    build_right();
  }
  node.index = right;
  node.count = 0;
}

/// Builds the flat hierarchy over `items` (reordered into leaf order) and returns its nodes.
template <int D, class Node>
std::vector<Node> build_hierarchy(std::vector<BuildItem<D>>& items) {
  if (items.empty()) return {};
  const NodeCounts counts(items.size());
  std::vector<Node> nodes(counts(items.size()));
  build_subtree<D, Node>(items, 0, 0, nodes, counts);
  return nodes;
}

/// Node boxes from the corners in leaf order (3 per slot). Children come after their parent in
/// the depth-first layout, so one backward sweep sees every child before its parent.
template <int D, class Node, class Point>
void fit_boxes(std::span<Node> nodes, std::span<const Point> corners) {
  for (std::size_t i = nodes.size(); i-- > 0;) {
    Node& node = nodes[i];
    if (node.count == 0) {
      const Node &left = nodes[i + 1], &right = nodes[node.index];
      for (int k = 0; k < D; ++k) {
        node.lo[k] = std::min(left.lo[k], right.lo[k]);
        node.hi[k] = std::max(left.hi[k], right.hi[k]);
      }
      continue;
    }
    const Point* first = &corners[3 * std::size_t(node.index)];
    for (int k = 0; k < D; ++k) node.lo[k] = node.hi[k] = first->coeff(k);
    for (const Point* q = first + 1; q != first + 3 * node.count; ++q)
      for (int k = 0; k < D; ++k) {
        node.lo[k] = std::min(node.lo[k], q->coeff(k));
        node.hi[k] = std::max(node.hi[k], q->coeff(k));
      }
  }
}

template <int D, class Node, class Point>
double box_distance_squared(const Node& node, const Point& p) {
  double d2 = 0;
  for (int k = 0; k < D; ++k) {
    const double below = node.lo[k] - p[k], above = p[k] - node.hi[k];
    const double d = std::max({below, above, 0.0});
    d2 += d * d;
  }
  return d2;
}

/// Depth-first nearest search, nearer child first, pruned by the best squared distance so far
/// (from `best`: what another search found);
/// equal distances are still visited so that the leaf visitor can break ties by index whatever the
/// tree's shape. leaf(node, best) scans a leaf and lowers `best` for what it finds.
template <int Dim, class Node, class Point, class Leaf>
double nearest_search(const std::vector<Node>& nodes, const Point& p, double best, Leaf&& leaf) {
  struct Entry {
    Index node;
    double d2;
  };
  Entry queue[kStackSize];
  int top = 0;
  queue[top++] = {0, box_distance_squared<Dim>(nodes[0], p)};
  while (top > 0) {
    const Entry entry = queue[--top];
    if (entry.d2 > best) continue;
    const Node& node = nodes[entry.node];
    if (node.count == 0) {
      Entry near{entry.node + 1, box_distance_squared<Dim>(nodes[entry.node + 1], p)};
      Entry far{node.index, box_distance_squared<Dim>(nodes[node.index], p)};
      if (far.d2 < near.d2) std::swap(near, far);
      if (far.d2 <= best) queue[top++] = far;
      if (near.d2 <= best) queue[top++] = near;
      continue;
    }
    leaf(node, best);
  }
  return best;
}

// ---- Planar triangles ---------------------------------------------------------------------------

/// Twice the signed area of (a, b, p).
double orient(const Vector2& a, const Vector2& b, const Vector2& p) {
  return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x());
}

/// orient(a, b, p), always evaluated from the lexicographically smaller end of the edge, so that
/// the two triangles sharing an edge get exactly opposite values and the union of the triangles has
/// no cracks under rounding: a point on a shared edge is in at least one of them at tolerance 0.
double edge_orient(const Vector2& a, const Vector2& b, const Vector2& p) {
  if (b.x() < a.x() || (b.x() == a.x() && b.y() < a.y())) return -orient(b, a, p);
  return orient(a, b, p);
}

/// Signed areas of the sub-triangles opposite each corner (unnormalised barycentrics) and of the
/// triangle itself, all oriented so that the triangle's is >= 0.
struct PlanarBarycentrics {
  double o[3];
  double area;
};

PlanarBarycentrics planar_barycentrics(const Vector2* t, const Vector2& p) {
  PlanarBarycentrics b{{edge_orient(t[1], t[2], p), edge_orient(t[2], t[0], p), edge_orient(t[0], t[1], p)},
                       orient(t[0], t[1], t[2])};
  if (b.area < 0) {
    for (double& o : b.o) o = -o;
    b.area = -b.area;
  }
  return b;
}

/// Barycentrics >= -tolerance (relative to the area) and a triangle with area: the containment test
/// of locate().
bool contains(const PlanarBarycentrics& b, double tolerance) {
  const double bound = -tolerance * b.area;
  return b.area > 0 && b.o[0] >= bound && b.o[1] >= bound && b.o[2] >= bound;
}

Eigen::Vector3d clamped_barycentrics(const PlanarBarycentrics& b) {
  Eigen::Vector3d bary(b.o[0] / b.area, b.o[1] / b.area, b.o[2] / b.area);
  bary = bary.cwiseMax(0.0).cwiseMin(1.0);
  return bary / bary.sum();
}

/// Whether p is inside the node's box grown by `pad` times its extent on each axis. A triangle
/// with every barycentric >= -t contains p only if p is within 2 t of its own extent of its box
/// (two corners at most have negative weight); the node box is at least as large.
bool in_padded_box(const std::array<double, 2>& lo, const std::array<double, 2>& hi, const Vector2& p,
                   double pad) {
  for (int k = 0; k < 2; ++k) {
    const double grow = pad * (hi[k] - lo[k]);
    if (p[k] < lo[k] - grow || p[k] > hi[k] + grow) return false;
  }
  return true;
}

/// Every leaf whose box, padded by `pad`, holds p (a stack of node indices; children of node i are
/// i + 1 and node.index).
template <class Node, class Point, class Leaf>
void for_each_leaf_containing(const std::vector<Node>& nodes, const Point& p, double pad, Leaf&& leaf) {
  Index stack[kStackSize];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes[stack[--top]];
    if (!in_padded_box(node.lo, node.hi, p, pad)) continue;
    if (node.count == 0) {
      stack[top++] = node.index;
      stack[top++] = static_cast<Index>(&node - nodes.data()) + 1;
      continue;
    }
    leaf(node);
  }
}

/// Box padding for a barycentric bound of -tolerance, with a little slack for rounding.
double box_pad(double tolerance) { return 2 * std::max(tolerance, 0.0) + 1e-14; }

struct SegmentPoint {
  double distance_squared;
  double t;  // the closest point is (1 - t) a + t b
};

SegmentPoint closest_on_segment(const Vector2& a, const Vector2& b, const Vector2& p) {
  const Vector2 d = b - a;
  const double length_squared = d.squaredNorm();
  const double t = length_squared > 0 ? std::clamp((p - a).dot(d) / length_squared, 0.0, 1.0) : 0.0;
  // (1 - t) a + t b is exactly a or b at the ends, so a vertex is equally far from its two edges.
  const Vector2 q = (1 - t) * a + t * b;
  return {(p - q).squaredNorm(), t};
}

// ---- 3-D triangles ------------------------------------------------------------------------------

Vector3 closest_on_segment(const Vector3& a, const Vector3& b, const Vector3& p) {
  const Vector3 d = b - a;
  const double length_squared = d.squaredNorm();
  const double t = length_squared > 0 ? std::clamp((p - a).dot(d) / length_squared, 0.0, 1.0) : 0.0;
  return (1 - t) * a + t * b;
}

/// Closest point of triangle abc to p by Voronoi regions (Ericson, Real-Time Collision Detection,
/// s.5.1.5); degenerate triangles fall back to their edges.
Vector3 closest_on_triangle(const Vector3& p, const Vector3& a, const Vector3& b, const Vector3& c) {
  const Vector3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vector3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double sum = va + vb + vc;
  if (!(sum > 0)) {
    // Collinear corners: the triangle is its longest edge.
    Vector3 best = closest_on_segment(a, b, p);
    for (const Vector3& q : {closest_on_segment(b, c, p), closest_on_segment(c, a, p)})
      if ((p - q).squaredNorm() < (p - best).squaredNorm()) best = q;
    return best;
  }
  return a + ab * (vb / sum) + ac * (vc / sum);
}

}  // namespace

// ---- TriangleLocator2 ---------------------------------------------------------------------------

TriangleLocator2::TriangleLocator2(std::span<const Eigen::Vector2d> corner_uv)
    : triangles_(corner_uv.size() / 3) {
  assert(corner_uv.size() % 3 == 0);
  std::vector<BuildItem<2>> items(triangles_);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, triangles_, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t t = r.begin(); t != r.end(); ++t) {
          const Vector2 c = (corner_uv[3 * t] + corner_uv[3 * t + 1] + corner_uv[3 * t + 2]) / 3;
          items[t] = {{c.x(), c.y()}, static_cast<Index>(t)};
        }
      });
  nodes_ = build_hierarchy<2, Node>(items);
  order_.resize(triangles_);
  uv_.resize(3 * triangles_);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, triangles_, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t slot = r.begin(); slot != r.end(); ++slot) {
                        const Index t = items[slot].id;
                        order_[slot] = t;
                        for (int k = 0; k < 3; ++k) uv_[3 * slot + k] = corner_uv[3 * std::size_t(t) + k];
                      }
                    });
  fit_boxes<2, Node, Vector2>(nodes_, uv_);
}

TriangleLocator2::Hit TriangleLocator2::locate(const Eigen::Vector2d& p, double tolerance) const {
  assert(tolerance >= 0);
  Hit hit;
  find_containing(p, tolerance, {}, hit);
  if (overlay_) overlay_->find_containing(p, tolerance, overlay_ids_, hit);
  if (hit.triangle != kInvalid) return hit;
  double best = kInfinity;
  find_nearest(p, {}, hit, best);
  if (overlay_) overlay_->find_nearest(p, overlay_ids_, hit, best);
  hit.distance = std::sqrt(best);
  return hit;
}

void TriangleLocator2::find_containing(const Eigen::Vector2d& p, double tolerance, std::span<const Index> ids,
                                       Hit& hit) const {
  if (nodes_.empty()) return;
  // Every triangle containing p must be seen for the lowest-index rule, so no early exit.
  const double pad = box_pad(tolerance);
  for_each_leaf_containing(nodes_, p, pad, [&](const Node& node) {
    for (Index slot = node.index; slot < node.index + node.count; ++slot) {
      const Index local = order_[slot];
      const Index id = ids.empty() ? local : ids[local];
      if (id >= hit.triangle || (!replaced_.empty() && replaced_[local])) continue;
      const PlanarBarycentrics b = planar_barycentrics(&uv_[3 * std::size_t(slot)], p);
      if (!contains(b, tolerance)) continue;
      hit.triangle = id;
      hit.bary = clamped_barycentrics(b);
    }
  });
}

void TriangleLocator2::find_nearest(const Eigen::Vector2d& p, std::span<const Index> ids, Hit& hit,
                                    double& best) const {
  if (nodes_.empty()) return;
  // Outside every triangle: the nearest one, depth-first with the nearer child first, pruned by the
  // best squared distance so far (equal distances are still visited: ties go to the lower index).
  best = nearest_search<2>(nodes_, p, best, [&](const Node& node, double& best) {
    for (Index slot = node.index; slot < node.index + node.count; ++slot) {
      const Index local = order_[slot];
      if (!replaced_.empty() && replaced_[local]) continue;
      const Index id = ids.empty() ? local : ids[local];
      const Vector2* t = &uv_[3 * std::size_t(slot)];
      for (int k = 0; k < 3; ++k) {
        const int i = (k + 1) % 3, j = (k + 2) % 3;  // the edge opposite corner k
        const SegmentPoint q = closest_on_segment(t[i], t[j], p);
        if (q.distance_squared < best || (q.distance_squared == best && id < hit.triangle)) {
          best = q.distance_squared;
          hit.triangle = id;
          hit.bary = Eigen::Vector3d::Zero();
          hit.bary[i] = 1 - q.t;
          hit.bary[j] = q.t;
        }
      }
    }
  });
}

void TriangleLocator2::update(std::span<const Index> changed, std::span<const Eigen::Vector2d> changed_uv,
                              std::size_t triangles) {
  assert(changed_uv.size() == 3 * changed.size());
  assert(std::is_sorted(changed.begin(), changed.end()));
  const std::size_t own = order_.size();
  assert(triangles >= own && triangles - own <= changed.size());
  replaced_.assign(own, 0);
  for (Index t : changed)
    if (t < own) replaced_[t] = 1;
  overlay_ids_.assign(changed.begin(), changed.end());
  overlay_ = changed.empty() ? nullptr : std::make_shared<const TriangleLocator2>(changed_uv);
  triangles_ = triangles;
}

std::size_t TriangleLocator2::count_strictly_containing(const Eigen::Vector2d& p, double margin) const {
  return count_own(p, margin) + (overlay_ ? overlay_->count_own(p, margin) : 0);
}

std::size_t TriangleLocator2::count_own(const Eigen::Vector2d& p, double margin) const {
  if (nodes_.empty()) return 0;
  const double pad = box_pad(-margin);
  std::size_t count = 0;
  for_each_leaf_containing(nodes_, p, pad, [&](const Node& node) {
    for (Index slot = node.index; slot < node.index + node.count; ++slot) {
      if (!replaced_.empty() && replaced_[order_[slot]]) continue;
      const PlanarBarycentrics b = planar_barycentrics(&uv_[3 * std::size_t(slot)], p);
      const double bound = margin * b.area;
      if (b.area > 0 && b.o[0] > bound && b.o[1] > bound && b.o[2] > bound) ++count;
    }
  });
  return count;
}

// ---- TriangleTree3 ------------------------------------------------------------------------------

TriangleTree3::TriangleTree3(const Mesh& mesh, std::span<const Index> faces) {
  if (faces.empty()) {
    face_.resize(mesh.num_faces());
    for (Index f = 0; f < mesh.num_faces(); ++f) face_[f] = f;
  } else {
    face_.assign(faces.begin(), faces.end());
  }
  const std::size_t n = face_.size();
  const auto corner = [&](Index f, Index k) { return mesh.position(mesh.vertex(3 * f + k)); };
  std::vector<BuildItem<3>> items(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const Index f = face_[i];
                        assert(f < mesh.num_faces());
                        const Vector3 c = (corner(f, 0) + corner(f, 1) + corner(f, 2)) / 3;
                        items[i] = {{c.x(), c.y(), c.z()}, static_cast<Index>(i)};
                      }
                    });
  nodes_ = build_hierarchy<3, Node>(items);
  order_.resize(n);
  corners_.resize(3 * n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t slot = r.begin(); slot != r.end(); ++slot) {
                        const Index i = items[slot].id;
                        order_[slot] = i;
                        for (Index k = 0; k < 3; ++k) corners_[3 * slot + k] = corner(face_[i], k);
                      }
                    });
  fit_boxes<3, Node, Vector3>(nodes_, corners_);
}

TriangleTree3::Hit TriangleTree3::closest(const Eigen::Vector3d& p) const {
  Index no_hint = kInvalid;
  return closest(p, no_hint);
}

TriangleTree3::Hit TriangleTree3::closest(const Eigen::Vector3d& p, Index& hint) const {
  Hit hit;
  if (nodes_.empty()) {
    hit.distance = kInfinity;
    return hit;
  }
  double start = kInfinity;
  Index found = kInvalid;
  const auto visit = [&](Index slot, double& best) {
    const Vector3* t = &corners_[3 * std::size_t(slot)];
    const Vector3 q = closest_on_triangle(p, t[0], t[1], t[2]);
    const double d2 = (p - q).squaredNorm();
    if (d2 < best || (d2 == best && face_[order_[slot]] < hit.face)) {
      best = d2;
      hit.face = face_[order_[slot]];
      hit.point = q;
      found = slot;
    }
  };
  // The hint's triangle is a candidate like any other: it only lowers the bound the search starts
  // from, and the faces at the final distance are still all visited (ties to the lowest index).
  if (hint < order_.size()) visit(hint, start);
  // Depth-first, nearer child first, pruned by the best squared distance so far; equal distances
  // are still visited so that ties go to the lowest mesh face index whatever the tree's shape.
  const double best = nearest_search<3>(nodes_, p, start, [&](const Node& node, double& best) {
    for (Index slot = node.index; slot < node.index + node.count; ++slot) visit(slot, best);
  });
  hit.distance = std::sqrt(best);
  hint = found;
  return hit;
}

// ---- Distances between surfaces -----------------------------------------------------------------

double max_distance(std::span<const double> points, const TriangleTree3& tree) {
  assert(points.size() % 3 == 0);
  const std::size_t n = points.size() / 3;
  // max is exact and order-free, so the result does not depend on the thread count.
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, n, 1024), 0.0,
      [&](const tbb::blocked_range<std::size_t>& r, double largest) {
        // Sample lists run along the surface: each point's nearest triangle bounds the next search.
        Index hint = kInvalid;
        for (std::size_t i = r.begin(); i != r.end(); ++i)
          largest = std::max(
              largest, tree.closest({points[3 * i], points[3 * i + 1], points[3 * i + 2]}, hint).distance);
        return largest;
      },
      [](double a, double b) { return std::max(a, b); });
}

std::vector<double> surface_samples(const Mesh& mesh, std::span<const Index> faces) {
  std::vector<Index> all;
  if (faces.empty()) {
    all.resize(mesh.num_faces());
    for (Index f = 0; f < mesh.num_faces(); ++f) all[f] = f;
    faces = all;
  }
  const Index nv = mesh.num_vertices();
  std::vector<char> used(nv, 0);
  for (const Index f : faces)
    for (Index k = 0; k < 3; ++k) used[mesh.vertex(3 * f + k)] = 1;

  // Each undirected edge once, at its first listed face: corners bucketed by the edge's smaller
  // vertex (counting sort, stable in listing order); a bucket holds about a vertex's degree.
  const std::size_t nc = 3 * faces.size();
  const auto ends = [&](std::size_t c) {
    const Index f = faces[c / 3], k = static_cast<Index>(c % 3);
    const Index a = mesh.vertex(3 * f + k), b = mesh.vertex(3 * f + (k + 1) % 3);
    return std::pair{std::min(a, b), std::max(a, b)};
  };
  std::vector<std::size_t> offset(std::size_t(nv) + 1, 0);
  for (std::size_t c = 0; c < nc; ++c) ++offset[ends(c).first + 1];
  for (Index v = 0; v < nv; ++v) offset[v + 1] += offset[v];
  std::vector<std::size_t> bucket(nc), fill(offset.begin(), offset.end() - 1);
  for (std::size_t c = 0; c < nc; ++c) bucket[fill[ends(c).first]++] = c;
  std::vector<char> first_of_edge(nc, 0);
  for (Index v = 0; v < nv; ++v)
    for (std::size_t i = offset[v]; i < offset[v + 1]; ++i) {
      const Index other = ends(bucket[i]).second;
      bool seen = false;
      for (std::size_t j = offset[v]; j < i && !seen; ++j) seen = ends(bucket[j]).second == other;
      first_of_edge[bucket[i]] = !seen;
    }

  std::vector<double> samples;
  samples.reserve(3 * (std::size_t(std::count(used.begin(), used.end(), 1)) + 2 * nc));
  const auto push = [&](const Vector3& q) { samples.insert(samples.end(), {q.x(), q.y(), q.z()}); };
  for (Index v = 0; v < nv; ++v)
    if (used[v]) push(mesh.position(v));
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const Index f = faces[i];
    const Vector3 a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                  c = mesh.position(mesh.vertex(3 * f + 2));
    push((a + b + c) / 3);
    const Vector3* corner[3] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k)
      if (first_of_edge[3 * i + k]) push((*corner[k] + *corner[(k + 1) % 3]) / 2);
  }
  return samples;
}

}  // namespace genusmap
