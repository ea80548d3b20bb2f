#include "morph_scene.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <iterator>
#include <numeric>
#include <optional>
#include <span>
#include <tuple>
#include <unordered_map>

#include <tbb/parallel_for.h>

namespace genusmap::io {

namespace {

/// The unit normal at frame point p at one end: the vertex normal, or on an edge the
/// interpolation of its ends' normals.
Eigen::Vector3d frame_point_normal(const std::vector<double>& normals, const FramePoint& p) {
  const double* na = &normals[3 * std::size_t(p.a)];
  Eigen::Vector3d n(na[0], na[1], na[2]);
  if (p.b != kInvalid) {
    const double* nb = &normals[3 * std::size_t(p.b)];
    n = (1 - p.lambda) * n + p.lambda * Eigen::Vector3d(nb[0], nb[1], nb[2]);
    n = n.squaredNorm() > 0 ? n.normalized() : Eigen::Vector3d(0, 0, 1);
  }
  return n;
}

/// Appends a frame point's positions and normals at both ends to a part; returns its index.
class PartBuilder {
public:
  PartBuilder(MorphPart& part, const Metamesh& metamesh, const std::array<std::vector<double>, 2>& normals)
      : part_(part), m_(metamesh), normals_(normals) {}

  Index add(const FramePoint& p) {
    const Eigen::Vector3d base = point_at(m_, p, 0), target = point_at(m_, p, 1);
    part_.base.insert(part_.base.end(), {base.x(), base.y(), base.z()});
    part_.target.insert(part_.target.end(), {target.x(), target.y(), target.z()});
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector3d n = frame_point_normal(normals_[end], p);
      auto& out = end ? part_.target_normals : part_.base_normals;
      out.insert(out.end(), {n.x(), n.y(), n.z()});
    }
    return Index(part_.base.size() / 3 - 1);
  }

private:
  MorphPart& part_;
  const Metamesh& m_;
  const std::array<std::vector<double>, 2>& normals_;
};

/// A corner of a part's triangle with attributes: positions and normals at both ends (12 values),
/// 1 when it lies on one of the source's cut loops (else 0), then the attribute values: the
/// source's UV and colour, then the target's UV and colour, as the inputs have them (the target's
/// last, as SurfaceCharts gives them).
using Corner = std::vector<double>;
constexpr std::size_t kSeamFlag = 12, kValues = 13;

/// What a frame point of metamesh face f is: positions, normals, and the face's corner values
/// interpolated (the point is a vertex of f or on one of its edges).
class CornerMaker {
public:
  CornerMaker(const Metamesh& metamesh, const MetameshAttributes& attributes,
              const std::array<std::vector<double>, 2>& normals)
      : m_(metamesh), a_(attributes), normals_(normals) {}

