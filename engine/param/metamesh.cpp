#include "metamesh.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "domain_view.h"
#include "errors.h"
#include "geometry.h"
#include "metamesh_cells.h"
#include "portable_math.h"
#include "predicates.h"

namespace genusmap {

namespace {

using detail::DomainView;
using detail::vertex_point;
using detail::view_of;

std::uint64_t edge_key(Index a, Index b) {
  return a < b ? (std::uint64_t{a} << 32 | b) : (std::uint64_t{b} << 32 | a);
}

class MetameshBuilder {
public:
  MetameshBuilder(const ParameterizedMesh& source, const ParameterizedMesh& target,
                  const MetameshOptions& options)
      : source_(source), target_(target), options_(options) {}

  Metamesh run() {
    start_from_source();
    locate_on_target(0);
    same_target_on_twins();
    insert_target_loops();
    if (const Index before = result_.mesh.num_vertices();
        (split_twin_chords(), result_.mesh.num_vertices() > before))
      locate_new(before);
    refine();
    points_on_source();
    return std::move(result_);
  }

private:
  /// The source's prepared mesh with its layout, domain points and seams (the twins of its cut
  /// loops' copies and of the landmark tunnels' twin sides), each vertex located on the source.
  void start_from_source() {
    Metamesh& m = result_;
    m.mesh = source_.mesh();
    m.source_vertices = m.mesh.num_vertices();
    m.partition = source_.partition;
    m.vertex_patch = source_.embedding.vertex_patch;
    m.vertex_uv = source_.embedding.vertex_uv;
    m.source_scaffold_face = source_.reduction.scaffold_face;
    m.target_scaffold_face.assign(m.mesh.num_faces(), 0);
    group_source_cells();
    m.source_twin.assign(m.mesh.num_vertices(), kInvalid);
    m.target_twin.assign(m.mesh.num_vertices(), kInvalid);
    for (const ScaffoldPatch& copy : source_.reduction.patches)
      if (copy.side == 1 && !copy.landmark)
        for (Index v : copy.boundary) {
          const Index original = source_.reduction.original_vertex[v];
          m.source_twin[v] = original;
          m.source_twin[original] = v;
        }
    // A landmark tunnel's loop is a seam of both inputs: its copies are twin sides, point for point.
    for (Index s = 0; s < m.partition.sides.size(); ++s)
      if (const Index t = m.partition.twin_of_side(s); t != kInvalid && t > s) {
        const auto &a = m.partition.sides[s].vertices, &b = m.partition.sides[t].vertices;
        for (std::size_t i = 0; i < a.size(); ++i) {
          m.source_twin[a[i]] = m.target_twin[a[i]] = b[i];
          m.source_twin[b[i]] = m.target_twin[b[i]] = a[i];
        }
      }
    m.on_source.resize(m.mesh.num_vertices());
    m.on_target.resize(m.mesh.num_vertices());
    m.target.resize(3 * std::size_t(m.mesh.num_vertices()));
    for (Index v = 0; v < m.source_vertices; ++v)
      m.on_source[v] = vertex_point(m.mesh, m.partition, v, m.vertex_patch[v]);
  }

  /// source_face_: per face of the source's prepared mesh, the lowest face of its input face. The
  /// prepared mesh refines the input's faces by edge and face splits (tunnel loops, silhouette
  /// paths, side alignment), so the faces of one input face are coplanar and meet across edges
  /// inside it; retriangulating an input face keeps t = 0 exactly the source (the splits' fans are
  /// where the prepared mesh's slivers are). Faces are joined across an edge when both are off the
  /// scaffold, in one patch, coplanar, and the edge is no piece of an input edge. A piece of an
  /// input edge continues straight through split vertices to an input vertex at both ends; an edge
  /// inside a face that happens to do so too stays (only its flips are lost).
  void group_source_cells() {
    const Mesh& sm = source_.mesh();
    const GenusReduction& reduction = source_.reduction;
    const Index nf = sm.num_faces();
    auto is_input = [&](Index v) {
      if (v < reduction.scaffold_vertex.size() && reduction.scaffold_vertex[v]) return false;
      const Index o = v < reduction.original_vertex.size() ? reduction.original_vertex[v] : kInvalid;
      return (o == kInvalid ? v : o) < source_.input_vertices;
    };
    // From `at`, away from `from`, along edges in one straight line: does it reach an input vertex?
    auto straight_to_input = [&](Index from, Index at) {
      for (int steps = 0; steps < 256; ++steps) {
        if (is_input(at)) return true;
        const Eigen::Vector3d d = (sm.position(at) - sm.position(from)).normalized();
        const Index start = sm.vertex_corner(at);
        Index k = start, next = kInvalid;
        do {
          const Index y = sm.vertex(Mesh::next(k));
          if ((sm.position(y) - sm.position(at)).normalized().dot(d) > 1 - 1e-10) next = y;
          k = sm.swing_next(k);
        } while (k != start && k != kInvalid && next == kInvalid);
        if (next == kInvalid) return false;
        from = at;
        at = next;
      }
      return true;
    };
    std::vector<Index> parent(nf);
    for (Index f = 0; f < nf; ++f) parent[f] = f;
    auto find = [&](Index f) {
      while (parent[f] != f) f = parent[f] = parent[parent[f]];
      return f;
    };
    std::vector<char> join(sm.num_corners(), 0);
    tbb::parallel_for(tbb::blocked_range<Index>(0, sm.num_corners(), 1024), [&](const auto& r) {
      for (Index c = r.begin(); c != r.end(); ++c) {
        const Index o = sm.opposite(c);
        if (o == kInvalid || o < c) continue;
        const Index f = Mesh::face(c), g = Mesh::face(o);
        if (reduction.scaffold_face[f] || reduction.scaffold_face[g] ||
            source_.partition.face_patch[f] != source_.partition.face_patch[g])
          continue;
        const Index a = sm.vertex(Mesh::next(c)), b = sm.vertex(Mesh::prev(c));
        const Eigen::Vector3d pa = sm.position(a),
                              n = (sm.position(b) - pa).cross(sm.position(sm.vertex(c)) - pa);
        const Eigen::Vector3d to_d = sm.position(sm.vertex(o)) - pa;
        if (!(std::abs(n.dot(to_d)) <= 1e-9 * n.norm() * to_d.norm())) continue;  // not coplanar
        join[c] = !(straight_to_input(b, a) && straight_to_input(a, b));          // not on an input edge
      }
    });
    for (Index c = 0; c < sm.num_corners(); ++c) {
      if (!join[c]) continue;
      const Index rf = find(Mesh::face(c)), rg = find(Mesh::face(sm.opposite(c)));
      if (rf != rg) parent[std::max(rf, rg)] = std::min(rf, rg);
    }
    source_face_.resize(nf);
    for (Index f = 0; f < nf; ++f) source_face_[f] = find(f);
    input_face_start_.assign(std::size_t(nf) + 1, 0);
    for (Index f = 0; f < nf; ++f) ++input_face_start_[source_face_[f] + 1];
    for (Index f = 0; f < nf; ++f) input_face_start_[f + 1] += input_face_start_[f];
    input_faces_.resize(nf);
    std::vector<Index> at(input_face_start_.begin(), input_face_start_.end() - 1);
    for (Index f = 0; f < nf; ++f) input_faces_[at[source_face_[f]]++] = f;
  }

  /// Every added vertex's point on the source: where it is at t = 0, in the input face of a face
  /// around it (the domain is piecewise linear over an input face of several prepared faces, so
  /// the point at its domain point can lie elsewhere in the face's plane).
  void points_on_source() {
    Metamesh& m = result_;
    tbb::parallel_for(
        tbb::blocked_range<Index>(m.source_vertices, m.mesh.num_vertices(), 512), [&](const auto& r) {
          for (Index v = r.begin(); v != r.end(); ++v)
            m.on_source[v] =
                point_in_input_face(source_face_[Mesh::face(m.mesh.vertex_corner(v))], m.mesh.position(v));
        });
  }

  /// The point of the source's prepared mesh at x, a point of the plane of input face `cell`
  /// inside it: the face of the group holding it (the least outside, against rounding).
  SurfacePoint point_in_input_face(Index cell, const Eigen::Vector3d& x) const {
    const Mesh& sm = source_.mesh();
    SurfacePoint best;
    double best_margin = -std::numeric_limits<double>::infinity();
    for (Index i = input_face_start_[cell]; i < input_face_start_[cell + 1]; ++i) {
      const Index f = input_faces_[i];
      const Eigen::Vector3d a = sm.position(sm.vertex(3 * f)), b = sm.position(sm.vertex(3 * f + 1)),
                            c = sm.position(sm.vertex(3 * f + 2));
      const Eigen::Vector3d n = (b - a).cross(c - a);
      const double area = n.squaredNorm();
      if (!(area > 0)) continue;
      std::array<double, 3> bary = {(c - b).cross(x - b).dot(n) / area, (a - c).cross(x - c).dot(n) / area,
                                    0};
      bary[2] = 1 - bary[0] - bary[1];
      const double margin = std::min({bary[0], bary[1], bary[2]});
      if (margin <= best_margin) continue;
      best_margin = margin;
      best.face = f;
      for (double& v : bary) v = std::max(v, 0.0);
      const double sum = bary[0] + bary[1] + bary[2];
      best.bary = {bary[0] / sum, bary[1] / sum, bary[2] / sum};
    }
    return best;
  }

  DomainView metamesh_view() const {
    return {result_.mesh, result_.partition, result_.vertex_patch, result_.vertex_uv, {}};
  }

  void locate_on_target(Index first) {
    Metamesh& m = result_;
    const DomainView meta = metamesh_view(), dst = view_of(target_);
    tbb::parallel_for(tbb::blocked_range<Index>(first, m.mesh.num_vertices(), 512), [&](const auto& r) {
      for (Index v = r.begin(); v != r.end(); ++v) {
        m.on_target[v] = dst.locate(meta.vertex_domain(v));
        const Eigen::Vector3d p = surface_position(target_.mesh(), m.on_target[v]);
        for (int k = 0; k < 3; ++k) m.target[3 * std::size_t(v) + k] = p[k];
      }
    });
  }

  /// Twins on a landmark tunnel's loop at bit-identical positions at t = 1 too (their target points
  /// are the same, located from two faces).
  void same_target_on_twins() {
    Metamesh& m = result_;
    for (Index v = 0; v < m.mesh.num_vertices(); ++v)
      if (const Index w = m.target_twin[v]; w != kInvalid && w > v && m.source_twin[v] == w)
        for (int k = 0; k < 3; ++k) m.target[3 * std::size_t(w) + k] = m.target[3 * std::size_t(v) + k];
  }

  // ---- Refinement: target points inserted cell by cell ---------------------------------------

  /// What one refinement pass did.
  struct PassResult {
    std::size_t folded = 0;  ///< faces left folded at t = 1 against the target's normals (cell test)
    bool changed = false;
  };

  /// Refinement passes (at most options_.max_passes, and kMaxPasses): the first refines every
  /// cell, a later one only the cells left beyond the tolerance or folded (and their neighbours
  /// along the edges it puts points on).
  void refine() {
    Metamesh& m = result_;
    tolerance_ = options_.tolerance * bounding_box_diagonal(target_.mesh());
    if (options_.max_passes <= 0) return;
    prepare_target_tables();
    dirty_cell_.assign(source_.mesh().num_faces(), 1);
    cell_error_.assign(source_.mesh().num_faces(), 0.0);
    // From the second pass on, the cells of faces folded at t = 1 are reworked and their edges
    // split where that unfolds them (plan_edge_points). Passes past the third were measured to
    // leave as many folds and more slivers (skull-5k -> elephant: 0.41% / 3.4% with three, 0.41% /
    // 4.0% going on while the folded faces got fewer, six passes).
    const int passes = std::min(options_.max_passes, kMaxPasses);
    for (int pass = 0; pass < passes; ++pass) {
      fold_pass_ = pass >= 1;
      const PassResult r = refine_pass();
      if (r.changed) ++m.refinement_passes;
      if (!r.changed || std::none_of(dirty_cell_.begin(), dirty_cell_.end(), [](char d) { return d; })) break;
    }
    const double worst = *std::max_element(cell_error_.begin(), cell_error_.end());
    m.max_error = worst / bounding_box_diagonal(target_.mesh());
    m.converged = worst <= tolerance_;
  }

