#include "metamesh_attributes.h"

#include <algorithm>
#include <array>
#include <limits>
#include <memory>
#include <span>
#include <tuple>

#include <tbb/parallel_for.h>

#include "disjoint_sets.h"
#include "geometry.h"
#include "spatial_index.h"

namespace genusmap {

namespace {

/// Where one input's values go: per metamesh corner, 2 UV and 4 colour values (empty: none).
struct Carried {
  std::vector<double>& uv;
  std::vector<double>& color;
};

}  // namespace

/// One input's attributes as a mesh to search: the file's triangles with their corners welded by
/// exact position, each face's UV chart, and every welded vertex's faces.
class AttributeSurface {
public:
  explicit AttributeSurface(const SurfaceAttributes& a) : a_(a) {
    const std::size_t nf = a.num_faces(), nc = 3 * nf;
    // Weld the corners by exact position (the welded mesh's vertices), in first-occurrence order.
    std::vector<Index> order(nc);
    for (Index c = 0; c < nc; ++c) order[c] = c;
    auto key = [&](Index c) {
      const double* p = &a.corner_positions[3 * std::size_t(c)];
      return std::tuple(p[0] + 0.0, p[1] + 0.0, p[2] + 0.0);  // + 0.0: -0.0 and 0.0 alike
    };
    std::stable_sort(order.begin(), order.end(), [&](Index x, Index y) { return key(x) < key(y); });
    corner_vertex_.assign(nc, kInvalid);
    std::vector<Index> first_of(nc);
    for (std::size_t i = 0; i < nc;) {
      std::size_t j = i;
      while (j < nc && key(order[j]) == key(order[i])) ++j;
      for (std::size_t k = i; k < j; ++k) first_of[order[k]] = order[i];
      i = j;
    }
    std::vector<double> positions;
    std::vector<Index> vertex_of_first(nc, kInvalid);
    for (Index c = 0; c < nc; ++c) {
      const Index f = first_of[c];
      if (vertex_of_first[f] == kInvalid) {
        vertex_of_first[f] = Index(positions.size() / 3);
        positions.insert(positions.end(), &a.corner_positions[3 * std::size_t(c)],
                         &a.corner_positions[3 * std::size_t(c)] + 3);
      }
      corner_vertex_[c] = vertex_of_first[f];
    }
    mesh_ = Mesh(positions, corner_vertex_);
    diagonal_ = bounding_box_diagonal(mesh_);
    // Faces with an area: the searchable ones (a degenerate face has no barycentric coordinates).
    for (Index f = 0; f < nf; ++f) {
      const Eigen::Vector3d p = corner(3 * f), q = corner(3 * f + 1), r = corner(3 * f + 2);
      if ((q - p).cross(r - p).squaredNorm() > 0) faces_.push_back(f);
    }
    tree_ = std::make_unique<TriangleTree3>(mesh_, faces_);
    // Vertex -> faces.
    const Index nv = mesh_.num_vertices();
    vertex_face_start_.assign(std::size_t(nv) + 1, 0);
    for (const Index f : faces_)
      for (int k = 0; k < 3; ++k) ++vertex_face_start_[corner_vertex_[3 * f + k] + 1];
    for (Index v = 0; v < nv; ++v) vertex_face_start_[v + 1] += vertex_face_start_[v];
    vertex_faces_.resize(vertex_face_start_[nv]);
    std::vector<Index> at(vertex_face_start_.begin(), vertex_face_start_.end() - 1);
    for (const Index f : faces_)
      for (int k = 0; k < 3; ++k) vertex_faces_[at[corner_vertex_[3 * f + k]]++] = f;
    // Charts: faces sharing an edge whose both ends carry the same values on both faces.
    detail::DisjointSets charts(nf);
    std::vector<std::array<Index, 4>> edges;  // (low vertex, high vertex, face, corner of the low end)
    edges.reserve(nc);
    for (Index c = 0; c < nc; ++c) {
      const Index n = c / 3 * 3 + (c + 1) % 3;
      const Index u = corner_vertex_[c], w = corner_vertex_[n];
      if (u == w) continue;
      edges.push_back(u < w ? std::array{u, w, c, n} : std::array{w, u, n, c});
    }
    std::sort(edges.begin(), edges.end());
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i;
      while (j < edges.size() && edges[j][0] == edges[i][0] && edges[j][1] == edges[i][1]) ++j;
      for (std::size_t k = i + 1; k < j; ++k)
        for (std::size_t l = i; l < k; ++l)
          if (same_values(edges[k][2], edges[l][2]) && same_values(edges[k][3], edges[l][3]))
            charts.unite(edges[k][2] / 3, edges[l][2] / 3);
      i = j;
    }
    chart_.resize(nf);
    for (Index f = 0; f < nf; ++f) chart_[f] = charts.find(f);
  }