  Corner make(const FramePoint& p, Index f) const {
    Corner out;
    const Eigen::Vector3d base = point_at(m_, p, 0), target = point_at(m_, p, 1);
    out.insert(out.end(), {base.x(), base.y(), base.z(), target.x(), target.y(), target.z()});
    for (int end = 0; end < 2; ++end) {
      const Eigen::Vector3d n = frame_point_normal(normals_[end], p);
      out.insert(out.end(), {n.x(), n.y(), n.z()});
    }
    // On one of the source's cut loops: the point has a twin, one position with it at t = 0.
    const bool on_source_seam =
        m_.source_twin[p.a] != kInvalid && (p.b == kInvalid || m_.source_twin[p.b] != kInvalid);
    out.push_back(on_source_seam ? 1.0 : 0.0);
    auto corner_of = [&](Index v) {
      for (int k = 0; k < 3; ++k)
        if (m_.mesh.vertex(3 * f + k) == v) return 3 * f + k;
      return 3 * f;  // not reached: a frame point of a face is on that face
    };
    const Index ca = corner_of(p.a), cb = p.b == kInvalid ? ca : corner_of(p.b);
    const double t = p.b == kInvalid ? 0.0 : p.lambda;
    for (const auto* array : {&a_.uv_source, &a_.color_source, &a_.uv_target, &a_.color_target}) {
      if (array->empty()) continue;
      const std::size_t width = array->size() / m_.mesh.num_corners();
      for (std::size_t i = 0; i < width; ++i) {
        const double x = (*array)[ca * width + i], y = (*array)[cb * width + i];
        out.push_back(t == 0 ? x : (1 - t) * x + t * y);
      }
    }
    return out;
  }

private:
  const Metamesh& m_;
  const MetameshAttributes& a_;
  const std::array<std::vector<double>, 2>& normals_;
};

Eigen::Vector3d target_of(const Corner& c) { return {c[3], c[4], c[5]}; }

/// A mixed corner's normals made unit again.
void renormalize(Corner& c) {
  for (int end = 0; end < 2; ++end) {
    Eigen::Map<Eigen::Vector3d> n(&c[6 + 3 * end]);
    n = n.squaredNorm() > 0 ? n.normalized().eval() : Eigen::Vector3d(0, 0, 1);
  }
}

/// Hash of doubles by their bits (keys compare exactly).
struct BitsHash {
  std::size_t operator()(const std::vector<double>& values) const {
    std::size_t h = values.size();
    for (const double x : values) {
      std::uint64_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      h ^= std::hash<std::uint64_t>{}(bits) + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    }
    return h;
  }
};

/// Cuts triangles along the target's seams at t = 1. A metamesh face lies in one face of the
/// source but may cross the target's seams: its corners then lie in different charts of the
/// target. A triangle with corners in two charts is cut where its two edges from the lone corner
/// cross into the other chart (found by bisection at t = 1, from the edge's lexicographically
/// lower end, so the triangle across the edge finds the same point), into a triangle on one side
/// and two on the other; each side's new corners read their own chart there, with the same
/// positions and normals. Corners of a triangle in one chart read it again (they may have been
/// given another chart's values extended). Triangles touching three charts keep their values.
class SeamCutter {
public:
  explicit SeamCutter(const SurfaceCharts& charts) : charts_(charts) {}

