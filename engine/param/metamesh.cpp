#include "metamesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "domain_view.h"
#include "errors.h"
#include "geometry.h"
#include "predicates.h"

namespace genusmap {

namespace {

using detail::DomainView;
using detail::vertex_point;
using detail::view_of;

Eigen::Vector3d interpolate(std::span<const double> positions, const Mesh& mesh, const SurfacePoint& point) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const Index v = mesh.vertex(3 * point.face + k);
    p += point.bary[k] * Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
  }
  return p;
}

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

  /// Refinement passes: check, split the marked edges (and the chords the splits make), locate the
  /// new vertices; until nothing is marked, nothing can be split or the passes run out.
  void refine() {
    Metamesh& m = result_;
    tolerance_ = options_.tolerance * bounding_box_diagonal(target_.mesh());
    dirty_.assign(m.mesh.num_vertices(), 1);
    for (int pass = 0;; ++pass) {
      const std::vector<std::uint64_t> marked = check();
      m.converged = m.max_error <= options_.tolerance;
      if (marked.empty() || pass >= options_.max_passes) break;
      const Index first_new = m.mesh.num_vertices();
      dirty_.assign(m.mesh.num_vertices(), 0);
      split(marked);
      if (m.mesh.num_vertices() == first_new) break;  // nothing splittable left
      split_twin_chords();
      ++m.refinement_passes;
      dirty_.resize(m.mesh.num_vertices(), 1);
      locate_new(first_new);
    }
  }

  DomainView metamesh_view() const {
    return {result_.mesh, result_.partition, result_.vertex_patch, result_.vertex_uv, locators_};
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

  /// The per-patch locators of the metamesh as it is now. A patch without a face split since the
  /// last build keeps its locator (the same faces, corners and uv). In a patch with few changed
  /// faces (a face changed if it is new or has a vertex added since the patch's last full build:
  /// splits never move a vertex) only those are indexed anew; else it is rebuilt.
  void build_metamesh_locators() {
    const Metamesh& m = result_;
    const DomainView meta = metamesh_view();
    const std::size_t patches = m.partition.patches.size();
    if (locators_.size() != patches) {
      locators_.clear();
      locators_.resize(patches, TriangleLocator2(std::span<const Eigen::Vector2d>()));
      stale_patch_.assign(patches, 1);
      built_faces_.assign(patches, 0);
      built_vertices_.assign(patches, 0);
    }
    stale_patch_.resize(patches, 1);
    tbb::parallel_for(std::size_t(0), patches, [&](std::size_t p) {
      if (!stale_patch_[p]) return;
      const auto& faces = m.partition.patches[p].faces;
      auto corners_of = [&](std::span<const Index> local, std::vector<Eigen::Vector2d>& uv) {
        uv.resize(3 * local.size());
        for (std::size_t i = 0; i < local.size(); ++i)
          for (int k = 0; k < 3; ++k)
            uv[3 * i + k] = meta.uv(m.mesh.vertex(3 * faces[local[i]] + k), Index(p));
      };
      std::vector<Index> changed;
      const Index old_vertices = built_vertices_[p];
      for (Index i = 0; i < faces.size(); ++i) {
        const Index f = faces[i];
        if (i >= built_faces_[p] || m.mesh.vertex(3 * f) >= old_vertices ||
            m.mesh.vertex(3 * f + 1) >= old_vertices || m.mesh.vertex(3 * f + 2) >= old_vertices)
          changed.push_back(i);
      }
      std::vector<Eigen::Vector2d> uv;
      if (built_faces_[p] > 0 && 4 * changed.size() < faces.size()) {
        corners_of(changed, uv);
        locators_[p].update(changed, uv, faces.size());
        return;
      }
      std::vector<Index> all(faces.size());
      for (Index i = 0; i < faces.size(); ++i) all[i] = i;
      corners_of(all, uv);
      locators_[p] = TriangleLocator2(uv);
      built_faces_[p] = Index(faces.size());
      built_vertices_[p] = m.mesh.num_vertices();
    });
    stale_patch_.assign(patches, 0);
  }

  /// Edges to split: where a target vertex, an edge midpoint or a face centroid is farther than
  /// the tolerance from the metamesh at t = 1. Sorted, unique.
  std::vector<std::uint64_t> check() {
    Metamesh& m = result_;
    prepare_locators();
    const std::vector<std::uint64_t> marks = check_target_vertices();
    tbb::enumerable_thread_specific<Found> found;
    check_edge_midpoints(found);
    check_face_centroids(found);
    double worst = 0;
    for (double e : target_error_) worst = std::max(worst, e);
    std::vector<std::uint64_t> marked;
    for (auto k : marks)
      if (k != ~0ull) marked.push_back(k);
    for (const Found& local : found) {
      worst = std::max(worst, local.worst);
      marked.insert(marked.end(), local.marks.begin(), local.marks.end());
    }
    m.max_error = worst / bounding_box_diagonal(target_.mesh());
    std::sort(marked.begin(), marked.end());
    marked.erase(std::unique(marked.begin(), marked.end()), marked.end());
    return marked;
  }

  /// The metamesh's locators for a check: the source's own domain triangulation while it is
  /// unrefined, else the locators of the metamesh as it is now.
  void prepare_locators() {
    const Metamesh& m = result_;
    if (m.refinement_passes == 0 && m.mesh.num_vertices() == m.source_vertices) {
      locators_ = source_.locators;  // unrefined: the source's own domain triangulation
      stale_patch_.assign(locators_.size(), 0);
      built_vertices_.assign(locators_.size(), m.mesh.num_vertices());
      built_faces_.resize(locators_.size());
      for (std::size_t p = 0; p < locators_.size(); ++p)
        built_faces_[p] = Index(m.partition.patches[p].faces.size());
    } else
      build_metamesh_locators();
  }

  /// The edge to split for a point with too large an error: the edge it lies on, or else the
  /// face's longest edge in the domain (longest-edge bisection shrinks the faces around the point
  /// without degenerating them; by length at t = 1 it could stall on an edge whose ends map close
  /// together while the target between them does not). ~0 for a point at a vertex.
  std::uint64_t edge_to_split(const DomainView& meta, const SurfacePoint& p) const {
    const Metamesh& m = result_;
    const Index f = p.face;
    const Index patch = m.partition.face_patch[f];
    Index best = 3 * f;
    double longest = -1;
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      if (p.bary[c % 3] != 0 && p.bary[(c + 1) % 3] == 0 && p.bary[(c + 2) % 3] == 0)
        return std::uint64_t(~0ull);
      const Index a = m.mesh.vertex(Mesh::next(c)), b = m.mesh.vertex(Mesh::prev(c));
      if (p.bary[c % 3] == 0 && p.bary[(c + 1) % 3] != 0 && p.bary[(c + 2) % 3] != 0) return edge_key(a, b);
      const double l = (meta.uv(a, patch) - meta.uv(b, patch)).squaredNorm();
      if (l > longest) longest = l, best = c;
    }
    return edge_key(m.mesh.vertex(Mesh::next(best)), m.mesh.vertex(Mesh::prev(best)));
  }

  /// The longest domain edge of face f. A bad edge is not split itself but through the longest
  /// domain edge of each of its two faces (longest-edge bisection): splitting a short edge of a
  /// sliver would only make thinner slivers.
  std::uint64_t longest_edge(const DomainView& meta, Index f) const {
    const Metamesh& m = result_;
    const Index patch = m.partition.face_patch[f];
    Index best = 3 * f;
    double longest = -1;
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const double l =
          (meta.uv(m.mesh.vertex(Mesh::next(c)), patch) - meta.uv(m.mesh.vertex(Mesh::prev(c)), patch))
              .squaredNorm();
      if (l > longest) longest = l, best = c;
    }
    return edge_key(m.mesh.vertex(Mesh::next(best)), m.mesh.vertex(Mesh::prev(best)));
  }

  /// Target vertices off the target's scaffold: per target vertex the edge to split, ~0 for none.
  /// One whose metamesh face has no new vertex since it was last located keeps that face and its
  /// error (a face with a new vertex was changed or is new, so everything else is as it was).
  std::vector<std::uint64_t> check_target_vertices() {
    const Metamesh& m = result_;
    const DomainView meta = metamesh_view(), dst = view_of(target_);
    const Mesh& tm = target_.mesh();
    const std::span<const double> t1 = m.target;
    const Index nq = tm.num_vertices();
    std::vector<std::uint64_t> marks(nq, ~0ull);
    std::vector<double>& error = target_error_;
    if (target_face_.empty()) {
      target_face_.assign(nq, kInvalid);
      error.assign(nq, 0);
    }
    tbb::parallel_for(tbb::blocked_range<Index>(0, nq, 512), [&](const auto& r) {
      for (Index q = r.begin(); q != r.end(); ++q) {
        if (target_.reduction.scaffold_vertex[q]) continue;
        if (const Index f = target_face_[q]; f != kInvalid && !dirty_[m.mesh.vertex(3 * f)] &&
                                             !dirty_[m.mesh.vertex(3 * f + 1)] &&
                                             !dirty_[m.mesh.vertex(3 * f + 2)])
          continue;
        const DomainPoint d = dst.vertex_domain(q);
        if (d.corner != kInvalid) continue;
        const SurfacePoint p = meta.locate(d);
        const double e = (interpolate(t1, m.mesh, p) - tm.position(q)).norm();
        target_face_[q] = p.face;
        error[q] = e;
        if (e > tolerance_) marks[q] = edge_to_split(meta, p);
      }
    });
    return marks;
  }

  /// Each thread collects its marks and its largest error; the list is sorted and made unique
  /// by check(), so the result does not depend on the thread count. (Corner- or face-sized arrays
  /// per pass would cost more in fresh pages than the checks of a late pass.)
  struct Found {
    std::vector<std::uint64_t> marks;
    double worst = 0;
  };

  /// Midpoints of the edges at dirty vertices.
  void check_edge_midpoints(tbb::enumerable_thread_specific<Found>& found) const {
    const Metamesh& m = result_;
    const DomainView meta = metamesh_view(), dst = view_of(target_);
    const Mesh& tm = target_.mesh();
    const std::span<const double> t1 = m.target;
    const Index nc = m.mesh.num_corners();
    tbb::parallel_for(tbb::blocked_range<Index>(0, nc, 1024), [&](const auto& r) {
      Found& local = found.local();
      for (Index c = r.begin(); c != r.end(); ++c) {
        const Index a = m.mesh.vertex(Mesh::next(c)), b = m.mesh.vertex(Mesh::prev(c));
        if (a > b || !(dirty_[a] || dirty_[b])) continue;
        SurfacePoint mid;
        mid.face = Mesh::face(c);
        mid.bary = {0, 0, 0};
        mid.bary[Mesh::next(c) % 3] = mid.bary[Mesh::prev(c) % 3] = 0.5;
        const SurfacePoint p = dst.locate(meta.surface_domain(mid));
        const Eigen::Vector3d expected =
            0.5 * (Eigen::Vector3d(&t1[3 * std::size_t(a)]) + Eigen::Vector3d(&t1[3 * std::size_t(b)]));
        const double e = (surface_position(tm, p) - expected).norm();
        local.worst = std::max(local.worst, e);
        if (e > tolerance_) {
          local.marks.push_back(longest_edge(meta, Mesh::face(c)));
          local.marks.push_back(longest_edge(meta, Mesh::face(m.mesh.opposite(c))));
        }
      }
    });
  }

  /// Centroids of the faces at dirty vertices: where the face at t = 1 cuts across a fold of the
  /// target that no target vertex or edge midpoint shows.
  void check_face_centroids(tbb::enumerable_thread_specific<Found>& found) const {
    const Metamesh& m = result_;
    const DomainView meta = metamesh_view(), dst = view_of(target_);
    const Mesh& tm = target_.mesh();
    const std::span<const double> t1 = m.target;
    const Index nf = m.mesh.num_faces();
    tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 1024), [&](const auto& r) {
      Found& local = found.local();
      for (Index f = r.begin(); f != r.end(); ++f) {
        const Index a = m.mesh.vertex(3 * f), b = m.mesh.vertex(3 * f + 1), c = m.mesh.vertex(3 * f + 2);
        if (!(dirty_[a] || dirty_[b] || dirty_[c])) continue;
        SurfacePoint centre;
        centre.face = f;
        centre.bary = {1.0 / 3, 1.0 / 3, 1.0 / 3};
        const SurfacePoint p = dst.locate(meta.surface_domain(centre));
        const double e = (surface_position(tm, p) - interpolate(t1, m.mesh, centre)).norm();
        local.worst = std::max(local.worst, e);
        if (e > tolerance_) local.marks.push_back(longest_edge(meta, f));
      }
    });
  }

  void split(std::span<const std::uint64_t> marked) {
    Metamesh& m = result_;
    // Edges shorter than this at t = 0 are not split: their points would merge in float precision
    // (what glTF and most mesh readers store), and nothing that small shows.
    const double min_length = 1e-6 * bounding_box_diagonal(source_.mesh());
    for (const std::uint64_t key : marked) {
      const Index a = Index(key >> 32), b = Index(key & 0xffffffffu);
      Index c = m.mesh.find_half_edge(a, b);
      if (c == kInvalid) c = m.mesh.find_half_edge(b, a);
      if (c == kInvalid) continue;
      if ((m.mesh.position(a) - m.mesh.position(b)).norm() < min_length) continue;
      split_edge_at(c, 0.5);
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
    mark_stale(pa);
    mark_stale(pb);
    const DomainView meta = metamesh_view();
    const Eigen::Vector2d uv = (1 - t) * meta.uv(a, pa) + t * meta.uv(b, pa);
    const Index v = split_edge_in_partition(m.mesh, m.partition, c, t);
    for (const Index f : {fa, fb}) {
      m.source_scaffold_face.push_back(m.source_scaffold_face[f]);
      m.target_scaffold_face.push_back(m.target_scaffold_face[f]);
    }
    const bool on_side = m.partition.vertex_side[v] != kInvalid;
    m.vertex_patch.push_back(on_side ? std::min(pa, pb) : pa);
    m.vertex_uv.push_back(uv);
    if (on_side) m.vertex_uv.back() = metamesh_view().boundary_uv(v, m.vertex_patch.back());
    m.source_twin.push_back(kInvalid);
    m.target_twin.push_back(kInvalid);
    return v;
  }

  /// Splits face f (inside a patch) at barycentric coordinates b.
  Index split_face_at(Index f, const Eigen::Vector3d& b) {
    Metamesh& m = result_;
    const Index patch = m.partition.face_patch[f];
    mark_stale(patch);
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

  /// Locations on both inputs of vertices first.. (and their positions at t = 1).
  void locate_new(Index first) {
    Metamesh& m = result_;
    m.on_source.resize(m.mesh.num_vertices());
    m.on_target.resize(m.mesh.num_vertices());
    m.target.resize(3 * std::size_t(m.mesh.num_vertices()));
    const DomainView src = view_of(source_);
    tbb::parallel_for(tbb::blocked_range<Index>(first, m.mesh.num_vertices(), 512), [&](const auto& r) {
      for (Index v = r.begin(); v != r.end(); ++v)
        m.on_source[v] = src.locate(metamesh_view().vertex_domain(v));
    });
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

  /// One point of a target loop copy inserted into the metamesh: the metamesh vertex and its
  /// parameter along the loop edge (0 at the edge's first loop vertex, 1 at its second).
  struct ChainPoint {
    double lambda = 0;
    Index vertex = kInvalid;
  };

  /// Where point x of patch p lies in the current metamesh: a vertex, or a new vertex made by
  /// splitting the edge or face holding it. locator: over the patch's faces as they are now.
  Index insert_point(Index p, const Eigen::Vector2d& x, const TriangleLocator2& locator) {
    Metamesh& m = result_;
    const TriangleLocator2::Hit hit = locator.locate(x);
    if (hit.triangle == kInvalid || hit.distance > 0)
      throw TopologyError("a target loop vertex lies outside its patch of the metamesh");
    return insert_in_face(m.partition.patches[p].faces[hit.triangle], p, x);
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
      if (reduction.patches[i].landmark) continue;  // already a seam: the twin sides of its disks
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
    const Metamesh& m = result_;
    const GenusReduction& reduction = target_.reduction;
    const DomainView dst = view_of(target_);
    const std::vector<Index>& loop = copies.loop[side];
    std::vector<Index>& at = copies.at[side];
    std::vector<std::vector<ChainPoint>>& chain = copies.chain[side];
    const std::size_t n = loop.size();
    const Index p = target_.partition.face_patch[reduction.patches[i + side].first_face];
    std::vector<Eigen::Vector2d> uv(n);
    for (std::size_t j = 0; j < n; ++j) uv[j] = dst.uv(loop[j], p);
    const auto& faces = m.partition.patches[p].faces;
    std::vector<Eigen::Vector2d> corners(3 * faces.size());
    const DomainView meta = metamesh_view();
    for (std::size_t f = 0; f < faces.size(); ++f)
      for (int k = 0; k < 3; ++k) corners[3 * f + k] = meta.uv(m.mesh.vertex(3 * faces[f] + k), p);
    const TriangleLocator2 locator(corners);
    at.assign(n, kInvalid);
    chain.assign(n, {});
    at[0] = insert_point(p, uv[0], locator);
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
    std::vector<std::pair<ChainPoint, ChainPoint>> pairs;
    for (int side = 0; side < 2; ++side) {
      const int other = 1 - side;
      for (const ChainPoint& q : pts[side]) {
        // Already paired (from the other side's pass, or equal parameters)?
        bool paired = false;
        for (const auto& pr : pairs)
          if ((side == 0 ? pr.first : pr.second).vertex == q.vertex) paired = true;
        if (paired) continue;
        const std::vector<ChainPoint> line = edge_chain(at[other][j], pts[other], at[other][(j + 1) % n]);
        auto taken = [&](Index v) {
          for (const auto& pr : pairs)
            if ((other == 0 ? pr.first : pr.second).vertex == v) return true;
          return false;
        };
        ChainPoint match = point_on_chain(line, q, taken);
        if (match.vertex == kInvalid) {
          match.vertex = split_chain_at(line, q);
          pts[other].push_back(match);
        }
        pairs.push_back(side == 0 ? std::pair{q, match} : std::pair{match, q});
      }
    }
    for (const auto& [q0, q1] : pairs) {
      m.target_twin[q0.vertex] = q1.vertex;
      m.target_twin[q1.vertex] = q0.vertex;
      fixes.push_back({q0.vertex, loop[0][j], loop[0][(j + 1) % n], q0.lambda});
      fixes.push_back({q1.vertex, loop[0][j], loop[0][(j + 1) % n], q0.lambda});
    }
    for (int side = 0; side < 2; ++side) {
      const std::vector<ChainPoint> line = edge_chain(at[side][j], pts[side], at[side][(j + 1) % n]);
      for (std::size_t e = 0; e + 1 < line.size(); ++e)
        chain_edges.push_back(edge_key(line[e].vertex, line[e + 1].vertex));
    }
  }

  /// The chain segment of `line` holding parameter q.lambda: index s of its first end.
  static std::size_t chain_segment(const std::vector<ChainPoint>& line, const ChainPoint& q) {
    std::size_t s = 0;
    while (s + 2 < line.size() && line[s + 1].lambda <= q.lambda) ++s;
    return s;
  }

  /// An inner point of `line` within kSnap of q's parameter and not yet `taken`, next to q's
  /// segment; vertex kInvalid when there is none.
  template <class Taken>
  static ChainPoint point_on_chain(const std::vector<ChainPoint>& line, const ChainPoint& q, Taken&& taken) {
    const std::size_t s = chain_segment(line, q);
    ChainPoint match{q.lambda, kInvalid};
    for (const std::size_t e : {s, s + 1})
      if (std::abs(line[e].lambda - q.lambda) < kSnap && line[e].lambda > 0 && line[e].lambda < 1 &&
          !taken(line[e].vertex))
        match = line[e];
    return match;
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
  std::vector<TriangleLocator2> locators_;
  std::vector<char> stale_patch_;                    // per patch: a face split since locators_ was built
  std::vector<Index> built_faces_, built_vertices_;  // per patch: the counts at its locator's last full build
  void mark_stale(Index p) {
    if (p >= stale_patch_.size()) stale_patch_.resize(std::size_t(p) + 1, 1);
    stale_patch_[p] = 1;
  }
  std::vector<char> dirty_;
  struct SeamMidpoint {
    Index vertex, a, b;
    double t;
  };
  std::vector<SeamMidpoint> seam_midpoints_;  // target seam points split since the last locate_new()
  std::vector<Index> target_face_;            // per target vertex: the metamesh face it was located in
  std::vector<double> target_error_;          // and its error there
  double tolerance_ = 0;
};

}  // namespace

Eigen::Vector2d metamesh_uv(const Metamesh& metamesh, Index v, Index patch) {
  const DomainView view{metamesh.mesh, metamesh.partition, metamesh.vertex_patch, metamesh.vertex_uv, {}};
  return view.uv(v, patch);
}

Metamesh build_metamesh(const ParameterizedMesh& source, const ParameterizedMesh& target,
                        const MetameshOptions& options) {
  return MetameshBuilder(source, target, options).run();
}

}  // namespace genusmap