  double diagonal() const { return diagonal_; }
  bool searchable() const { return !faces_.empty(); }
  TriangleTree3::Hit closest(const Eigen::Vector3d& p, Index& hint) const { return tree_->closest(p, hint); }
  Index chart(Index face) const { return chart_[face]; }
  std::span<const Index> faces_at(Index face_corner) const {
    const Index v = corner_vertex_[face_corner];
    return {vertex_faces_.data() + vertex_face_start_[v], vertex_faces_.data() + vertex_face_start_[v + 1]};
  }
  Eigen::Vector3d corner(Index c) const {
    const double* p = &a_.corner_positions[3 * std::size_t(c)];
    return {p[0], p[1], p[2]};
  }

  /// Barycentric coordinates of x in face f's plane (unclamped): what f's affine map gives x.
  std::array<double, 3> barycentric(Index f, const Eigen::Vector3d& x) const {
    const Eigen::Vector3d p = corner(3 * f), q = corner(3 * f + 1), r = corner(3 * f + 2);
    const Eigen::Vector3d n = (q - p).cross(r - p);
    const double area = n.squaredNorm();
    std::array<double, 3> b{(r - q).cross(x - q).dot(n) / area, (p - r).cross(x - r).dot(n) / area, 0};
    b[2] = 1 - b[0] - b[1];
    // A corner of the face itself reads that corner's values exactly.
    for (int k = 0; k < 3; ++k)
      if (x == corner(3 * f + k)) {
        b = {0, 0, 0};
        b[k] = 1;
      }
    return b;
  }

  int width() const { return (a_.uv[0].empty() ? 0 : 2) + (a_.color.empty() ? 0 : 4); }

  /// The values of face f at barycentric coordinates b, appended to `out`.
  void append(Index f, const std::array<double, 3>& b, std::vector<double>& out) const {
    auto mix = [&](const std::vector<double>& in, int width) {
      if (in.empty()) return;
      for (int i = 0; i < width; ++i) {
        double s = 0;
        for (int k = 0; k < 3; ++k) s += b[k] * in[(3 * std::size_t(f) + k) * width + i];
        out.push_back(s);
      }
    };
    mix(a_.uv[0], 2);
    mix(a_.color, 4);
  }

  /// The values of face f at barycentric coordinates b, as those of metamesh corner c.
  void write(Index f, const std::array<double, 3>& b, Index c, Carried& out) const {
    std::vector<double> values;
    append(f, b, values);
    auto at = values.begin();
    if (!a_.uv[0].empty()) std::copy(at, at + 2, out.uv.begin() + 2 * std::size_t(c)), at += 2;
    if (!a_.color.empty()) std::copy(at, at + 4, out.color.begin() + 4 * std::size_t(c));
  }

private:
  bool same_values(Index c, Index d) const {
    auto same = [&](const std::vector<double>& in, int width) {
      return in.empty() || std::equal(&in[std::size_t(c) * width], &in[std::size_t(c) * width] + width,
                                      &in[std::size_t(d) * width]);
    };
    return same(a_.uv[0], 2) && same(a_.color, 4);
  }

  const SurfaceAttributes& a_;
  std::vector<Index> corner_vertex_;
  Mesh mesh_;
  double diagonal_ = 0;
  std::vector<Index> faces_;
  std::unique_ptr<TriangleTree3> tree_;
  std::vector<Index> vertex_face_start_, vertex_faces_;
  std::vector<Index> chart_;
};