  void cut(std::array<Corner, 3> t, std::vector<Corner>& out) const {
    std::array<std::vector<Index>, 3> sets;
    for (int k = 0; k < 3; ++k) sets[k] = charts_at(target_of(t[k]));
    const std::vector<Index> all = common(common(sets[0], sets[1]), sets[2]);
    if (!all.empty()) {  // one chart holds the whole triangle: the centroid's, or the lowest
      const Index centroid =
          all.size() == 1
              ? all[0]
              : charts_.chart_at((target_of(t[0]) + target_of(t[1]) + target_of(t[2])) / 3, &hint_);
      const Index chart = std::binary_search(all.begin(), all.end(), centroid) ? centroid : all.front();
      for (Corner& c : t) out.push_back(reread(c, chart));
      return;
    }
    // An edge is cut when its ends share no chart: a property of the edge alone, so the triangle
    // across it cuts it too, at the same point (no T-junction).
    std::array<std::optional<Corner>, 3> cut;  // on edge k -> k + 1
    int cuts = 0;
    // Never an edge of the source's cut loops: its twin, at the same place at t = 0 but elsewhere
    // at t = 1, would not be cut alike, and the start frame would crack where it welds.
    for (int k = 0; k < 3; ++k)
      if (common(sets[k], sets[(k + 1) % 3]).empty() &&
          !(t[k][kSeamFlag] == 1 && t[(k + 1) % 3][kSeamFlag] == 1))
        cut[k] = crossing(t[k], t[(k + 1) % 3]), ++cuts;
    auto emit = [&](const Corner& a, const Corner& b, const Corner& c, Index chart, const Corner& anchor) {
      // A cut at a corner (snapped there) leaves a piece with two equal corners: nothing to draw.
      auto same = [](const Corner& x, const Corner& y) {
        return std::equal(x.begin(), x.begin() + 6, y.begin());
      };
      if (same(a, b) || same(b, c) || same(c, a)) return;
      const Eigen::Vector3d at = target_of(anchor);
      for (const Corner* x : {&a, &b, &c}) out.push_back(reread(*x, chart, &at));
    };
    if (cuts == 0) {  // every two corners share a chart, no chart all three: left as carried
      for (Corner& c : t) out.push_back(std::move(c));
    } else if (cuts == 1) {
      int k = 0;
      while (!cut[k]) ++k;
      const Corner &a = t[k], &b = t[(k + 1) % 3], &c = t[(k + 2) % 3];
      emit(a, *cut[k], c, shared(sets[k], sets[(k + 2) % 3]), a);
      emit(*cut[k], b, c, shared(sets[(k + 1) % 3], sets[(k + 2) % 3]), b);
    } else if (cuts == 2) {
      int lone = 0;  // the corner both cut edges meet at
      while (!(cut[lone] && cut[(lone + 2) % 3])) ++lone;
      const Corner &l = t[lone], &m1 = t[(lone + 1) % 3], &m2 = t[(lone + 2) % 3];
      const Corner &p = *cut[lone], &q = *cut[(lone + 2) % 3];
      emit(l, p, q, sets[lone].front(), l);
      const Index y = shared(sets[(lone + 1) % 3], sets[(lone + 2) % 3]);
      emit(p, m1, m2, y, m1);
      emit(p, m2, q, y, m1);
    } else {  // three charts: a fan from the centroid, each corner's pieces in its own chart
      Corner g(t[0].size());
      for (std::size_t i = 0; i < g.size(); ++i) g[i] = (t[0][i] + t[1][i] + t[2][i]) / 3;
      g[kSeamFlag] = 0;
      renormalize(g);
      for (int k = 0; k < 3; ++k) {
        const Corner& a = t[k];
        const Index chart = sets[k].front();
        emit(a, *cut[k], g, chart, a);
        emit(*cut[(k + 2) % 3], a, g, chart, a);
      }
    }
  }

private:
  /// The lowest chart of both, else (an edge left uncut on a source seam) the lowest of the first.
  static Index shared(const std::vector<Index>& a, const std::vector<Index>& b) {
    const std::vector<Index> both = common(a, b);
    return both.empty() ? a.front() : both.front();
  }

  static std::vector<Index> common(const std::vector<Index>& a, const std::vector<Index>& b) {
    std::vector<Index> out;
    std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
    return out;
  }

  /// The charts at a point, remembered: a part's points are corners of several triangles.
  const std::vector<Index>& charts_at(const Eigen::Vector3d& p) const {
    const std::vector<double> key{p.x(), p.y(), p.z()};
    auto it = sets_.find(key);
    if (it == sets_.end()) it = sets_.emplace(key, charts_.charts_at(p, &hint_)).first;
    return it->second;
  }

  /// Corner c with the target's values of chart `chart` at its point (remembered per point and
  /// chart when no anchor is involved).
  Corner reread(const Corner& c, Index chart, const Eigen::Vector3d* anchor = nullptr) const {
    Corner out(c.begin(), c.end() - charts_.width());
    if (anchor) {
      charts_.values(chart, target_of(c), out, anchor, &hint_);
      return out;
    }
    const std::vector<double> key{c[3], c[4], c[5], double(chart)};
    auto it = values_.find(key);
    if (it == values_.end()) {
      std::vector<double> v;
      charts_.values(chart, target_of(c), v, nullptr, &hint_);
      it = values_.emplace(key, std::move(v)).first;
    }
    out.insert(out.end(), it->second.begin(), it->second.end());
    return out;
  }