  /// At most this many refinement passes, whatever the options say: the first does nearly all
  /// the work, the next ones only retry the cells it left beyond the tolerance or folded.
  static constexpr int kMaxPasses = 3;
  /// A target vertex closer than this to a metamesh vertex or to an edge that stays, relative to
  /// its own shortest edge (in the domain or at t = 1), is not inserted: it would only make a
  /// sliver, and the metamesh is that close to it already.
  static constexpr double kDropRadius = 0.2;
  /// Points chosen on one source edge keep this fraction of the local size from each other and
  /// from the ends: at t = 0 of the crossed target edge's length (in the domain, at most the
  /// edge's own), at t = 1 of that edge's length or of the span being split, the smaller (no
  /// needle along the edge).
  static constexpr double kMinSpacing = 0.05;
  /// A point put on an edge of a folded face only to split it keeps this fraction of the edge
  /// from its ends, at both ends of the morph (a needle would fold again).
  static constexpr double kFoldSpacing = 0.2;
  /// ... and makes no face with a smallest angle under this sine (2 degrees) at either end.
  static constexpr double kFoldSine = 0.0349;
  /// A cell of several faces none of which is below this angle (radians) at either end, nor
  /// folded, is left as it is unless points go into it.
  static constexpr double kPoorAngle = 0.05;
  /// Points of a source seam's two copies closer than this (of the edge) are one.
  static constexpr double kSeamSpacing = 1e-3;

  /// Per target vertex: whether the refinement may insert it (inside a patch, off the target's
  /// scaffold and cut loops; side and corner vertices are metamesh vertices already, from the
  /// side alignment). The target's vertex normals and each target face's index in its patch.
  void prepare_target_tables() {
    const Mesh& tm = target_.mesh();
    const Index n = tm.num_vertices();
    insertable_.assign(n, 1);
    inserted_target_.assign(n, 0);
    for (Index q = 0; q < n; ++q) {
      const Index p = target_.embedding.vertex_patch[q];
      if (target_.partition.vertex_side[q] != kInvalid || target_.partition.vertex_corner[q] != kInvalid ||
          p == kInvalid || target_.partition.is_tunnel_patch(p))
        insertable_[q] = 0;
      else if (target_.reduction.scaffold_vertex[q])
        insertable_[q] = 2;  // only into the target's scaffold, where a face is a sliver at t = 0
    }
    for (const ScaffoldPatch& patch : target_.reduction.patches)
      for (const Index v : patch.boundary) insertable_[v] = 0;
    target_normals_ = vertex_normals(tm);
    target_local_face_.assign(tm.num_faces(), kInvalid);
    target_spacing0_.assign(n, std::numeric_limits<double>::infinity());
    target_spacing1_.assign(n, std::numeric_limits<double>::infinity());
    for (Index p = 0; p < target_.partition.patches.size(); ++p) {
      const BasePatch& patch = target_.partition.patches[p];
      const auto& uv = target_.embedding.patches[p].corner_uv;
      for (Index i = 0; i < patch.faces.size(); ++i) {
        const Index f = patch.faces[i];
        target_local_face_[f] = i;
        for (int k = 0; k < 3; ++k) {
          const Index a = tm.vertex(3 * f + k), b = tm.vertex(3 * f + (k + 1) % 3);
          const double l0 = (uv[3 * i + k] - uv[3 * i + (k + 1) % 3]).norm();
          const double l1 = (tm.position(a) - tm.position(b)).norm();
          for (const Index v : {a, b}) {
            target_spacing0_[v] = std::min(target_spacing0_[v], l0);
            target_spacing1_[v] = std::min(target_spacing1_[v], l1);
          }
        }
      }
    }
  }

  Eigen::Vector3d target_normal(const SurfacePoint& p) const {
    const Mesh& tm = target_.mesh();
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k)
      n += p.bary[k] * Eigen::Vector3d(&target_normals_[3 * std::size_t(tm.vertex(3 * p.face + k))]);
    const double length = n.norm();
    return length > 0 ? Eigen::Vector3d(n / length) : n;
  }

  Eigen::Vector3d position_at_target(Index v) const {
    return {result_.target[3 * std::size_t(v)], result_.target[3 * std::size_t(v) + 1],
            result_.target[3 * std::size_t(v) + 2]};
  }

  /// An edge the refinement may put points on: a piece of a source edge (its two faces lie in two
  /// source faces) inside a patch, off the target's seams and scaffold. Side edges are the
  /// target's edges already (side alignment); target seam edges lie on target edges.
  bool splittable_edge(Index c) const {
    const Metamesh& m = result_;
    const Index o = m.mesh.opposite(c);
    if (o == kInvalid) return false;
    const Index f = Mesh::face(c), g = Mesh::face(o);
    return source_face_[f] != source_face_[g] && m.partition.face_patch[f] == m.partition.face_patch[g] &&
           !m.target_scaffold_face[f] && !m.target_scaffold_face[g];
  }

  /// The target vertices to insert this pass, by cell: (cell, target vertex), sorted. Each is
  /// located in the source's own domain triangulation: its face there lies in one input face.
  std::vector<std::pair<Index, Index>> locate_candidates() {
    const Mesh& tm = target_.mesh();
    if (candidate_cell_.empty()) {  // the same input faces every pass
      candidate_cell_.assign(tm.num_vertices(), kInvalid);
      tbb::parallel_for(tbb::blocked_range<Index>(0, tm.num_vertices(), 512), [&](const auto& r) {
        for (Index q = r.begin(); q != r.end(); ++q) {
          if (!insertable_[q]) continue;
          const Index p = target_.embedding.vertex_patch[q];
          const TriangleLocator2::Hit hit = source_.locators[p].locate(target_.embedding.vertex_uv[q]);
          if (hit.triangle != kInvalid)
            candidate_cell_[q] = source_face_[source_.partition.patches[p].faces[hit.triangle]];
        }
      });
    }
    std::vector<std::pair<Index, Index>> inside;
    for (Index q = 0; q < tm.num_vertices(); ++q)
      if (const Index c = candidate_cell_[q]; c != kInvalid && !inserted_target_[q] && dirty_cell_[c])
        inside.push_back({c, q});
    std::sort(inside.begin(), inside.end());
    return inside;
  }

  /// A point to put on a splittable edge: its parameter from the edge's lower vertex index to its
  /// higher, and where it lies on the target (a crossing with a target edge, or for the twin copy
  /// of a source seam a point located from the domain).
  struct EdgePoint {
    double s = 0;
    Eigen::Vector3d p1{0, 0, 0};
    SurfacePoint on_target;
    bool from_twin = false;
    /// The crossed target edge: its ends, the crossing's parameter along it, its length in the
    /// domain (length0; size0 in s units) and at t = 1 (size1).
    Index u = kInvalid, w = kInvalid;
    double lambda = 0, size0 = 0, size1 = 0, length0 = 0;
  };

  /// The crossings of the domain segment a -> b of patch p with the target's edges, in order,
  /// walked through the target's domain triangulation (orientation by Simulation of Simplicity, so
  /// the segment never passes exactly through a target vertex). Parameters s from a.
  void target_crossings(Index p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        std::vector<EdgePoint>& out, const SurfacePoint* a_on_target = nullptr) const {
    const Mesh& tm = target_.mesh();
    const BasePatch& patch = target_.partition.patches[p];
    const auto& corner_uv = target_.embedding.patches[p].corner_uv;
    if (!((b - a).norm() > 1e-12)) return;
    // Points of the metamesh often lie on target edges or vertices (crossing points, side
    // vertices): the walk starts strictly inside a face, at a when its face is known and holds it
    // strictly inside, else a little way along the segment.
    Index local = kInvalid;
    if (a_on_target && a_on_target->face != kInvalid &&
        target_.partition.face_patch[a_on_target->face] == p) {
      if (std::min({a_on_target->bary[0], a_on_target->bary[1], a_on_target->bary[2]}) > 1e-9)
        local = target_local_face_[a_on_target->face];
      else
        local = walk_to(p, target_local_face_[a_on_target->face], a + 1e-7 * (b - a));
    }
    for (const double eps : {1e-7, 1e-5, 1e-3}) {
      if (local != kInvalid) break;
      const TriangleLocator2::Hit hit = target_.locators[p].locate(a + eps * (b - a));
      if (hit.triangle == kInvalid) return;
      if (hit.distance == 0 && hit.bary.minCoeff() > 1e-9) local = hit.triangle;
      if (eps == 1e-3) local = hit.triangle;
    }
    const Index ia = tm.num_vertices(), ib = ia + 1;  // ids of a and b for the tie-breaking
    auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& w) {
      return u.x() * w.y() - u.y() * w.x();
    };
    double last = 0;
    for (std::size_t steps = 0; steps <= patch.faces.size(); ++steps) {
      const Index f = patch.faces[local];
      const Eigen::Vector2d* uv = &corner_uv[3 * std::size_t(local)];
      if (orient2d_exact(uv[0].data(), uv[1].data(), b.data()) >= 0 &&
          orient2d_exact(uv[1].data(), uv[2].data(), b.data()) >= 0 &&
          orient2d_exact(uv[2].data(), uv[0].data(), b.data()) >= 0)
        return;
      // The line a -> b leaves a counter-clockwise face through the edge whose first end is on
      // its right and second on its left (ties broken by Simulation of Simplicity).
      int exit = -1;
      for (int k = 0; k < 3 && exit < 0; ++k) {
        const int from = (k + 1) % 3, to = (k + 2) % 3;
        const int s_from = orient2d_sos(a.data(), ia, b.data(), ib, uv[from].data(), tm.vertex(3 * f + from));
        const int s_to = orient2d_sos(a.data(), ia, b.data(), ib, uv[to].data(), tm.vertex(3 * f + to));
        if (s_from < 0 && s_to > 0) exit = k;
      }
      if (exit < 0) return;
      const int from = (exit + 1) % 3, to = (exit + 2) % 3;
      const Eigen::Vector2d &u = uv[from], &w = uv[to];
      const double du = cross(b - a, u - a), dw = cross(b - a, w - a);
      const double lambda = du != dw ? std::clamp(du / (du - dw), 0.0, 1.0) : 0.5;
      const double ea = cross(w - u, a - u), eb = cross(w - u, b - u);
      // Rounding on an edge nearly along the segment: keep the parameters in walking order.
      const double s = std::clamp(ea != eb ? ea / (ea - eb) : last, last, 1.0);
      last = s;
      if (s > 0 && s < 1) {
        EdgePoint point;
        point.s = s;
        point.on_target.face = f;
        point.on_target.bary = {0, 0, 0};
        point.on_target.bary[from] = 1 - lambda;
        point.on_target.bary[to] = lambda;
        point.p1 = surface_position(tm, point.on_target);
        point.u = tm.vertex(3 * f + from);
        point.w = tm.vertex(3 * f + to);
        point.lambda = lambda;
        point.length0 = (w - u).norm();
        point.size0 = point.length0 / (b - a).norm();
        point.size1 = (tm.position(point.w) - tm.position(point.u)).norm();
        out.push_back(point);
      }
      const Index o = tm.opposite(3 * f + exit);
      if (o == kInvalid || target_.partition.face_patch[Mesh::face(o)] != p) return;
      local = target_local_face_[Mesh::face(o)];
    }
  }