namespace {

/// Barycentric coordinates clamped into the face (a closest point lies on it up to rounding).
std::array<double, 3> clamped(std::array<double, 3> b) {
  for (double& x : b) x = std::max(x, 0.0);
  const double s = b[0] + b[1] + b[2];
  return {b[0] / s, b[1] / s, b[2] / s};
}

/// One input's attributes at every metamesh corner, the metamesh at positions `at` (3 per vertex).
void carry(const Metamesh& m, std::span<const double> at, const AttributeSurface& surface, Carried out) {
  const Index nv = m.mesh.num_vertices(), nf = m.mesh.num_faces();
  auto position = [&](Index v) {
    return Eigen::Vector3d(at[3 * std::size_t(v)], at[3 * std::size_t(v) + 1], at[3 * std::size_t(v) + 2]);
  };
  // Each vertex's nearest input face, and each face's centroid's.
  std::vector<TriangleTree3::Hit> vertex_hit(nv);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, 1024), [&](const auto& r) {
    Index hint = kInvalid;
    for (Index v = r.begin(); v != r.end(); ++v) vertex_hit[v] = surface.closest(position(v), hint);
  });
  // A point this close to a face lies on it (rounding of the located points).
  const double on_face = 1e-9 * surface.diagonal();
  tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 512), [&](const auto& r) {
    Index hint = kInvalid;
    for (Index f = r.begin(); f != r.end(); ++f) {
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) centroid += position(m.mesh.vertex(3 * f + k)) / 3;
      const Index home = surface.closest(centroid, hint).face;
      const Index chart = surface.chart(home);
      for (int k = 0; k < 3; ++k) {
        const Index c = 3 * f + k, v = m.mesh.vertex(c);
        const TriangleTree3::Hit& hit = vertex_hit[v];
        const Eigen::Vector3d x = position(v);
        if (surface.chart(hit.face) == chart) {
          surface.write(hit.face, clamped(surface.barycentric(hit.face, hit.point)), c, out);
          continue;
        }
        // On a seam: a face of the centroid's chart that the point lies on, else the centroid
        // face's affine map extended to it (the face crosses the seam).
        Index best = kInvalid;
        double best_distance = on_face;
        auto consider = [&](Index g) {
          if (surface.chart(g) != chart) return;
          const std::array<double, 3> b = clamped(surface.barycentric(g, x));
          const Eigen::Vector3d p = b[0] * surface.corner(3 * g) + b[1] * surface.corner(3 * g + 1) +
                                    b[2] * surface.corner(3 * g + 2);
          const double d = (p - x).norm();
          if (d < best_distance || (d == best_distance && best != kInvalid && g < best))
            best = g, best_distance = d;
        };
        consider(home);
        for (int j = 0; j < 3; ++j)
          for (const Index g : surface.faces_at(3 * hit.face + j)) consider(g);
        if (best != kInvalid)
          surface.write(best, clamped(surface.barycentric(best, x)), c, out);
        else
          surface.write(home, surface.barycentric(home, x), c, out);
      }
    }
  });
}

}  // namespace

MetameshAttributes transfer_attributes(const Metamesh& metamesh, const SurfaceAttributes& source,
                                       const SurfaceAttributes& target) {
  MetameshAttributes out;
  const std::size_t corners = metamesh.mesh.num_corners();
  const Index nv = metamesh.mesh.num_vertices();
  std::vector<double> start(3 * std::size_t(nv));
  for (Index v = 0; v < nv; ++v) {
    const Eigen::Vector3d p = metamesh.mesh.position(v);
    for (int k = 0; k < 3; ++k) start[3 * std::size_t(v) + k] = p[k];
  }
  const std::array<std::pair<const SurfaceAttributes*, std::span<const double>>, 2> ends{
      std::pair{&source, std::span<const double>(start)},
      std::pair{&target, std::span<const double>(metamesh.target)}};
  for (int end = 0; end < 2; ++end) {
    const SurfaceAttributes& a = *ends[end].first;
    if (!(a.has_uv(0) || a.has_color()) || a.num_faces() == 0) continue;
    AttributeSurface surface(a);
    if (!surface.searchable()) continue;
    std::vector<double>& uv = end ? out.uv_target : out.uv_source;
    std::vector<double>& color = end ? out.color_target : out.color_source;
    if (a.has_uv(0)) uv.assign(2 * corners, 0);
    if (a.has_color()) color.assign(4 * corners, 0);
    carry(metamesh, ends[end].second, surface, {uv, color});
  }
  return out;
}