  /// The point on edge a-b where the target's chart changes at t = 1: from the edge's lower end u
  /// (by position at t = 1, then at t = 0), where its chart (the lowest of u's charts that the other end
  /// is not in) stops holding the point. A function of the edge alone, so the triangle across it
  /// cuts it at the same point.
  Corner crossing(const Corner& a, const Corner& b) const {
    // Ordered by the position at t = 1 first: the two copies of an edge on one of the target's
    // cut loops meet at t = 1 (and weld there), and must be cut at the same point.
    const auto key = [](const Corner& c) { return std::tuple(c[3], c[4], c[5], c[0], c[1], c[2]); };
    const bool swap = key(b) < key(a);
    const Corner& u = swap ? b : a;
    const Corner& v = swap ? a : b;
    const Eigen::Vector3d tu = target_of(u), tv = target_of(v);
    const std::vector<Index> su = charts_at(tu), sv = charts_at(tv);
    std::vector<Index> only_u;
    std::set_difference(su.begin(), su.end(), sv.begin(), sv.end(), std::back_inserter(only_u));
    const Index from = only_u.empty() ? su.front() : only_u.front();
    double lo = 0, hi = 1;
    for (int i = 0; i < 40; ++i) {
      const double mid = 0.5 * (lo + hi);
      const std::vector<Index> at = charts_.charts_at((1 - mid) * tu + mid * tv, &hint_);
      (std::binary_search(at.begin(), at.end(), from) ? lo : hi) = mid;
    }
    // A crossing within 1e-6 of an end is that end (a corner on the seam, its charts named by
    // rounding): the pieces beside it vanish instead of becoming slivers that merge on welding.
    double s = 0.5 * (lo + hi);
    if (s < 1e-6) return u;
    if (s > 1 - 1e-6) return v;
    Corner out(u.size());
    for (std::size_t i = 0; i < u.size(); ++i) out[i] = (1 - s) * u[i] + s * v[i];
    out[kSeamFlag] = 0;
    renormalize(out);
    return out;
  }

  const SurfaceCharts& charts_;
  mutable Index hint_ = kInvalid;  // where the last search ended: the next point is near
  mutable std::unordered_map<std::vector<double>, std::vector<Index>, BitsHash> sets_;
  mutable std::unordered_map<std::vector<double>, std::vector<double>, BitsHash> values_;
};

/// A part with attributes from its triangles' corners: one vertex per distinct corner (positions,
/// normals and values all equal), numbered in the order the triangles first use it.
void build_with_attributes(MorphPart& out, const MetameshAttributes& attributes, const SurfaceCharts* charts,
                           std::span<const Index> triangles, std::span<const Index> faces,
                           const std::function<FramePoint(Index)>& point_of, const CornerMaker& maker) {
  std::vector<Corner> corners;
  corners.reserve(triangles.size());
  std::optional<SeamCutter> cutter;
  if (charts) cutter.emplace(*charts);
  for (std::size_t t = 0; t < triangles.size() / 3; ++t) {
    std::array<Corner, 3> c;
    for (int k = 0; k < 3; ++k) c[k] = maker.make(point_of(triangles[3 * t + k]), faces[t]);
    if (cutter)
      cutter->cut(std::move(c), corners);
    else
      for (Corner& x : c) corners.push_back(std::move(x));
  }
  std::unordered_map<Corner, Index, BitsHash> index;
  const std::size_t uv_s = attributes.uv_source.empty() ? 0 : 2,
                    color_s = attributes.color_source.empty() ? 0 : 4,
                    uv_t = attributes.uv_target.empty() ? 0 : 2,
                    color_t = attributes.color_target.empty() ? 0 : 4;
  for (const Corner& c : corners) {
    const auto [at, added] = index.emplace(c, Index(out.base.size() / 3));
    out.triangles.push_back(at->second);
    if (!added) continue;
    out.base.insert(out.base.end(), c.begin(), c.begin() + 3);
    out.target.insert(out.target.end(), c.begin() + 3, c.begin() + 6);
    out.base_normals.insert(out.base_normals.end(), c.begin() + 6, c.begin() + 9);
    out.target_normals.insert(out.target_normals.end(), c.begin() + 9, c.begin() + 12);
    auto from = c.begin() + kValues;
    out.uv_source.insert(out.uv_source.end(), from, from + uv_s);
    from += uv_s;
    out.color_base.insert(out.color_base.end(), from, from + color_s);
    from += color_s;
    out.uv_target.insert(out.uv_target.end(), from, from + uv_t);
    from += uv_t;
    out.color_target.insert(out.color_target.end(), from, from + color_t);
  }
  // Only the target has colours: from white (what COLOR_0 multiplies by when absent) to them.
  if (!out.color_target.empty() && attributes.color_source.empty())
    out.color_base.assign(out.color_target.size(), 1.0);
}

/// A part of whole metamesh faces with attributes.
void build_whole_faces(MorphPart& out, const Metamesh& metamesh, const MetameshAttributes& attributes,
                       const SurfaceCharts* charts, std::span<const Index> faces, const CornerMaker& maker) {
  std::vector<Index> corners;
  corners.reserve(3 * faces.size());
  for (const Index f : faces)
    for (int c = 0; c < 3; ++c) corners.push_back(metamesh.mesh.vertex(3 * f + c));
  build_with_attributes(
      out, attributes, charts, corners, faces,
      [](Index v) {
        return FramePoint{v, kInvalid, 0};
      },
      maker);
}

}  // namespace