  /// From face `local` of patch p (its index there) to the face holding x strictly inside, by
  /// crossing the edges x lies beyond (a few steps from a face near x); kInvalid when that does
  /// not end within a few steps or x lies on an edge.
  Index walk_to(Index p, Index local, const Eigen::Vector2d& x) const {
    const Mesh& tm = target_.mesh();
    const BasePatch& patch = target_.partition.patches[p];
    const auto& corner_uv = target_.embedding.patches[p].corner_uv;
    for (int steps = 0; steps < 16; ++steps) {
      const Index f = patch.faces[local];
      const Eigen::Vector2d* uv = &corner_uv[3 * std::size_t(local)];
      int beyond = -1, on = 0;
      for (int k = 0; k < 3 && beyond < 0; ++k) {
        const int o = orient2d_exact(uv[(k + 1) % 3].data(), uv[(k + 2) % 3].data(), x.data());
        if (o < 0) beyond = k;
        on += o == 0;
      }
      if (beyond < 0) return on == 0 ? local : kInvalid;
      const Index o = tm.opposite(3 * f + beyond);
      if (o == kInvalid || target_.partition.face_patch[Mesh::face(o)] != p) return kInvalid;
      local = target_local_face_[Mesh::face(o)];
    }
    return kInvalid;
  }

  /// The points of `line` (by increasing s) an edge from a1 to b1 (at t = 1) needs so that every
  /// point of the line lies within the tolerance of the chords between them (Douglas-Peucker),
  /// keeping chosen points kMinSpacing of the local size apart (at both ends); `residual` gets
  /// the largest distance left.
  /// `unfolded` (set when the edge bounds a face folded at t = 1): when the tolerance needs no
  /// point on it, it still gets the crossing that leaves the fewest of the faces it makes folded
  /// at t = 1 (`unfolded` gives that count, or a negative one for a point that would make a
  /// sliver), when that is fewer than the faces beside the edge now fold; the farther from the
  /// chord on ties. The folded face is split along the target's own edge there.
  std::vector<EdgePoint> choose_edge_points(const std::vector<EdgePoint>& line, const Eigen::Vector3d& a1,
                                            const Eigen::Vector3d& b1, double& residual,
                                            const std::function<int(const EdgePoint&)>& unfolded = {},
                                            int folded_now = 0) const {
    // Most edges follow the target within the tolerance as they are.
    if (std::all_of(line.begin(), line.end(), [&](const EdgePoint& x) {
          return detail::point_segment_distance(x.p1, a1, b1) <= tolerance_;
        })) {
      if (!unfolded) return {};
      const EdgePoint* pick = nullptr;
      int pick_folded = folded_now;
      double pick_error = -1;
      for (const EdgePoint& x : line) {
        const bool spaced =
            std::min(x.s, 1 - x.s) >= kFoldSpacing &&
            std::min((x.p1 - a1).norm(), (x.p1 - b1).norm()) >= kFoldSpacing * (b1 - a1).norm();
        if (!spaced) continue;
        const int folded = unfolded(x);
        const double e = detail::point_segment_distance(x.p1, a1, b1);
        if (folded >= 0 && (folded < pick_folded || (folded == pick_folded && pick && e > pick_error)))
          pick_folded = folded, pick_error = e, pick = &x;
      }
      if (!pick) return {};
      return {*pick};
    }
    const std::size_t n = line.size() + 2;
    auto at = [&](std::size_t i) -> const Eigen::Vector3d& {
      return i == 0 ? a1 : i + 1 == n ? b1 : line[i - 1].p1;
    };
    auto param = [&](std::size_t i) { return i == 0 ? 0.0 : i + 1 == n ? 1.0 : line[i - 1].s; };
    std::vector<char> chosen(n, 0);
    std::vector<std::pair<std::size_t, std::size_t>> stack = {{0, n - 1}};
    while (!stack.empty()) {
      const auto [i, j] = stack.back();
      stack.pop_back();
      double worst = 0, pick_error = 0;
      std::size_t pick = 0;
      for (std::size_t k = i + 1; k < j; ++k) {
        // Distance to the chord, not to the chord's point at the same parameter: the map may
        // slide along the surface, and the chord's Hausdorff distance to the line is this.
        const double e = detail::point_segment_distance(at(k), at(i), at(j));
        worst = std::max(worst, e);
        const EdgePoint& x = line[k - 1];
        const bool spaced =
            std::min(param(k) - param(i), param(j) - param(k)) >= kMinSpacing * std::min(x.size0, 1.0) &&
            std::min((at(k) - at(i)).norm(), (at(j) - at(k)).norm()) >=
                kMinSpacing * std::min(x.size1, (at(j) - at(i)).norm());
        if (spaced && e > pick_error) pick_error = e, pick = k;
      }
      if (worst <= tolerance_) continue;
      if (pick_error <= tolerance_) {
        residual = std::max(residual, worst);
        continue;
      }
      chosen[pick] = 1;
      stack.push_back({i, pick});
      stack.push_back({pick, j});
    }
    std::vector<EdgePoint> points;
    for (std::size_t k = 1; k + 1 < n; ++k)
      if (chosen[k]) points.push_back(line[k - 1]);
    return points;
  }

  /// Per splittable edge (canonical corner: the lower of its two), the points it gets, by s.
  struct EdgePlan {
    std::vector<Index> edges;                    ///< canonical corners, ascending
    std::vector<std::vector<EdgePoint>> points;  ///< per edge
    std::vector<std::size_t> twin;               ///< per edge: the other copy of a source seam, or none
    std::vector<double> residual;                ///< per edge: the largest distance its points leave
  };

  Index canonical(Index c) const { return std::min(c, result_.mesh.opposite(c)); }
  std::size_t edge_slot(const EdgePlan& plan, Index c) const {
    const auto it = std::lower_bound(plan.edges.begin(), plan.edges.end(), canonical(c));
    return it != plan.edges.end() && *it == canonical(c) ? std::size_t(it - plan.edges.begin())
                                                         : plan.edges.size();
  }