SurfaceCharts::SurfaceCharts(const SurfaceAttributes& attributes)
    : surface_(std::make_unique<AttributeSurface>(attributes)) {}
SurfaceCharts::~SurfaceCharts() = default;

int SurfaceCharts::width() const { return surface_->width(); }

Index SurfaceCharts::chart_at(const Eigen::Vector3d& p, Index* hint) const {
  Index own = kInvalid;
  return surface_->chart(surface_->closest(p, hint ? *hint : own).face);
}

std::vector<Index> SurfaceCharts::charts_at(const Eigen::Vector3d& p, Index* hint) const {
  const AttributeSurface& s = *surface_;
  Index own = kInvalid;
  const TriangleTree3::Hit hit = s.closest(p, hint ? *hint : own);
  std::vector<Index> out{s.chart(hit.face)};
  const double on_face = std::max(hit.distance, 1e-9 * s.diagonal());
  for (int j = 0; j < 3; ++j)
    for (const Index g : s.faces_at(3 * hit.face + j)) {
      const std::array<double, 3> b = clamped(s.barycentric(g, p));
      const Eigen::Vector3d q =
          b[0] * s.corner(3 * g) + b[1] * s.corner(3 * g + 1) + b[2] * s.corner(3 * g + 2);
      if ((q - p).norm() <= on_face) out.push_back(s.chart(g));
    }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void SurfaceCharts::values(Index chart, const Eigen::Vector3d& p, std::vector<double>& out,
                           const Eigen::Vector3d* anchor, Index* hint) const {
  const AttributeSurface& s = *surface_;
  Index own = kInvalid;
  Index* start = hint ? hint : &own;
  // The face of `chart` nearest x among the face nearest x and the faces at its corners.
  auto face_of_chart = [&](const Eigen::Vector3d& x, Index& face, Eigen::Vector3d& foot) {
    const TriangleTree3::Hit hit = s.closest(x, *start);
    face = kInvalid;
    if (s.chart(hit.face) == chart) {
      face = hit.face;
      foot = hit.point;
      return;
    }
    // The faces around the nearest face's corners, and around theirs: a point a cut put on a
    // chord across the input can have its nearest point a face or two past the seam.
    std::vector<Index> ring;
    for (int j = 0; j < 3; ++j)
      for (const Index g : s.faces_at(3 * hit.face + j)) ring.push_back(g);
    const std::size_t first = ring.size();
    for (std::size_t i = 0; i < first; ++i)
      for (int j = 0; j < 3; ++j)
        for (const Index g : s.faces_at(3 * ring[i] + j)) ring.push_back(g);
    double best = std::numeric_limits<double>::infinity();
    for (const Index g : ring) {
      if (s.chart(g) != chart) continue;
      const std::array<double, 3> b = clamped(s.barycentric(g, x));
      const Eigen::Vector3d q =
          b[0] * s.corner(3 * g) + b[1] * s.corner(3 * g + 1) + b[2] * s.corner(3 * g + 2);
      const double d = (q - x).norm();
      if (d < best || (d == best && g < face)) face = g, best = d, foot = q;
    }
    if (face == kInvalid) face = hit.face, foot = hit.point;
  };
  Index face;
  Eigen::Vector3d foot;
  face_of_chart(p, face, foot);
  if (s.chart(face) == chart) {
    s.append(face, clamped(s.barycentric(face, foot)), out);
    return;
  }
  if (anchor) {
    Index at_anchor;
    Eigen::Vector3d anchor_foot;
    face_of_chart(*anchor, at_anchor, anchor_foot);
    if (s.chart(at_anchor) == chart) {
      s.append(at_anchor, s.barycentric(at_anchor, p), out);
      return;
    }
  }
  s.append(face, clamped(s.barycentric(face, foot)), out);
}

}  // namespace genusmap