MorphPart metamesh_part(const Metamesh& metamesh, const MetameshAttributes& attributes,
                        const SurfaceCharts* target_charts) {
  const auto normals = end_normals(metamesh);
  const CornerMaker maker(metamesh, attributes, normals);
  std::vector<Index> faces(metamesh.mesh.num_faces());
  std::iota(faces.begin(), faces.end(), Index(0));
  MorphPart part;
  build_whole_faces(part, metamesh, attributes, target_charts, faces, maker);
  return part;
}

MorphAnimation morph_animation(const Morph& morph, const Metamesh& metamesh, double duration,
                               const std::string& name, const MetameshAttributes* attributes,
                               const SurfaceCharts* target_charts) {
  MorphAnimation animation;
  animation.name = name;
  const auto normals = end_normals(metamesh);
  if (attributes && !attributes->empty()) {
    const CornerMaker maker(metamesh, *attributes, normals);
    build_whole_faces(animation.fixed, metamesh, *attributes, target_charts, morph.fixed_faces, maker);
    animation.parts.resize(morph.parts.size());
    tbb::parallel_for(std::size_t(0), morph.parts.size(), [&](std::size_t i) {
      const FramePart& part = morph.parts[i];
      MorphPart& out = animation.parts[i];
      build_with_attributes(
          out, *attributes, target_charts, part.triangles, part.face, [&](Index p) { return part.points[p]; },
          maker);
      out.first = part.first;
      out.last = part.last;
    });
  } else {
    PartBuilder builder(animation.fixed, metamesh, normals);
    std::vector<Index> index(metamesh.mesh.num_vertices(), kInvalid);
    for (const Index f : morph.fixed_faces)
      for (int c = 0; c < 3; ++c) {
        const Index v = metamesh.mesh.vertex(3 * f + c);
        if (index[v] == kInvalid) index[v] = builder.add({v, kInvalid, 0});
        animation.fixed.triangles.push_back(index[v]);
      }
    animation.parts.resize(morph.parts.size());
    tbb::parallel_for(std::size_t(0), morph.parts.size(), [&](std::size_t i) {
      const FramePart& part = morph.parts[i];
      MorphPart& out = animation.parts[i];
      PartBuilder builder(out, metamesh, normals);
      for (const FramePoint& p : part.points) builder.add(p);
      out.triangles = part.triangles;
      out.first = part.first;
      out.last = part.last;
    });
  }
  const std::size_t n = morph.times.size();
  for (std::size_t k = 0; k < n; ++k) {
    animation.times.push_back(morph.times[k] * duration);
    animation.weights.push_back(morph.times[k]);
  }
  return animation;
}

}  // namespace genusmap::io