  EdgePlan plan_edge_points() {
    const Metamesh& m = result_;
    EdgePlan plan;
    for (Index c = 0; c < m.mesh.num_corners(); ++c)
      if (const Index o = m.mesh.opposite(c);
          o > c && o != kInvalid && splittable_edge(c) &&
          (dirty_cell_[source_face_[Mesh::face(c)]] || dirty_cell_[source_face_[Mesh::face(o)]]))
        plan.edges.push_back(c);
    // The two copies of a source seam edge get points together, or neither does.
    {
      std::vector<Index> twins, unsplittable;
      for (const Index c : plan.edges)
        if (const TwinEdge twin = twin_edge(c, 0); twin.corner != kInvalid)
          (splittable_edge(twin.corner) ? twins : unsplittable)
              .push_back(splittable_edge(twin.corner) ? canonical(twin.corner) : c);
      plan.edges.insert(plan.edges.end(), twins.begin(), twins.end());
      std::sort(plan.edges.begin(), plan.edges.end());
      plan.edges.erase(std::unique(plan.edges.begin(), plan.edges.end()), plan.edges.end());
      std::sort(unsplittable.begin(), unsplittable.end());
      std::erase_if(plan.edges,
                    [&](Index c) { return std::binary_search(unsplittable.begin(), unsplittable.end(), c); });
    }
    plan.points.resize(plan.edges.size());
    plan.twin.assign(plan.edges.size(), std::size_t(-1));
    plan.residual.assign(plan.edges.size(), 0.0);
    const DomainView meta = metamesh_view();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, plan.edges.size(), 256), [&](const auto& r) {
      std::vector<EdgePoint> line;
      for (std::size_t e = r.begin(); e != r.end(); ++e) {
        const Index c = plan.edges[e];
        const Index a = std::min(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c)));
        const Index b = std::max(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c)));
        const Index p = m.partition.face_patch[Mesh::face(c)];
        line.clear();
        target_crossings(p, meta.uv(a, p), meta.uv(b, p), line, &m.on_target[a]);
        const Index o = m.mesh.opposite(c);
        // A folded face's edge is split where the four faces it makes are no slivers at either end
        // and fewer of them fold.
        const auto unfolded = [&](const EdgePoint& x) {
          const Eigen::Vector3d p0 = (1 - x.s) * m.mesh.position(a) + x.s * m.mesh.position(b);
          const Eigen::Vector3d n1 = target_normal(x.on_target);
          int folded = 0;
          for (const Index apex : {m.mesh.vertex(c), m.mesh.vertex(o)})
            for (const Index end : {a, b}) {
              const Eigen::Vector3d q1 = position_at_target(apex), e1 = position_at_target(end);
              if (detail::sin_min_angle(m.mesh.position(apex), m.mesh.position(end), p0) < kFoldSine ||
                  detail::sin_min_angle(q1, e1, x.p1) < kFoldSine)
                return -1;
              // Orientation as the face (apex, end, x) or (apex, x, end) has it in the metamesh:
              // (end, x) runs along the edge as the apex's face has it.
              const bool forward = (apex == m.mesh.vertex(c)) == (end == m.mesh.vertex(Mesh::next(c)));
              const Eigen::Vector3d n = forward ? (e1 - q1).cross(x.p1 - q1) : (x.p1 - q1).cross(e1 - q1);
              folded += !(n.dot(vertex_normal_[apex] + vertex_normal_[end] + n1) > 0);
            }
          return folded;
        };
        const int folded_now = face_folded_[Mesh::face(c)] + face_folded_[Mesh::face(o)];
        if (!line.empty())
          plan.points[e] = choose_edge_points(
              line, position_at_target(a), position_at_target(b), plan.residual[e],
              fold_pass_ && folded_now > 0 ? unfolded : std::function<int(const EdgePoint&)>{},
              2 * folded_now);
      }
    });
    // A source seam's two copies get the same points (both chosen lists, merged by parameter).
    for (std::size_t e = 0; e < plan.edges.size(); ++e) {
      const TwinEdge twin = twin_edge(plan.edges[e], 0);
      if (twin.corner == kInvalid) continue;
      const std::size_t t = edge_slot(plan, twin.corner);
      if (t >= plan.edges.size() || t <= e) continue;
      const Index c = plan.edges[e], ct = plan.edges[t];
      const Index a = std::min(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c)));
      const Index at = std::min(m.mesh.vertex(Mesh::next(ct)), m.mesh.vertex(Mesh::prev(ct)));
      const bool same = m.source_twin[a] == at;
      struct Entry {
        double s;       // on edge e
        bool own;       // from e's list (else from t's)
        std::size_t i;  // index in that list
      };
      std::vector<Entry> all;
      for (std::size_t i = 0; i < plan.points[e].size(); ++i) all.push_back({plan.points[e][i].s, true, i});
      for (std::size_t i = 0; i < plan.points[t].size(); ++i) {
        const double st = plan.points[t][i].s;
        all.push_back({same ? st : 1 - st, false, i});
      }
      std::stable_sort(all.begin(), all.end(), [](const Entry& x, const Entry& y) { return x.s < y.s; });
      std::vector<EdgePoint> here, there;
      double last = 0;
      for (const Entry& entry : all) {
        if (entry.s - last < kSeamSpacing || entry.s > 1 - kSeamSpacing) continue;
        last = entry.s;
        EdgePoint on_e, on_t;
        if (entry.own) {
          on_e = plan.points[e][entry.i];
          on_t.s = same ? entry.s : 1 - entry.s;
          on_t.from_twin = true;
        } else {
          on_t = plan.points[t][entry.i];
          on_e.s = entry.s;
          on_e.from_twin = true;
        }
        here.push_back(on_e);
        there.push_back(on_t);
      }
      // Point i of e is the twin of point i of t when both run the same way, else of n - 1 - i.
      if (!same) std::reverse(there.begin(), there.end());
      plan.points[e] = std::move(here);
      plan.points[t] = std::move(there);
      plan.twin[e] = t;
      plan.twin[t] = e;
    }
    return plan;
  }

  /// A vertex the pass adds: on an edge (from the plan) or an inserted target vertex.
  struct NewVertex {
    Index patch = kInvalid;
    Eigen::Vector2d uv{0, 0};
    Eigen::Vector3d p0{0, 0, 0}, p1{0, 0, 0}, n1{0, 0, 0};
    SurfacePoint on_target;
    Index target_vertex = kInvalid;
    Index twin = kInvalid;  ///< source twin (a point of a source seam's other copy)
    bool locate = false;    ///< on_target and p1 from the domain point
  };

  /// The work of one cell (an input face of the source): its faces, vertices, and what
  /// triangulate_cell made of them.
  struct CellWork {
    Index cell = kInvalid;
    std::span<const Index> faces;   ///< metamesh faces, ascending
    std::vector<Index> vertices;    ///< global ids of the cell's points that exist or are edge points
    std::vector<Index> candidates;  ///< target vertices, in point order after `vertices`
    detail::CellOutput out;
  };

  /// Whether face f (off the target's scaffold) folds at t = 1 against the target's normals at
  /// its corners (`normals`: per vertex).
  bool folded_at_target(Index f, const std::vector<Eigen::Vector3d>& normals) const {
    const Metamesh& m = result_;
    if (m.target_scaffold_face[f]) return false;
    const Index a = m.mesh.vertex(3 * f), b = m.mesh.vertex(3 * f + 1), c = m.mesh.vertex(3 * f + 2);
    const Eigen::Vector3d a1 = position_at_target(a), b1 = position_at_target(b), c1 = position_at_target(c);
    return !((b1 - a1).cross(c1 - a1).dot(normals[a] + normals[b] + normals[c]) > 0);
  }

  PassResult refine_pass() {
    Metamesh& m = result_;
    PassResult result;
    vertex_normal_.resize(m.mesh.num_vertices());
    tbb::parallel_for(tbb::blocked_range<Index>(0, m.mesh.num_vertices(), 1024), [&](const auto& r) {
      for (Index v = r.begin(); v != r.end(); ++v) vertex_normal_[v] = target_normal(m.on_target[v]);
    });
    face_folded_.assign(m.mesh.num_faces(), 0);
    tbb::parallel_for(tbb::blocked_range<Index>(0, m.mesh.num_faces(), 1024), [&](const auto& r) {
      for (Index f = r.begin(); f != r.end(); ++f) face_folded_[f] = folded_at_target(f, vertex_normal_);
    });
    // A cell with a folded face is reworked even when no pass has touched it (one face, no
    // candidates beyond the tolerance): its edges get points to split it by.
    if (fold_pass_)
      for (Index f = 0; f < m.mesh.num_faces(); ++f)
        if (face_folded_[f]) dirty_cell_[source_face_[f]] = 1;
    const std::vector<std::pair<Index, Index>> inside = locate_candidates();
    const EdgePlan plan = plan_edge_points();
    const Index first_new = m.mesh.num_vertices();
    std::vector<NewVertex> fresh;
    std::vector<std::vector<Index>> edge_vertices(plan.edges.size());
    make_edge_vertices(plan, first_new, fresh, edge_vertices);

    // Cells: the metamesh faces of each input face (counting sort by input face).
    const Index nf = m.mesh.num_faces();
    const Index ns = source_.mesh().num_faces();
    std::vector<Index> start(std::size_t(ns) + 1, 0), order(nf);
    for (Index f = 0; f < nf; ++f) ++start[source_face_[f] + 1];
    for (Index s = 0; s < ns; ++s) start[s + 1] += start[s];
    {
      std::vector<Index> at(start.begin(), start.end() - 1);
      for (Index f = 0; f < nf; ++f) order[at[source_face_[f]]++] = f;
    }
    // A cell is worked on when it is dirty and has something to do (faces to flip, candidates),
    // or when an edge of it gets points.
    std::vector<char> busy(ns, 0);
    // A cell of several faces is worth flipping when one of them is poor: below kPoorAngle at
    // either end, or folded at t = 1.
    std::vector<char> poor(nf, 0);
    tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 1024), [&](const auto& r) {
      for (Index f = r.begin(); f != r.end(); ++f) {
        const Index s = source_face_[f];
        if (!dirty_cell_[s]) continue;
        std::array<Index, 3> v;
        for (int k = 0; k < 3; ++k) v[k] = m.mesh.vertex(3 * f + k);
        const Eigen::Vector3d a1 = position_at_target(v[0]), b1 = position_at_target(v[1]),
                              c1 = position_at_target(v[2]);
        const bool folded = !((b1 - a1).cross(c1 - a1).dot(vertex_normal_[v[0]] + vertex_normal_[v[1]] +
                                                           vertex_normal_[v[2]]) > 0);
        const double poor_sine = portable::sin(kPoorAngle);
        poor[f] = detail::sin_min_angle(m.mesh.position(v[0]), m.mesh.position(v[1]), m.mesh.position(v[2])) <
                      poor_sine ||
                  (!m.target_scaffold_face[f] && (folded || detail::sin_min_angle(a1, b1, c1) < poor_sine));
      }
    });
    for (Index f = 0; f < nf; ++f)
      if (poor[f] && start[source_face_[f] + 1] - start[source_face_[f]] > 1) busy[source_face_[f]] = 1;
    // A cell a pass left beyond the tolerance is worked on again when it has inner edges.
    for (Index s = 0; s < ns; ++s)
      if (dirty_cell_[s] && cell_error_[s] > tolerance_ && start[s + 1] - start[s] > 1) busy[s] = 1;
    // A target vertex within the tolerance of a face that is not poor changes nothing there.
    const DomainView meta = metamesh_view();
    std::vector<char> needed(inside.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, inside.size(), 256), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const auto [cell, q] = inside[i];
        const auto faces = std::span<const Index>(order).subspan(start[cell], start[cell + 1] - start[cell]);
        const Index f = faces[face_holding(faces, target_.embedding.vertex_uv[q],
                                           m.partition.face_patch[faces[0]], meta)];
        const double e = detail::point_triangle_distance(
            target_.mesh().position(q), position_at_target(m.mesh.vertex(3 * f)),
            position_at_target(m.mesh.vertex(3 * f + 1)), position_at_target(m.mesh.vertex(3 * f + 2)));
        needed[i] = e > tolerance_ || poor[f];
      }
    });
    for (std::size_t i = 0; i < inside.size(); ++i)
      if (needed[i]) busy[inside[i].first] = 1;
    for (std::size_t e = 0; e < plan.edges.size(); ++e)
      if (!plan.points[e].empty()) {
        const Index c = plan.edges[e];
        busy[source_face_[Mesh::face(c)]] = 1;
        busy[source_face_[Mesh::face(m.mesh.opposite(c))]] = 1;
      }
    std::vector<CellWork> work(std::size_t(std::count(busy.begin(), busy.end(), 1)));
    for (Index s = 0, i = 0; s < ns; ++s)
      if (busy[s]) {
        work[i].cell = s;
        work[i++].faces = std::span<const Index>(order).subspan(start[s], start[s + 1] - start[s]);
      }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, work.size(), 16), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i)
        triangulate(work[i], plan, edge_vertices, fresh, first_new, inside);
    });

    // Each cell's error is what this pass left in it (or, not worked on, what an earlier pass did)
    // and along its edges; the next pass takes the cells beyond the tolerance or folded.
    std::vector<char> dirty(ns, 0);
    for (const CellWork& w : work) {
      result.folded += w.out.folded;
      result.changed = result.changed || w.out.changed;
      cell_error_[w.cell] = w.out.max_error;
      if (w.out.folded > 0) dirty[w.cell] = 1;
    }
    for (std::size_t e = 0; e < plan.edges.size(); ++e) {
      const Index c = plan.edges[e];
      for (const Index s : {source_face_[Mesh::face(c)], source_face_[Mesh::face(m.mesh.opposite(c))]})
        cell_error_[s] = std::max(cell_error_[s], plan.residual[e]);
    }
    for (Index s = 0; s < ns; ++s)
      if (cell_error_[s] > tolerance_) dirty[s] = 1;
    dirty_cell_ = std::move(dirty);
    result.changed = result.changed || !fresh.empty();
    if (!result.changed) return result;
    assemble(work, fresh, first_new);
    if (const Index before = m.mesh.num_vertices(); (split_twin_chords(), m.mesh.num_vertices() > before))
      locate_new(before);
    return result;
  }

  /// The plan's points as new vertices (ids from first_new, edge by edge), twins with the same
  /// t = 0 position bit for bit; points of a seam's other copy located on the target.
  void make_edge_vertices(const EdgePlan& plan, Index first_new, std::vector<NewVertex>& fresh,
                          std::vector<std::vector<Index>>& edge_vertices) const {
    const Metamesh& m = result_;
    const DomainView meta = metamesh_view();
    for (std::size_t e = 0; e < plan.edges.size(); ++e) {
      const auto& points = plan.points[e];
      if (points.empty()) continue;
      const Index c = plan.edges[e];
      const Index a = std::min(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c)));
      const Index b = std::max(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c)));
      const Index p = m.partition.face_patch[Mesh::face(c)];
      const std::size_t t = plan.twin[e];
      const bool twin_made = t < e;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const EdgePoint& point = points[i];
        NewVertex v;
        v.patch = p;
        v.uv = (1 - point.s) * meta.uv(a, p) + point.s * meta.uv(b, p);
        v.p0 = (1 - point.s) * m.mesh.position(a) + point.s * m.mesh.position(b);
        v.p1 = point.p1;
        v.on_target = point.on_target;
        v.locate = point.from_twin;
        const Index id = first_new + Index(fresh.size());
        if (twin_made) {
          const Index c_t = plan.edges[t];
          const Index a_t = std::min(m.mesh.vertex(Mesh::next(c_t)), m.mesh.vertex(Mesh::prev(c_t)));
          const bool same = m.source_twin[a] == a_t;
          const Index w = edge_vertices[t][same ? i : points.size() - 1 - i];
          v.p0 = fresh[w - first_new].p0;  // the same point at t = 0, bit for bit
          v.twin = w;
          fresh[w - first_new].twin = id;
        }
        edge_vertices[e].push_back(id);
        fresh.push_back(v);
      }
    }
    const DomainView dst = view_of(target_);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, fresh.size(), 256), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        NewVertex& v = fresh[i];
        if (v.locate) {
          DomainPoint d;
          d.patch = v.patch;
          d.uv = v.uv;
          v.on_target = dst.locate(d);
          v.p1 = surface_position(target_.mesh(), v.on_target);
        }
        v.n1 = target_normal(v.on_target);
      }
    });
  }

  /// Where the domain segment a-b of patch p crosses the target's edges farthest from its chord
  /// at t = 1 (the cells' check of their inner edges).
  detail::CellCrossing worst_crossing(Index p, const detail::CellPoint& a, const detail::CellPoint& b) const {
    std::vector<EdgePoint> line;
    target_crossings(p, a.uv, b.uv, line, &a.on_target);
    detail::CellCrossing worst;
    for (const EdgePoint& x : line) {
      const double e = detail::point_segment_distance(x.p1, a.p1, b.p1);
      if (e <= worst.error) continue;
      worst.error = e;
      worst.s = x.s;
      worst.u = x.u;
      worst.w = x.w;
      worst.lambda = x.lambda;
      const Mesh& tm = target_.mesh();
      const Index f = x.on_target.face;
      for (int k = 0; k < 3; ++k)
        if (x.on_target.bary[k] == 0) {
          worst.z0 = tm.vertex(3 * f + k);
          if (const Index o = tm.opposite(3 * f + k); o != kInvalid) worst.z1 = tm.vertex(o);
        }
      worst.on_target = x.on_target;
      worst.p1 = x.p1;
      worst.n1 = target_normal(x.on_target);
    }
    return worst;
  }

  /// The face of `faces` (of one patch) holding domain point x, or the one it is least outside of
  /// (against rounding): its index in `faces`.
  static Index face_holding(std::span<const Index> faces, const Eigen::Vector2d& x, Index patch,
                            const DomainView& meta) {
    Index holder = 0;
    double margin = -std::numeric_limits<double>::infinity();
    for (Index i = 0; i < faces.size() && margin < 0; ++i) {
      double inside_by = std::numeric_limits<double>::infinity();
      for (Index c = 3 * faces[i]; c < 3 * faces[i] + 3; ++c) {
        const Eigen::Vector2d u = meta.uv(meta.mesh.vertex(Mesh::next(c)), patch);
        const Eigen::Vector2d v = meta.uv(meta.mesh.vertex(Mesh::prev(c)), patch);
        inside_by = std::min(inside_by, orient2d_exact(u.data(), v.data(), x.data()) >= 0
                                            ? 0.0
                                            : -detail::point_segment_distance(x, u, v));
      }
      if (inside_by > margin) margin = inside_by, holder = i;
    }
    return holder;
  }

  /// One cell's input from the metamesh and the plan, triangulated.
  void triangulate(CellWork& w, const EdgePlan& plan, const std::vector<std::vector<Index>>& edge_vertices,
                   const std::vector<NewVertex>& fresh, Index first_new,
                   const std::vector<std::pair<Index, Index>>& inside) const {
    const Metamesh& m = result_;
    const Mesh& tm = target_.mesh();
    const DomainView meta = metamesh_view();
    const Index patch = m.partition.face_patch[w.faces[0]];
    for (const Index f : w.faces)
      for (int k = 0; k < 3; ++k) w.vertices.push_back(m.mesh.vertex(3 * f + k));
    std::sort(w.vertices.begin(), w.vertices.end());
    w.vertices.erase(std::unique(w.vertices.begin(), w.vertices.end()), w.vertices.end());
    auto local = [&](Index v) {
      return Index(std::lower_bound(w.vertices.begin(), w.vertices.end(), v) - w.vertices.begin());
    };
    detail::CellInput in;
    {
      const Index f = w.faces[0];
      const Eigen::Vector3d a = m.mesh.position(m.mesh.vertex(3 * f)),
                            b = m.mesh.position(m.mesh.vertex(3 * f + 1)),
                            c = m.mesh.position(m.mesh.vertex(3 * f + 2));
      in.normal0 = (b - a).cross(c - a).normalized();
    }
    for (const Index v : w.vertices)
      in.points.push_back({meta.uv(v, patch), m.mesh.position(v), position_at_target(v), vertex_normal_[v],
                           m.on_target[v], m.source_twin[v] != kInvalid || m.target_twin[v] != kInvalid});
    in.existing = w.vertices.size();
    for (const Index f : w.faces) {
      in.triangles.push_back(
          {local(m.mesh.vertex(3 * f)), local(m.mesh.vertex(3 * f + 1)), local(m.mesh.vertex(3 * f + 2))});
      in.scaffold.push_back(m.target_scaffold_face[f]);
      std::array<char, 3> fixed{};
      for (int k = 0; k < 3; ++k) {
        const Index o = m.mesh.opposite(3 * f + k);
        fixed[k] = o == kInvalid || m.target_scaffold_face[Mesh::face(o)] != m.target_scaffold_face[f];
      }
      in.fixed.push_back(fixed);
    }
    std::vector<Index> boundary_ids;
    for (const Index f : w.faces)
      for (Index c = 3 * f; c < 3 * f + 3; ++c) {
        const Index o = m.mesh.opposite(c);
        if (o == kInvalid || source_face_[Mesh::face(o)] == w.cell) continue;
        const std::size_t e = edge_slot(plan, c);
        if (e >= plan.edges.size() || edge_vertices[e].empty()) continue;
        const Index from = m.mesh.vertex(Mesh::next(c)), to = m.mesh.vertex(Mesh::prev(c));
        const bool forward = from < to;
        const auto& ids = edge_vertices[e];
        for (std::size_t i = 0; i < ids.size(); ++i) {
          const std::size_t j = forward ? i : ids.size() - 1 - i;
          const NewVertex& v = fresh[ids[j] - first_new];
          in.points.push_back({v.uv, v.p0, v.p1, v.n1, v.on_target, v.twin != kInvalid});
          in.boundary.push_back({local(from), local(to)});
          boundary_ids.push_back(ids[j]);
        }
      }
    in.boundary_points = boundary_ids.size();
    w.vertices.insert(w.vertices.end(), boundary_ids.begin(), boundary_ids.end());
    for (auto it = std::lower_bound(inside.begin(), inside.end(), std::pair{w.cell, Index{0}});
         it != inside.end() && it->first == w.cell; ++it) {
      const Index q = it->second;
      const Eigen::Vector2d& uv = target_.embedding.vertex_uv[q];
      // The cell's face holding it; its t = 0 point is found when it is inserted.
      const Index holder = face_holding(w.faces, uv, patch, meta);
      in.points.push_back({uv, Eigen::Vector3d::Zero(), tm.position(q),
                           Eigen::Vector3d(&target_normals_[3 * std::size_t(q)]),
                           vertex_point(tm, target_.partition, q, target_.embedding.vertex_patch[q])});
      in.candidate_target.push_back(q);
      in.candidate_scaffold.push_back(insertable_[q] == 2);
      in.candidate_spacing0.push_back(target_spacing0_[q]);
      in.candidate_spacing1.push_back(target_spacing1_[q]);
      in.candidate_triangle.push_back(holder);
      w.candidates.push_back(q);
    }
    detail::CellOptions options;
    options.tolerance = tolerance_;
    options.drop_radius = kDropRadius;
    options.insert_crossings = true;
    options.worst_crossing = [&](const detail::CellPoint& a, const detail::CellPoint& b) {
      return worst_crossing(patch, a, b);
    };
    w.out = detail::triangulate_cell(in, options);
  }

  /// The metamesh with every cell's new triangulation: a cell's first faces take its old face
  /// indices, the others are appended; new vertices after the old ones (edge points, then the
  /// inserted target vertices cell by cell). The mesh is rebuilt with its corner table.
  void assemble(const std::vector<CellWork>& work, std::vector<NewVertex>& fresh, Index first_new) {
    Metamesh& m = result_;
    const Mesh& tm = target_.mesh();
    std::vector<Index> triangles(m.mesh.triangles().begin(), m.mesh.triangles().end());
    std::vector<Index> face_cell;  // per appended face
    std::vector<char> face_scaffold;
    for (const CellWork& w : work) {
      if (!w.out.changed) continue;
      const std::size_t points = w.vertices.size();
      std::vector<Index> global(points + w.candidates.size(), kInvalid);
      std::copy(w.vertices.begin(), w.vertices.end(), global.begin());
      for (std::size_t n = 0; n < w.out.inserted.size(); ++n) {
        const Index i = w.out.inserted[n];
        const Index q = w.candidates[i - points];
        NewVertex v;
        v.patch = target_.embedding.vertex_patch[q];
        v.uv = target_.embedding.vertex_uv[q];
        v.p0 = w.out.inserted_p0[n];  // in the plane of the input face
        v.p1 = tm.position(q);
        v.on_target = vertex_point(tm, target_.partition, q, v.patch);
        v.target_vertex = q;
        global[i] = first_new + Index(fresh.size());
        fresh.push_back(v);
      }
      global.resize(global.size() + w.out.crossing_points.size(), kInvalid);
      for (std::size_t i = 0; i < w.out.crossing_points.size(); ++i) {
        const detail::CellPoint& x = w.out.crossing_points[i];
        NewVertex v;
        v.patch = m.partition.face_patch[w.faces[0]];
        v.uv = x.uv;
        v.p0 = x.p0;
        v.p1 = x.p1;
        v.on_target = w.out.crossing_targets[i];
        global[points + w.candidates.size() + i] = first_new + Index(fresh.size());
        fresh.push_back(v);
      }
      for (std::size_t t = 0; t < w.out.triangles.size(); ++t) {
        const auto& tri = w.out.triangles[t];
        Index f;
        if (t < w.faces.size()) {
          f = w.faces[t];
        } else {
          f = Index(triangles.size() / 3);
          triangles.insert(triangles.end(), {0, 0, 0});
          face_cell.push_back(w.cell);
          face_scaffold.push_back(m.source_scaffold_face[w.faces[0]]);
        }
        for (int k = 0; k < 3; ++k) triangles[3 * std::size_t(f) + k] = global[tri[k]];
        if (f >= m.target_scaffold_face.size()) m.target_scaffold_face.resize(std::size_t(f) + 1);
        m.target_scaffold_face[f] = w.out.scaffold[t];
        if (f >= m.partition.face_patch.size()) m.partition.face_patch.resize(std::size_t(f) + 1);
        m.partition.face_patch[f] = m.partition.face_patch[w.faces[0]];
      }
    }
    m.source_scaffold_face.insert(m.source_scaffold_face.end(), face_scaffold.begin(), face_scaffold.end());
    source_face_.insert(source_face_.end(), face_cell.begin(), face_cell.end());
    std::vector<double> positions(3 * (std::size_t(first_new) + fresh.size()));
    for (Index v = 0; v < first_new; ++v)
      for (int k = 0; k < 3; ++k) positions[3 * std::size_t(v) + k] = m.mesh.position(v)[k];
    for (std::size_t i = 0; i < fresh.size(); ++i)
      for (int k = 0; k < 3; ++k) positions[3 * (first_new + i) + k] = fresh[i].p0[k];
    m.mesh = Mesh(positions, triangles);
    m.mesh.build_corner_table();
    for (auto& patch : m.partition.patches) patch.faces.clear();
    for (Index f = 0; f < m.mesh.num_faces(); ++f)
      m.partition.patches[m.partition.face_patch[f]].faces.push_back(f);
    const std::size_t nv = m.mesh.num_vertices();
    m.partition.vertex_corner.resize(nv, kInvalid);
    m.partition.vertex_side.resize(nv, kInvalid);
    m.partition.vertex_param.resize(nv, 0.0);
    m.source_twin.resize(nv, kInvalid);
    m.target_twin.resize(nv, kInvalid);
    m.on_target.resize(nv);
    m.on_source.resize(nv);
    m.target.resize(3 * nv);
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      const Index v = first_new + Index(i);
      const NewVertex& x = fresh[i];
      m.vertex_patch.push_back(x.patch);
      m.vertex_uv.push_back(x.uv);
      m.source_twin[v] = x.twin;
      m.on_target[v] = x.on_target;
      for (int k = 0; k < 3; ++k) m.target[3 * std::size_t(v) + k] = x.p1[k];
      if (x.target_vertex != kInvalid) inserted_target_[x.target_vertex] = 1;
    }
  }

  // ---- Seam-aware editing -----------------------------------------------------------------

  /// The half-edge of the other copy of seam edge c (kInvalid when c is no seam), and whether it
  /// runs the same way (vertex(next(c)) -> vertex(prev(c)) maps to its next -> prev).
  struct TwinEdge {
    Index corner = kInvalid;
    bool same_direction = true;
    bool target = false;  ///< a target seam (else a source seam)
  };
  TwinEdge twin_edge(Index c, int only = -1) const {
    const Metamesh& m = result_;
    const Index o = m.mesh.opposite(c);
    const Index f = Mesh::face(c), g = Mesh::face(o);
    const Index a = m.mesh.vertex(Mesh::next(c)), b = m.mesh.vertex(Mesh::prev(c));
    for (const bool target : {false, true}) {
      if (only >= 0 && target != bool(only)) continue;
      const auto& flag = target ? m.target_scaffold_face : m.source_scaffold_face;
      const auto& twin = target ? m.target_twin : m.source_twin;
      if (flag[f] == flag[g] || twin[a] == kInvalid || twin[b] == kInvalid) continue;
      Index t = m.mesh.find_half_edge(twin[a], twin[b]);
      if (t == kInvalid) t = m.mesh.find_half_edge(twin[b], twin[a]);
      if (t == kInvalid) continue;
      return {t, m.mesh.vertex(Mesh::next(t)) == twin[a], target};
    }
    return {};
  }

  /// Splits the edge opposite corner c at t (from vertex(next(c))) and keeps every table; a seam
  /// edge's other copy is split at the same point (mirror), so both copies keep the same points.
  /// Locations on the inputs of the new vertices are left to locate_new().
  Index split_edge_at(Index c, double t, bool mirror = true) {
    Metamesh& m = result_;
    const TwinEdge twin = mirror ? twin_edge(c) : TwinEdge{};
    const Index a = m.mesh.vertex(Mesh::next(c)), b = m.mesh.vertex(Mesh::prev(c));
    const Index v = split_one(c, t);
    if (twin.corner == kInvalid) return v;
    if (twin.target) seam_midpoints_.push_back({v, a, b, t});
    // On a landmark tunnel's loop the edge is a seam of both inputs with the same twin.
    const TwinEdge also = twin.target ? TwinEdge{} : twin_edge(c, 1);
    const bool both = also.corner == twin.corner;
    const Index w = split_one(twin.corner, twin.same_direction ? t : 1 - t);
    auto& twins = twin.target ? m.target_twin : m.source_twin;
    twins[v] = w;
    twins[w] = v;
    if (both) {
      seam_midpoints_.push_back({v, a, b, t});
      m.target_twin[v] = w;
      m.target_twin[w] = v;
    }
    if (!twin.target) m.mesh.set_position(w, m.mesh.position(v));  // bit-identical at t = 0
    return v;
  }

  Index split_one(Index c, double t) {
    Metamesh& m = result_;
    const Index a = m.mesh.vertex(Mesh::next(c)), b = m.mesh.vertex(Mesh::prev(c));
    const Index fa = Mesh::face(c), fb = Mesh::face(m.mesh.opposite(c));
    const Index pa = m.partition.face_patch[fa], pb = m.partition.face_patch[fb];
    const DomainView meta = metamesh_view();
    const Eigen::Vector2d uv = (1 - t) * meta.uv(a, pa) + t * meta.uv(b, pa);
    const Index v = split_edge_in_partition(m.mesh, m.partition, c, t);
    for (const Index f : {fa, fb}) {
      m.source_scaffold_face.push_back(m.source_scaffold_face[f]);
      m.target_scaffold_face.push_back(m.target_scaffold_face[f]);
      source_face_.push_back(source_face_[f]);
    }
    const Index side = m.partition.vertex_side[v];
    m.vertex_patch.push_back(side != kInvalid ? std::min(pa, pb) : pa);
    m.vertex_uv.push_back(
        side != kInvalid ? side_chord_uv(source_, side, m.partition.vertex_param[v], m.vertex_patch.back())
                         : uv);
    m.source_twin.push_back(kInvalid);
    m.target_twin.push_back(kInvalid);
    return v;
  }

  /// Splits face f (inside a patch) at barycentric coordinates b.
  Index split_face_at(Index f, const Eigen::Vector3d& b) {
    Metamesh& m = result_;
    const Index patch = m.partition.face_patch[f];
    const DomainView meta = metamesh_view();
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    for (int k = 0; k < 3; ++k) uv += b[k] * meta.uv(m.mesh.vertex(3 * f + k), patch);
    const Index faces = m.mesh.num_faces();
    const Index v = m.mesh.split_face(f, b[0], b[1], b[2]);
    for (Index g = faces; g < m.mesh.num_faces(); ++g) {
      m.partition.face_patch.push_back(patch);
      m.partition.patches[patch].faces.push_back(g);
      m.source_scaffold_face.push_back(m.source_scaffold_face[f]);
      m.target_scaffold_face.push_back(m.target_scaffold_face[f]);
      source_face_.push_back(source_face_[f]);
    }
    m.partition.vertex_corner.push_back(kInvalid);
    m.partition.vertex_side.push_back(kInvalid);
    m.partition.vertex_param.push_back(0.0);
    m.vertex_patch.push_back(patch);
    m.vertex_uv.push_back(uv);
    m.source_twin.push_back(kInvalid);
    m.target_twin.push_back(kInvalid);
    return v;
  }

  /// Locations on the target of vertices first.. (and their positions at t = 1); their points on
  /// the source are found once at the end (points_on_source).
  void locate_new(Index first) {
    Metamesh& m = result_;
    m.on_source.resize(m.mesh.num_vertices());
    m.on_target.resize(m.mesh.num_vertices());
    m.target.resize(3 * std::size_t(m.mesh.num_vertices()));
    locate_on_target(first);
    // Target seam points lie on a target edge, whose image is linear: their position at t = 1 is
    // the same mix of its ends on both copies (the ends are bit-identical on both copies).
    for (const auto& [v, a, b, t] : seam_midpoints_) {
      for (int k = 0; k < 3; ++k)
        m.target[3 * std::size_t(v) + k] =
            (1 - t) * m.target[3 * std::size_t(a) + k] + t * m.target[3 * std::size_t(b) + k];
    }
    for (const auto& [v, a, b, t] : seam_midpoints_)
      if (const Index w = m.target_twin[v]; w != kInvalid && w > v)
        for (int k = 0; k < 3; ++k) m.target[3 * std::size_t(w) + k] = m.target[3 * std::size_t(v) + k];
    seam_midpoints_.clear();
  }

  // ---- Target loops as edge chains ----------------------------------------------------------

  /// Relative distance (of an edge's length, in barycentrics, along a loop edge) under which a
  /// target loop point is moved onto the metamesh vertex or chain point beside it.
  static constexpr double kSnap = 1e-4;
  /// Domain distance (the patch disk has radius 1) under which it is moved likewise.
  static constexpr double kSnapDistance = 1e-6;
  /// At t = 1 the points of a target loop edge lie at least this share of the even spacing
  /// (1 / (n + 1) for n inner points) apart along it: two closer than that would make needles
  /// across the seam. They move along the seam only, so they stay on the target.
  static constexpr double kLoopSpacing = 0.35;
  /// Points of a target loop edge's two copies nearer each other than this fraction of their
  /// distances to their neighbours are one point (its position at t = 1 is copy 0's).
  static constexpr double kChainSnap = 0.25;
  /// One point of a target loop copy inserted into the metamesh: the metamesh vertex and its
  /// parameter along the loop edge (0 at the edge's first loop vertex, 1 at its second).
  struct ChainPoint {
    double lambda = 0;
    Index vertex = kInvalid;
  };

  /// Where point x of patch p lies in the current metamesh: a vertex, or a new vertex made by
  /// splitting the edge or face holding it (the first face of the patch holding it).
  Index insert_point(Index p, const Eigen::Vector2d& x) {
    Metamesh& m = result_;
    // One point per loop copy: a scan of the patch's faces costs less than an index of them.
    const auto& faces = m.partition.patches[p].faces;
    const DomainView meta = metamesh_view();
    for (const Index f : faces) {
      bool inside = true;
      for (Index c = 3 * f; c < 3 * f + 3 && inside; ++c) {
        const Eigen::Vector2d u = meta.uv(m.mesh.vertex(Mesh::next(c)), p),
                              w = meta.uv(m.mesh.vertex(Mesh::prev(c)), p);
        inside = orient2d_exact(u.data(), w.data(), x.data()) >= 0;
      }
      if (inside) return insert_in_face(f, p, x);
    }
    throw TopologyError("a target loop vertex lies outside its patch of the metamesh");
  }

  /// Point x of face f (in patch p, inside or on it): a corner within the snap distance, else a
  /// new vertex on the edge within it, else a new vertex inside.
  Index insert_in_face(Index f, Index p, const Eigen::Vector2d& x) {
    Metamesh& m = result_;
    const DomainView meta = metamesh_view();
    std::array<Eigen::Vector2d, 3> corner;
    for (int k = 0; k < 3; ++k) corner[k] = meta.uv(m.mesh.vertex(3 * f + k), p);
    int nearest = 0;
    for (int k = 1; k < 3; ++k)
      if ((x - corner[k]).squaredNorm() < (x - corner[nearest]).squaredNorm()) nearest = k;
    if ((x - corner[nearest]).norm() < kSnapDistance) return m.mesh.vertex(3 * f + nearest);
    const Eigen::Vector2d e1 = corner[1] - corner[0], e2 = corner[2] - corner[0];
    const double area2 = e1.x() * e2.y() - e1.y() * e2.x();
    Eigen::Vector3d b;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d a = corner[(k + 1) % 3] - x, c = corner[(k + 2) % 3] - x;
      b[k] = std::max(0.0, a.x() * c.y() - a.y() * c.x()) / area2;
      const double to_edge = b[k] * area2 / (corner[(k + 1) % 3] - corner[(k + 2) % 3]).norm();
      if (orient2d_exact(corner[(k + 1) % 3].data(), corner[(k + 2) % 3].data(), x.data()) <= 0 ||
          b[k] < kSnap || to_edge < kSnapDistance)
        b[k] = 0;
    }
    const int zeros = (b[0] == 0) + (b[1] == 0) + (b[2] == 0);
    if (zeros >= 2) return m.mesh.vertex(3 * f + (b[0] != 0 ? 0 : b[1] != 0 ? 1 : 2));
    b /= b.sum();
    if (zeros == 1) {
      const int k = b[0] == 0 ? 0 : b[1] == 0 ? 1 : 2;  // on the edge opposite corner k
      const Index c = 3 * f + k;
      return split_edge_at(c, b[Mesh::prev(c) % 3]);
    }
    return split_face_at(f, b);
  }

  /// Walks the straight domain segment from vertex `from` to point `to` (vertex `to_vertex` when
  /// it is one already) in patch p, splitting every edge it crosses; returns the vertex at `to`
  /// and appends the vertices passed on the way (with their parameter between `start` and `to`).
  Index walk_segment(Index p, Index from, const Eigen::Vector2d& start, Eigen::Vector2d to, Index to_vertex,
                     std::vector<ChainPoint>& passed) {
    Metamesh& m = result_;
    if (to_vertex != kInvalid) to = metamesh_view().uv(to_vertex, p);  // where it was inserted
    const Eigen::Vector2d dir = to - start;
    const double length2 = dir.squaredNorm();
    auto lambda = [&](const Eigen::Vector2d& x) {
      return std::clamp((x - start).dot(dir) / length2, 0.0, 1.0);
    };
    Index c = from;
    for (std::size_t steps = 0;; ++steps) {
      if (c == to_vertex) return c;
      if (steps > 4 * std::size_t(m.mesh.num_faces()))
        throw TopologyError("a target loop edge could not be traced through the metamesh");
      const DomainView meta = metamesh_view();
      const Eigen::Vector2d pc = meta.uv(c, p);
      if (to_vertex == kInvalid && pc == to) return c;
      const Index first = m.mesh.vertex_corner(c);
      Index k = first, next_vertex = kInvalid;
      do {
        if (m.partition.face_patch[Mesh::face(k)] == p) {
          const Index u = m.mesh.vertex(Mesh::next(k)), w = m.mesh.vertex(Mesh::prev(k));
          const Eigen::Vector2d pu = meta.uv(u, p), pw = meta.uv(w, p);
          const int ou = orient2d_exact(pc.data(), pu.data(), to.data());
          const int ow = orient2d_exact(pc.data(), pw.data(), to.data());
          if (ou == 0 && (pu - pc).dot(to - pc) > 0) {  // along edge c-u
            if (u == to_vertex || (to_vertex == kInvalid && (pu - to).norm() < kSnapDistance)) return u;
            if ((to - pc).squaredNorm() < (pu - pc).squaredNorm()) {
              if (to_vertex != kInvalid) throw TopologyError("a target loop edge runs into a metamesh edge");
              return split_edge_at(Mesh::prev(k), ((to - pc).norm() / (pu - pc).norm()));
            }
            next_vertex = u;
            break;
          }
          if (ou > 0 && ow < 0) {  // the segment leaves c into this face
            const int ox = orient2d_exact(pu.data(), pw.data(), to.data());
            if (ox >= 0) {
              if (to_vertex != kInvalid) throw TopologyError("a target loop edge misses its end vertex");
              return insert_in_face(Mesh::face(k), p, to);
            }
            // It crosses edge u-w: split it there (or pass through an end the crossing all but hits).
            const Eigen::Vector2d d = to - pc;
            const double du = d.x() * (pu - pc).y() - d.y() * (pu - pc).x();
            const double dw = d.x() * (pw - pc).y() - d.y() * (pw - pc).x();
            // Exact predicates decided that it crosses strictly inside the edge; a crossing within
            // kSnap of the edge's length from an end passes through that end instead (a vertex
            // closer than that would be a sliver, and merge with its neighbour in float precision).
            const double t = du / (du - dw);
            const double snap = std::max(kSnap, kSnapDistance / (pw - pu).norm());
            if (!(t > snap) && t <= 0.5) {
              next_vertex = u;
            } else if (!(t < 1 - snap)) {
              next_vertex = w;
            } else {
              next_vertex = split_edge_at(k, t);
            }
            break;
          }
        }
        k = m.mesh.swing_next(k);
      } while (k != first && k != kInvalid);
      if (next_vertex == kInvalid) throw TopologyError("a target loop edge leaves its patch of the metamesh");
      passed.push_back({lambda(metamesh_view().uv(next_vertex, p)), next_vertex});
      c = next_vertex;
    }
  }

  /// A target vertex's fixed position at t = 1: `vertex` is at fraction lambda of the target loop
  /// edge a-b (a = b for a loop vertex).
  struct Fix {
    Index vertex;
    Index a, b;  // target loop vertices (side 0) of the loop edge
    double lambda;
  };

  /// One target cut loop while it is inserted, per copy (side): the target vertex at loop position
  /// j, the metamesh vertex at loop vertex j, and per loop edge the inner points passed on the way.
  struct LoopCopies {
    std::array<std::vector<Index>, 2> loop;
    std::array<std::vector<Index>, 2> at;
    std::array<std::vector<std::vector<ChainPoint>>, 2> chain;
  };

  /// The target's cut loops as edge chains of the metamesh, both copies of each loop with the same
  /// points, twinned, at their exact target positions; then the faces inside the target's scaffold.
  void insert_target_loops() {
    Metamesh& m = result_;
    const GenusReduction& reduction = target_.reduction;
    for (Index f = 0; f < m.mesh.num_faces(); ++f)
      if (m.partition.is_tunnel_patch(m.partition.face_patch[f])) m.target_scaffold_face[f] = 1;
    if (std::none_of(reduction.patches.begin(), reduction.patches.end(),
                     [](const ScaffoldPatch& p) { return !p.landmark; }))
      return;
    const Index first_new = m.mesh.num_vertices();
    std::vector<std::uint64_t> chain_edges;
    std::vector<Fix> fixes;
    for (std::size_t i = 0; i + 1 < reduction.patches.size(); i += 2) {
      if (reduction.patches[i].hole != kInvalid) break;  // hole disks follow the loops' pairs
      if (reduction.patches[i].landmark) continue;       // already a seam: the twin sides of its disks
      const auto& b0 = reduction.patches[i].boundary;
      const auto& b1 = reduction.patches[i + 1].boundary;
      const std::size_t n = b0.size();
      LoopCopies copies;
      copies.loop[0] = b0;
      copies.loop[1].resize(n);
      for (std::size_t j = 0; j < n; ++j) copies.loop[1][j] = b1[(n - j) % n];
      for (int side = 0; side < 2; ++side) trace_loop_copy(i, side, copies);
      // Both copies get the same points: each copy's crossings are split into the other.
      for (std::size_t j = 0; j < n; ++j) join_loop_edge_copies(copies, j, chain_edges, fixes);
      const auto& loop = copies.loop;
      const auto& at = copies.at;
      for (std::size_t j = 0; j < n; ++j) {
        m.target_twin[at[0][j]] = at[1][j];
        m.target_twin[at[1][j]] = at[0][j];
        fixes.push_back({at[0][j], loop[0][j], loop[0][j], 0.0});
        fixes.push_back({at[1][j], loop[0][j], loop[0][j], 0.0});
      }
    }
    // A hole disk's rim has one copy: a seam without twins.
    for (std::size_t i = 0; i < reduction.patches.size(); ++i) {
      // A landmark hole's rim is a chain of sides already (both meshes share the layout).
      if (reduction.patches[i].hole == kInvalid || reduction.patches[i].landmark) continue;
      LoopCopies copies;
      copies.loop[0] = reduction.patches[i].boundary;
      trace_loop_copy(i, 0, copies);
      const auto& loop = copies.loop[0];
      const auto& at = copies.at[0];
      const std::size_t n = loop.size();
      for (std::size_t j = 0; j < n; ++j) {
        fixes.push_back({at[j], loop[j], loop[j], 0.0});
        const std::vector<ChainPoint>& inner = copies.chain[0][j];
        std::vector<double> at_end(inner.size());
        for (std::size_t e = 0; e < inner.size(); ++e) at_end[e] = inner[e].lambda;
        keep_apart(at_end);
        for (std::size_t e = 0; e < inner.size(); ++e)
          fixes.push_back({inner[e].vertex, loop[j], loop[(j + 1) % n], at_end[e]});
        const std::vector<ChainPoint> line = edge_chain(at[j], copies.chain[0][j], at[(j + 1) % n]);
        for (std::size_t e = 0; e + 1 < line.size(); ++e)
          chain_edges.push_back(edge_key(line[e].vertex, line[e + 1].vertex));
      }
    }
    classify_target_scaffold(chain_edges);
    locate_new(first_new);
    // Seam points at their exact target positions (the same bits on both copies).
    for (const Fix& fix : fixes) {
      const Eigen::Vector3d p =
          (1 - fix.lambda) * target_.mesh().position(fix.a) + fix.lambda * target_.mesh().position(fix.b);
      for (int k = 0; k < 3; ++k) m.target[3 * std::size_t(fix.vertex) + k] = p[k];
    }
  }

  /// Copy `side` of the loop of scaffold patches i, i + 1 inserted into its patch of the metamesh:
  /// its first vertex located, then every loop edge walked through the domain triangulation.
  void trace_loop_copy(std::size_t i, int side, LoopCopies& copies) {
    const GenusReduction& reduction = target_.reduction;
    const DomainView dst = view_of(target_);
    const std::vector<Index>& loop = copies.loop[side];
    std::vector<Index>& at = copies.at[side];
    std::vector<std::vector<ChainPoint>>& chain = copies.chain[side];
    const std::size_t n = loop.size();
    const Index p = target_.partition.face_patch[reduction.patches[i + side].first_face];
    std::vector<Eigen::Vector2d> uv(n);
    for (std::size_t j = 0; j < n; ++j) uv[j] = dst.uv(loop[j], p);
    at.assign(n, kInvalid);
    chain.assign(n, {});
    at[0] = insert_point(p, uv[0]);
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t j1 = (j + 1) % n;
      at[j1] = walk_segment(p, at[j], uv[j], uv[j1], j1 == 0 ? at[0] : kInvalid, chain[j]);
      auto& points = chain[j];
      if (!points.empty() && points.back().vertex == at[j1]) points.pop_back();
    }
  }

  /// The chain of loop edge j on one copy as it is now: its ends and inner points by parameter.
  static std::vector<ChainPoint> edge_chain(Index first, const std::vector<ChainPoint>& inner, Index last) {
    std::vector<ChainPoint> line = {{0.0, first}};
    for (const ChainPoint& r : inner) line.push_back(r);
    line.push_back({1.0, last});
    std::sort(line.begin(), line.end(),
              [](const ChainPoint& x, const ChainPoint& y) { return x.lambda < y.lambda; });
    return line;
  }

  /// Loop edge j on both copies with the same points: each inner point of one copy is paired with
  /// a point of the other's chain at the same parameter (within kSnap), or split into it. Records
  /// the twins, their fixed positions and the chain edges of both copies.
  void join_loop_edge_copies(const LoopCopies& copies, std::size_t j, std::vector<std::uint64_t>& chain_edges,
                             std::vector<Fix>& fixes) {
    Metamesh& m = result_;
    const auto& loop = copies.loop;
    const auto& at = copies.at;
    const std::size_t n = loop[0].size();
    std::array<std::vector<ChainPoint>, 2> pts = {copies.chain[0][j], copies.chain[1][j]};
    auto by_lambda = [](const ChainPoint& x, const ChainPoint& y) { return x.lambda < y.lambda; };
    for (auto& p : pts) std::stable_sort(p.begin(), p.end(), by_lambda);
    // The smaller distance from point i of a copy's chain to its neighbours there (or the ends).
    auto gap = [](const std::vector<ChainPoint>& p, std::size_t i) {
      const double before = p[i].lambda - (i == 0 ? 0.0 : p[i - 1].lambda);
      const double after = (i + 1 == p.size() ? 1.0 : p[i + 1].lambda) - p[i].lambda;
      return std::min(before, after);
    };
    // Both chains merged in parameter order: a point of one copy and one of the other much closer
    // to each other than to their neighbours are one point (a point of its own beside the other
    // would make a needle); each other point gets a new point on the other copy. In order, so
    // the pairs never cross.
    struct Pairing {
      std::array<ChainPoint, 2> point;
      int split = -1;  // the copy whose point is to be made (split into its chain), or -1
    };
    std::vector<Pairing> merged;
    for (std::size_t i0 = 0, i1 = 0; i0 < pts[0].size() || i1 < pts[1].size();) {
      if (i0 < pts[0].size() && i1 < pts[1].size()) {
        const double d = std::abs(pts[0][i0].lambda - pts[1][i1].lambda);
        if (d < kSnap || d < kChainSnap * std::min(gap(pts[0], i0), gap(pts[1], i1))) {
          merged.push_back({{pts[0][i0++], pts[1][i1++]}, -1});
          continue;
        }
      }
      if (i1 >= pts[1].size() || (i0 < pts[0].size() && pts[0][i0].lambda < pts[1][i1].lambda)) {
        merged.push_back({{pts[0][i0], ChainPoint{pts[0][i0].lambda, kInvalid}}, 1});
        ++i0;
      } else {
        merged.push_back({{ChainPoint{pts[1][i1].lambda, kInvalid}, pts[1][i1]}, 0});
        ++i1;
      }
    }
    // The new points of each copy: where the other copy's points are, but spread to keep a
    // fraction of their chain segment apart (else two chain points a needle apart; at t = 1 each
    // is its twin's point all the same). Per segment between two existing points of the copy, the
    // positions nearest the wanted ones with that spacing (a forward and a backward pass).
    for (int side = 0; side < 2; ++side) {
      const std::vector<ChainPoint> line = edge_chain(at[side][j], pts[side], at[side][(j + 1) % n]);
      std::vector<std::pair<std::size_t, std::size_t>> runs;  // (segment, entry), in order
      for (std::size_t e = 0; e < merged.size(); ++e)
        if (merged[e].split == side) runs.push_back({chain_segment(line, merged[e].point[1 - side]), e});
      for (std::size_t r = 0; r < runs.size();) {
        std::size_t end = r;
        while (end < runs.size() && runs[end].first == runs[r].first) ++end;
        const double from = line[runs[r].first].lambda, to = line[runs[r].first + 1].lambda;
        const double spacing = kChainSnap * (to - from) / double(end - r + 1);
        double last = from;
        for (std::size_t i = r; i < end; ++i)
          last = merged[runs[i].second].point[side].lambda =
              std::max(merged[runs[i].second].point[1 - side].lambda, last + spacing);
        double next = to;
        for (std::size_t i = end; i-- > r;)
          next = merged[runs[i].second].point[side].lambda =
              std::min(merged[runs[i].second].point[side].lambda, next - spacing);
        r = end;
      }
      for (Pairing& p : merged) {
        if (p.split != side) continue;
        const std::vector<ChainPoint> now = edge_chain(at[side][j], pts[side], at[side][(j + 1) % n]);
        p.point[side].vertex = split_chain_at(now, p.point[side]);
        pts[side].push_back(p.point[side]);
      }
    }
    // At t = 1 both are the loop edge's point at the existing point's parameter (copy 0's when
    // both existed), moved along the edge where that keeps kLoopSpacing (a forward pass, then a
    // backward one).
    std::vector<double> at_end(merged.size());
    for (std::size_t e = 0; e < merged.size(); ++e)
      at_end[e] = merged[e].point[merged[e].split == 0 ? 1 : 0].lambda;
    keep_apart(at_end);
    for (std::size_t e = 0; e < merged.size(); ++e) {
      const Pairing& p = merged[e];
      const double lambda = at_end[e];
      const Index v0 = p.point[0].vertex, v1 = p.point[1].vertex;
      m.target_twin[v0] = v1;
      m.target_twin[v1] = v0;
      fixes.push_back({v0, loop[0][j], loop[0][(j + 1) % n], lambda});
      fixes.push_back({v1, loop[0][j], loop[0][(j + 1) % n], lambda});
    }
    for (int side = 0; side < 2; ++side) {
      const std::vector<ChainPoint> line = edge_chain(at[side][j], pts[side], at[side][(j + 1) % n]);
      for (std::size_t e = 0; e + 1 < line.size(); ++e)
        chain_edges.push_back(edge_key(line[e].vertex, line[e + 1].vertex));
    }
  }

  /// Parameters of the inner points of one target loop edge at t = 1 (ascending in (0, 1)), moved
  /// the least (a forward pass, then a backward one) to lie kLoopSpacing of the even spacing apart.
  static void keep_apart(std::vector<double>& lambda) {
    const double spacing = kLoopSpacing / double(lambda.size() + 1);
    double last = 0;
    for (double& x : lambda) last = x = std::max(x, last + spacing);
    double next = 1;
    for (std::size_t e = lambda.size(); e-- > 0;) next = lambda[e] = std::min(lambda[e], next - spacing);
  }

  /// The chain segment of `line` holding parameter q.lambda: index s of its first end.
  static std::size_t chain_segment(const std::vector<ChainPoint>& line, const ChainPoint& q) {
    std::size_t s = 0;
    while (s + 2 < line.size() && line[s + 1].lambda <= q.lambda) ++s;
    return s;
  }

  /// A new vertex of the chain `line` at q's parameter, splitting the chain edge holding it.
  Index split_chain_at(const std::vector<ChainPoint>& line, const ChainPoint& q) {
    Metamesh& m = result_;
    const std::size_t s = chain_segment(line, q);
    const Index x = line[s].vertex, y = line[s + 1].vertex;
    Index c = m.mesh.find_half_edge(x, y);
    double t = (q.lambda - line[s].lambda) / (line[s + 1].lambda - line[s].lambda);
    if (c == kInvalid) {
      c = m.mesh.find_half_edge(y, x);
      t = 1 - t;
    }
    if (c == kInvalid) throw TopologyError("a target loop chain of the metamesh is broken");
    return split_edge_at(c, t);
  }

  /// A chord is an edge off the seams between two seam vertices whose twins are joined by an edge
  /// off the seams too: both copies would weld into one edge with four faces. One of the two is
  /// split at its midpoint (off the seams).
  void split_twin_chords() {
    Metamesh& m = result_;
    std::vector<Index> chords;
    for (const bool target : {false, true}) {
      const auto& twin = target ? m.target_twin : m.source_twin;
      const auto& flag = target ? m.target_scaffold_face : m.source_scaffold_face;
      auto seam = [&](Index c) { return flag[Mesh::face(c)] != flag[Mesh::face(m.mesh.opposite(c))]; };
      for (Index v = 0; v < m.mesh.num_vertices(); ++v) {
        if (twin[v] == kInvalid) continue;
        const Index first = m.mesh.vertex_corner(v);
        Index k = first;
        do {
          const Index u = m.mesh.vertex(Mesh::next(k));  // edge v -> u is opposite corner prev(k)
          const Index c = Mesh::prev(k);
          if (u > v && twin[u] != kInvalid && twin[u] != v && !seam(c)) {
            Index t = m.mesh.find_half_edge(twin[v], twin[u]);
            if (t == kInvalid) t = m.mesh.find_half_edge(twin[u], twin[v]);
            if (t != kInvalid && !seam(t)) chords.push_back(c);
          }
          k = m.mesh.swing_next(k);
        } while (k != first && k != kInvalid);
      }
    }
    std::vector<std::uint64_t> keys;
    keys.reserve(chords.size());
    for (Index c : chords)
      keys.push_back(edge_key(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c))));
    for (const std::uint64_t key : keys) {
      const Index a = Index(key >> 32), b = Index(key & 0xffffffffu);
      Index c = m.mesh.find_half_edge(a, b);
      if (c == kInvalid) c = m.mesh.find_half_edge(b, a);
      if (c != kInvalid) split_edge_at(c, 0.5);
    }
  }

  /// target_scaffold_face from the regions the target chains bound: each region (faces connected
  /// across non-chain edges) votes by where the centroids of its first faces lie on the target.
  void classify_target_scaffold(std::vector<std::uint64_t> chain_edges) {
    Metamesh& m = result_;
    std::sort(chain_edges.begin(), chain_edges.end());
    const Index nf = m.mesh.num_faces();
    std::vector<Index> region(nf, kInvalid);
    const DomainView meta = metamesh_view(), dst = view_of(target_);
    std::vector<Index> stack, members;
    for (Index seed = 0; seed < nf; ++seed) {
      if (region[seed] != kInvalid) continue;
      members.clear();
      stack = {seed};
      region[seed] = seed;
      while (!stack.empty()) {
        const Index f = stack.back();
        stack.pop_back();
        members.push_back(f);
        for (Index c = 3 * f; c < 3 * f + 3; ++c) {
          const Index g = Mesh::face(m.mesh.opposite(c));
          if (region[g] != kInvalid) continue;
          if (m.partition.is_tunnel_patch(m.partition.face_patch[f]) !=
              m.partition.is_tunnel_patch(m.partition.face_patch[g]))
            continue;  // a landmark tunnel's loop: a seam, set above
          const std::uint64_t key = edge_key(m.mesh.vertex(Mesh::next(c)), m.mesh.vertex(Mesh::prev(c)));
          if (std::binary_search(chain_edges.begin(), chain_edges.end(), key)) continue;
          region[g] = seed;
          stack.push_back(g);
        }
      }
      std::sort(members.begin(), members.end());
      int votes = 0, scaffold = 0;
      for (const Index f : members) {
        SurfacePoint centre;
        centre.face = f;
        centre.bary = {1.0 / 3, 1.0 / 3, 1.0 / 3};
        const SurfacePoint on = dst.locate(meta.surface_domain(centre));
        scaffold += target_.reduction.scaffold_face[on.face];
        if (++votes == 64) break;
      }
      const char flag = 2 * scaffold > votes || m.partition.is_tunnel_patch(m.partition.face_patch[seed]);
      for (const Index f : members) m.target_scaffold_face[f] = flag;
    }
  }

  const ParameterizedMesh& source_;
  const ParameterizedMesh& target_;
  MetameshOptions options_;
  Metamesh result_;
  struct SeamMidpoint {
    Index vertex, a, b;
    double t;
  };
  std::vector<SeamMidpoint> seam_midpoints_;  // target seam points split since the last locate_new()
  std::vector<Index> source_face_;            // per metamesh face: its input face (lowest prepared face)
  std::vector<Index> input_face_start_, input_faces_;      // per input face: its prepared faces (CSR)
  std::vector<char> insertable_;                           // per target vertex: the refinement may insert it
  std::vector<char> inserted_target_;                      // per target vertex: a metamesh vertex already
  std::vector<double> target_normals_;                     // 3 per target vertex
  std::vector<Index> target_local_face_;                   // per target face: its index in its patch
  std::vector<double> target_spacing0_, target_spacing1_;  // per target vertex: shortest edge (domain, 3-D)
  std::vector<Eigen::Vector3d> vertex_normal_;  // per metamesh vertex: the target's normal at t = 1
  std::vector<char> dirty_cell_;                // per input face: refined by the next pass
  std::vector<char> face_folded_;               // per metamesh face: folded at t = 1 (this pass)
  bool fold_pass_ = false;                      // a pass after the first: folded faces get points
  std::vector<Index> candidate_cell_;           // per target vertex: the input face its domain point is in
  std::vector<double> cell_error_;              // per input face: largest distance left at its checks
  double tolerance_ = 0;
};

}  // namespace

Eigen::Vector2d side_chord_uv(const ParameterizedMesh& source, Index side, double param, Index patch) {
  const BaseSide& sd = source.partition.sides[side];
  assert(sd.param.size() >= 2);
  std::size_t i = std::size_t(std::upper_bound(sd.param.begin(), sd.param.end(), param) - sd.param.begin());
  i = std::clamp<std::size_t>(i, 1, sd.param.size() - 1) - 1;
  const double t = std::clamp((param - sd.param[i]) / (sd.param[i + 1] - sd.param[i]), 0.0, 1.0);
  const DomainView src = view_of(source);
  return (1 - t) * src.uv(sd.vertices[i], patch) + t * src.uv(sd.vertices[i + 1], patch);
}

Eigen::Vector2d metamesh_uv(const Metamesh& metamesh, Index v, Index patch) {
  const DomainView view{metamesh.mesh, metamesh.partition, metamesh.vertex_patch, metamesh.vertex_uv, {}};
  return view.uv(v, patch);
}

Metamesh build_metamesh(const ParameterizedMesh& source, const ParameterizedMesh& target,
                        const MetameshOptions& options) {
  return MetameshBuilder(source, target, options).run();
}

}  // namespace genusmap
