#include "morph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "geometry.h"
#include "mesh_validation.h"
#include "parallel_tasks.h"
#include "spatial_index.h"
#include "weld.h"

namespace genusmap {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// What psi must be at each end per vertex: 0 on that end's cut loops, -1 inside its scaffold
/// disks, +1 on its surface.
std::array<std::vector<signed char>, 2> end_signs(const Metamesh& m) {
  const Index nv = m.mesh.num_vertices();
  std::array<std::vector<signed char>, 2> sign;
  for (int end = 0; end < 2; ++end) {
    const auto& scaffold = end ? m.target_scaffold_face : m.source_scaffold_face;
    const auto& twin = end ? m.target_twin : m.source_twin;
    std::vector<Index> inside(nv, 0), all(nv, 0);
    for (Index c = 0; c < m.mesh.num_corners(); ++c) {
      ++all[m.mesh.vertex(c)];
      inside[m.mesh.vertex(c)] += scaffold[Mesh::face(c)];
    }
    sign[end].resize(nv);
    for (Index v = 0; v < nv; ++v)
      sign[end][v] = twin[v] != kInvalid || (inside[v] != 0 && inside[v] != all[v]) ? 0 : inside[v] ? -1 : 1;
  }
  return sign;
}

/// A point where psi's sign at one end is prescribed.
struct CheckPoint {
  Index patch;
  Eigen::Vector2d uv;
  int end;
  signed char sign;
};

Eigen::Vector2d face_centroid_uv(const Metamesh& m, Index f) {
  const Index patch = m.partition.face_patch[f];
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int k = 0; k < 3; ++k) c += metamesh_uv(m, m.mesh.vertex(3 * f + k), patch);
  return c / 3;
}

/// Frame points of one part, each stored once: a metamesh vertex by its index, an edge point by its
/// edge (a keyframe cuts an edge at one point).
class PointIndex {
public:
  void add_triangle(FramePart& part, const std::array<FramePoint, 3>& corners, Index face) {
    for (const FramePoint& p : corners) {
      const std::uint64_t key = std::uint64_t{p.a} << 32 | (p.b == kInvalid ? p.a : p.b);
      const auto [it, inserted] = index_.try_emplace(key, Index(part.points.size()));
      if (inserted) part.points.push_back(p);
      part.triangles.push_back(it->second);
    }
    part.face.push_back(face);
  }

private:
  std::unordered_map<std::uint64_t, Index> index_;
};

/// Check points: every vertex off the loops at each end, and the centroid of every face whose
/// corners are all on that end's loops (the vertices say nothing about it).
std::vector<CheckPoint> check_points(const Metamesh& m, const std::array<std::vector<signed char>, 2>& sign,
                                     const std::vector<PatchImplicit*>& of_patch) {
  const Index nv = m.mesh.num_vertices(), nf = m.mesh.num_faces();
  std::vector<CheckPoint> checks;
  for (int end = 0; end < 2; ++end) {
    for (Index v = 0; v < nv; ++v)
      if (sign[end][v] != 0 && of_patch[m.vertex_patch[v]])
        checks.push_back({m.vertex_patch[v], m.vertex_uv[v], end, sign[end][v]});
    const auto& scaffold = end ? m.target_scaffold_face : m.source_scaffold_face;
    for (Index f = 0; f < nf; ++f)
      if (sign[end][m.mesh.vertex(3 * f)] == 0 && sign[end][m.mesh.vertex(3 * f + 1)] == 0 &&
          sign[end][m.mesh.vertex(3 * f + 2)] == 0 && of_patch[m.partition.face_patch[f]])
        checks.push_back({m.partition.face_patch[f], face_centroid_uv(m, f), end,
                          static_cast<signed char>(scaffold[f] ? -1 : 1)});
  }
  return checks;
}

/// Fitting psi to the end signs: solve, find the check points of the wrong sign, constrain the
/// worst of them, again. After a pass over every check point only those close to the zero set (or
/// wrong) are watched while constraints are added; when they are all right, every point is checked
/// again. A check point's value is cached per version of its patch's function.
class SignFit {
public:
  SignFit(Morph& morph, const std::vector<CheckPoint>& checks, const std::vector<PatchImplicit*>& of_patch)
      : morph_(morph),
        checks_(checks),
        of_patch_(of_patch),
        dirty_(morph.implicits.size(), 1),
        implicit_of_patch_(of_patch.size(), 0),
        value_(checks.size()),
        version_(morph.implicits.size(), 0),
        seen_(checks.size(), -1),
        all_(checks.size()) {
    for (std::size_t i = 0; i < morph_.implicits.size(); ++i)
      implicit_of_patch_[morph_.implicits[i].patch] = i;
    for (std::size_t i = 0; i < checks_.size(); ++i) all_[i] = i;
  }

  /// The fit rounds; sets morph.fit_rounds, morph.fitted_constraints and the last round's
  /// morph.sign_mismatches.
  void run(const MorphOptions& options) {
    bool full = true;
    for (int round = 0;; ++round) {
      detail::run_tasks(morph_.implicits.size(), [&](std::size_t i) {
        if (dirty_[i]) solve_implicit(morph_.implicits[i]), ++version_[i];
      });
      morph_.fit_rounds = round + 1;
      const std::vector<std::size_t>& set = full ? all_ : watch_;
      evaluate(set);
      std::vector<std::vector<std::size_t>> wrong(of_patch_.size());
      std::size_t mismatches = 0;
      for (const std::size_t i : set)
        if (checks_[i].sign * value_[i] <= 0) {
          wrong[checks_[i].patch].push_back(i);
          ++mismatches;
        }
      morph_.sign_mismatches = mismatches;
      if (mismatches == 0 && full) break;
      if (mismatches == 0) {  // the watched points are right: check them all
        full = true;
        std::fill(dirty_.begin(), dirty_.end(), 0);
        continue;
      }
      if (round + 1 >= options.max_fit_rounds) break;
      if (full) {
        watch_.clear();
        for (const std::size_t i : all_)
          if (checks_[i].sign * value_[i] < kWatchMargin) watch_.push_back(i);
        full = false;
      }
      if (!add_constraints(wrong, options)) break;  // nothing new to add
    }
  }

  /// What is left wrong, over every check point.
  std::size_t final_mismatches() {
    evaluate(all_);
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < checks_.size(); ++i) mismatches += checks_[i].sign * value_[i] <= 0;
    return mismatches;
  }

private:
  static constexpr double kWatchMargin = 0.3;

  /// Values of the check points in `set` whose function changed since they were last evaluated.
  void evaluate(const std::vector<std::size_t>& set) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, set.size(), 256), [&](const auto& r) {
      for (std::size_t x = r.begin(); x != r.end(); ++x) {
        const std::size_t i = set[x];
        const std::size_t f = implicit_of_patch_[checks_[i].patch];
        if (seen_[i] == version_[f]) continue;  // its function has not changed since
        value_[i] = (*of_patch_[checks_[i].patch])(checks_[i].uv, checks_[i].end);
        seen_[i] = version_[f];
      }
    });
  }

  /// Per patch, up to options.fit_batch of its wrong points, worst first and spaced apart, become
  /// constraints. Returns false when none was added.
  bool add_constraints(std::vector<std::vector<std::size_t>>& wrong, const MorphOptions& options) {
    std::fill(dirty_.begin(), dirty_.end(), 0);
    for (std::size_t i = 0; i < morph_.implicits.size(); ++i) {
      PatchImplicit& f = morph_.implicits[i];
      auto& list = wrong[f.patch];
      std::stable_sort(list.begin(), list.end(), [&](std::size_t x, std::size_t y) {
        return -checks_[x].sign * value_[x] > -checks_[y].sign * value_[y];
      });
      std::vector<std::size_t> picked;
      const double spacing = 0.02 * f.time_scale;
      for (std::size_t x : list) {
        if (picked.size() >= options.fit_batch) break;
        bool near = false;
        for (std::size_t y : picked)
          if (checks_[y].end == checks_[x].end && (checks_[y].uv - checks_[x].uv).norm() < spacing)
            near = true;
        if (near) continue;
        if (f.add(checks_[x].uv, checks_[x].end * f.time_scale, checks_[x].sign)) {
          picked.push_back(x);
          dirty_[i] = 1;
          ++morph_.fitted_constraints;
        }
      }
    }
    return std::find(dirty_.begin(), dirty_.end(), 1) != dirty_.end();
  }

  Morph& morph_;
  const std::vector<CheckPoint>& checks_;
  const std::vector<PatchImplicit*>& of_patch_;
  std::vector<char> dirty_;  // per implicit: to be solved again
  std::vector<std::size_t> implicit_of_patch_;
  std::vector<double> value_;        // per check point: psi, as of version seen_
  std::vector<int> version_, seen_;  // solves per implicit; per check point the one evaluated
  std::vector<std::size_t> all_, watch_;
};

/// psi of vertex v at time s, the ends as prescribed: on an end's loops zero and, should the fit
/// have left a wrong sign there, that sign (a tiny value of it); elsewhere the function's value.
double end_psi(const Metamesh& m, const std::array<std::vector<signed char>, 2>& sign,
               const std::vector<PatchImplicit*>& of_patch, Index v, double s) {
  const PatchImplicit* f = of_patch[m.vertex_patch[v]];
  if (s == 0 || s == 1) {
    const signed char want = sign[s == 0 ? 0 : 1][v];
    if (want == 0) return 0.0;
    const double x = f ? (*f)(m.vertex_uv[v], s) : 1.0;
    return x * want > 0 ? x : want * 1e-6;
  }
  return f ? (*f)(m.vertex_uv[v], s) : 1.0;
}

/// Vertices whose psi is positive at every time without evaluating it at every keyframe.
std::vector<char> certain_vertices(const Metamesh& m, const std::array<std::vector<signed char>, 2>& sign,
                                   const std::vector<PatchImplicit*>& of_patch) {
  const Index nv = m.mesh.num_vertices();
  std::vector<char> certain(nv, 0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, 512), [&](const auto& r) {
    for (Index v = r.begin(); v != r.end(); ++v) {
      const PatchImplicit* f = of_patch[m.vertex_patch[v]];
      if (!f) {
        certain[v] = 1;
        continue;
      }
      if (sign[0][v] != 1 || sign[1][v] != 1) continue;
      certain[v] = (*f)(m.vertex_uv[v], 0) > f->drift_bound(m.vertex_uv[v]);
    }
  });
  return certain;
}

/// psi at every keyframe for the vertices of faces with an uncertain corner (row[v] * n + k);
/// every other vertex is positive throughout.
struct KeyframeValues {
  int n = 0;
  std::vector<Index> row;
  std::vector<double> values;

  double at(Index v, int k) const { return row[v] == kInvalid ? 1.0 : values[std::size_t(row[v]) * n + k]; }
};

KeyframeValues keyframe_values(const Metamesh& m, const std::array<std::vector<signed char>, 2>& sign,
                               const std::vector<PatchImplicit*>& of_patch,
                               const std::vector<double>& times) {
  const Index nv = m.mesh.num_vertices(), nf = m.mesh.num_faces();
  const std::vector<char> certain = certain_vertices(m, sign, of_patch);
  const int n = int(times.size());
  KeyframeValues out;
  out.n = n;
  std::vector<Index>& row = out.row;
  row.assign(nv, kInvalid);
  std::vector<Index> evaluated;
  for (Index f = 0; f < nf; ++f) {
    bool open = false;
    for (int k = 0; k < 3; ++k) open |= !certain[m.mesh.vertex(3 * f + k)];
    if (!open) continue;
    for (int k = 0; k < 3; ++k)
      if (const Index v = m.mesh.vertex(3 * f + k); row[v] == kInvalid) {
        row[v] = Index(evaluated.size());
        evaluated.push_back(v);
      }
  }
  std::vector<double>& values = out.values;
  values.resize(evaluated.size() * std::size_t(n));
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, evaluated.size(), 64), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Index v = evaluated[i];
      double* row_values = &values[i * n];
      if (const PatchImplicit* f = of_patch[m.vertex_patch[v]])
        f->evaluate(m.vertex_uv[v], times, {row_values, std::size_t(n)});
      else
        std::fill_n(row_values, n, 1.0);
      row_values[0] = end_psi(m, sign, of_patch, v, 0.0);  // the ends as prescribed
      row_values[n - 1] = end_psi(m, sign, of_patch, v, 1.0);
    }
  });
  return out;
}

/// A vertex whose value is a tiny fraction of a neighbour's of the other sign is put on the zero
/// set: the edge's cut point would lie within kSnap of the edge's length from it (a sliver, and
/// a point that merges with the vertex in float precision). Cut points then stay in
/// [kSnap, 1 - kSnap] of every edge, the same from both of its faces.
void snap_to_zero_set(const Metamesh& m, KeyframeValues& keyframes) {
  constexpr double kSnap = 1e-3;
  const int n = keyframes.n;
  const std::vector<Index>& row = keyframes.row;
  std::vector<double>& values = keyframes.values;
  std::vector<char> snap(values.size(), 0);
  for (Index c = 0; c < m.mesh.num_corners(); ++c) {
    const Index a = m.mesh.vertex(Mesh::next(c)), b = m.mesh.vertex(Mesh::prev(c));
    if (row[a] == kInvalid || row[b] == kInvalid) continue;
    for (int k = 0; k < n; ++k) {
      const double fa = values[std::size_t(row[a]) * n + k], fb = values[std::size_t(row[b]) * n + k];
      if ((fa > 0 && fb < 0) || (fa < 0 && fb > 0))
        if (std::abs(fa) < kSnap * (std::abs(fa) + std::abs(fb))) snap[std::size_t(row[a]) * n + k] = 1;
    }
  }
  for (std::size_t i = 0; i < values.size(); ++i)
    if (snap[i]) values[i] = 0;
}

/// morph.fixed_face and morph.fixed_faces: faces whole at every keyframe. Returns the others that
/// are ever shown, ascending. A landmark tunnel's disks are never shown: the tunnel is open at
/// every keyframe.
std::vector<Index> mark_fixed_faces(const Metamesh& m, const KeyframeValues& keyframes, Morph& morph) {
  const Index nf = m.mesh.num_faces();
  const int n = keyframes.n;
  auto tunnel_face = [&](Index f) { return m.partition.is_tunnel_patch(m.partition.face_patch[f]); };
  morph.fixed_face.assign(nf, 1);
  for (Index f = 0; f < nf; ++f) {
    if (tunnel_face(f)) morph.fixed_face[f] = 0;
    for (int c = 0; c < 3 && morph.fixed_face[f]; ++c)
      for (int k = 0; k < n; ++k)
        if (!(keyframes.at(m.mesh.vertex(3 * f + c), k) > 0)) {
          morph.fixed_face[f] = 0;
          break;
        }
    if (morph.fixed_face[f]) morph.fixed_faces.push_back(f);
  }
  std::vector<Index> open_faces;
  for (Index f = 0; f < nf; ++f)
    if (!morph.fixed_face[f] && !tunnel_face(f)) open_faces.push_back(f);
  return open_faces;
}

/// What a face is at one keyframe.
enum FaceState : char { kHidden, kWhole, kCut };

/// Marching triangles on face f at keyframe k (time s): hidden, whole, or cut, the part where
/// psi >= 0 then added to `part` as a fan of triangles.
FaceState march_face(const Metamesh& m, const std::vector<PatchImplicit*>& of_patch,
                     const KeyframeValues& keyframes, int k, double s, Index f, PointIndex& index,
                     FramePart& part) {
  std::array<Index, 3> v;
  std::array<double, 3> x;
  for (int c = 0; c < 3; ++c) {
    v[c] = m.mesh.vertex(3 * f + c);
    x[c] = keyframes.at(v[c], k);
  }
  if (x[0] == 0 && x[1] == 0 && x[2] == 0) {
    // On the zero set throughout (only at an end): the face's own centre decides.
    const PatchImplicit* g = of_patch[m.partition.face_patch[f]];
    double centre = g ? (*g)(face_centroid_uv(m, f), s) : 1.0;
    if (s == 0 || s == 1) centre = (s == 0 ? m.source_scaffold_face[f] : m.target_scaffold_face[f]) ? -1 : 1;
    return centre < 0 ? kHidden : kWhole;
  }
  if (x[0] >= 0 && x[1] >= 0 && x[2] >= 0) return kWhole;
  // The polygon where psi >= 0: corners with x >= 0 and the crossings of sign changes.
  std::array<FramePoint, 4> poly;
  int size = 0;
  for (int c = 0; c < 3; ++c) {
    const int d = (c + 1) % 3;
    if (x[c] >= 0) poly[size++] = {v[c], kInvalid, 0};
    if ((x[c] > 0 && x[d] < 0) || (x[c] < 0 && x[d] > 0)) {
      const bool forward = v[c] < v[d];  // the edge's point from its lower vertex: the same in both faces
      const Index a = forward ? v[c] : v[d], b = forward ? v[d] : v[c];
      const double fa = forward ? x[c] : x[d], fb = forward ? x[d] : x[c];
      poly[size++] = {a, b, fa / (fa - fb)};
    }
  }
  if (size < 3) return kHidden;  // only a corner or an edge is left
  for (int j = 1; j + 1 < size; ++j) index.add_triangle(part, {poly[0], poly[j], poly[j + 1]}, f);
  return kCut;
}

/// Marching triangles per keyframe over the faces that are not whole throughout: state[k][i] for
/// open face i at keyframe k, and per keyframe the part of its cut faces.
struct Marching {
  std::vector<std::vector<char>> state;
  std::vector<FramePart> cut;
};

Marching march_keyframes(const Metamesh& m, const std::vector<PatchImplicit*>& of_patch,
                         const KeyframeValues& keyframes, const std::vector<double>& times,
                         const std::vector<Index>& open_faces) {
  const int n = keyframes.n;
  Marching out;
  out.state.assign(n, std::vector<char>(open_faces.size(), kHidden));
  out.cut.resize(n);
  tbb::parallel_for(0, n, [&](int k) {
    FramePart& part = out.cut[k];
    part.first = part.last = std::size_t(k);
    PointIndex index;
    for (std::size_t i = 0; i < open_faces.size(); ++i)
      out.state[k][i] = march_face(m, of_patch, keyframes, k, times[k], open_faces[i], index, part);
  });
  return out;
}

/// Whole faces over a run of keyframes go into the part shown over that run (one copy instead of
/// one per keyframe); a keyframe's cut faces into the part of that keyframe alone. morph.parts by
/// (first, last).
void collect_parts(const Metamesh& m, const std::vector<Index>& open_faces, const Marching& marching,
                   Morph& morph) {
  const int n = int(marching.state.size());
  const auto& state = marching.state;
  const auto& cut = marching.cut;
  std::map<std::pair<std::size_t, std::size_t>, std::pair<FramePart, PointIndex>> runs;
  auto part_of = [&](std::size_t first, std::size_t last) -> std::pair<FramePart, PointIndex>& {
    auto& entry = runs[{first, last}];
    entry.first.first = first;
    entry.first.last = last;
    return entry;
  };
  for (std::size_t i = 0; i < open_faces.size(); ++i) {
    const Index f = open_faces[i];
    const std::array<FramePoint, 3> corners = {FramePoint{m.mesh.vertex(3 * f), kInvalid, 0},
                                               FramePoint{m.mesh.vertex(3 * f + 1), kInvalid, 0},
                                               FramePoint{m.mesh.vertex(3 * f + 2), kInvalid, 0}};
    for (int k = 0; k < n;) {
      if (state[k][i] != kWhole) {
        ++k;
        continue;
      }
      int last = k;
      while (last + 1 < n && state[last + 1][i] == kWhole) ++last;
      auto& [part, index] = part_of(std::size_t(k), std::size_t(last));
      index.add_triangle(part, corners, f);
      k = last + 1;
    }
  }
  for (int k = 0; k < n; ++k) {
    if (cut[k].triangles.empty()) continue;
    auto& [part, index] = part_of(std::size_t(k), std::size_t(k));
    for (std::size_t t = 0; t < cut[k].face.size(); ++t)
      index.add_triangle(part,
                         {cut[k].points[cut[k].triangles[3 * t]], cut[k].points[cut[k].triangles[3 * t + 1]],
                          cut[k].points[cut[k].triangles[3 * t + 2]]},
                         cut[k].face[t]);
  }
  for (auto& [interval, entry] : runs) morph.parts.push_back(std::move(entry.first));
}

}  // namespace

Eigen::Vector3d point_at(const Metamesh& m, const FramePoint& p, double s) {
  auto source = [&](Index v) { return m.mesh.position(v); };
  auto target = [&](Index v) {
    const double* t = &m.target[3 * std::size_t(v)];
    return Eigen::Vector3d(t[0], t[1], t[2]);
  };
  // Each end exactly (s = 0: the source's bits, s = 1: the target's), linear in between.
  Eigen::Vector3d q0 = source(p.a), q1 = target(p.a);
  if (p.b != kInvalid) {
    q0 = (1 - p.lambda) * q0 + p.lambda * source(p.b);
    q1 = (1 - p.lambda) * q1 + p.lambda * target(p.b);
  }
  if (s == 0) return q0;
  if (s == 1) return q1;
  return (1 - s) * q0 + s * q1;
}

Morph build_morph(const CrossParameterization& map, const MorphOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Metamesh& m = map.metamesh;
  Morph morph;
  morph.implicits = seed_patch_implicits(map.source, map.target, options.implicit);
  for (const auto& f : morph.implicits) morph.seed_constraints += f.constraints.size();
  std::vector<PatchImplicit*> of_patch(m.partition.patches.size(), nullptr);
  for (auto& f : morph.implicits) of_patch[f.patch] = &f;
  const auto sign = end_signs(m);

  const std::vector<CheckPoint> checks = check_points(m, sign, of_patch);
  SignFit fit(morph, checks, of_patch);
  fit.run(options);
  morph.sign_mismatches = fit.final_mismatches();
  morph.seconds.fit = seconds_since(start);
  const auto frames_start = std::chrono::steady_clock::now();

  const int n = std::max(2, options.frames);
  morph.times.resize(n);
  for (int k = 0; k < n; ++k) morph.times[k] = double(k) / (n - 1);
  KeyframeValues keyframes = keyframe_values(m, sign, of_patch, morph.times);
  snap_to_zero_set(m, keyframes);
  const std::vector<Index> open_faces = mark_fixed_faces(m, keyframes, morph);
  const Marching marching = march_keyframes(m, of_patch, keyframes, morph.times, open_faces);
  collect_parts(m, open_faces, marching, morph);
  morph.seconds.frames = seconds_since(frames_start);
  return morph;
}

FrameSurface frame_surface(const Morph& morph, const Metamesh& m, std::size_t keyframe) {
  FrameSurface out;
  const double s = morph.times[keyframe];
  std::vector<Index> index(m.mesh.num_vertices(), kInvalid);
  auto add = [&](const Eigen::Vector3d& p) {
    out.positions.insert(out.positions.end(), {p.x(), p.y(), p.z()});
    return Index(out.positions.size() / 3 - 1);
  };
  for (const Index f : morph.fixed_faces)
    for (int c = 0; c < 3; ++c) {
      const Index v = m.mesh.vertex(3 * f + c);
      if (index[v] == kInvalid) index[v] = add(point_at(m, {v, kInvalid, 0}, s));
      out.triangles.push_back(index[v]);
    }
  std::unordered_map<std::uint64_t, Index> edge_point;
  for (const FramePart& part : morph.parts) {
    if (keyframe < part.first || keyframe > part.last) continue;
    std::vector<Index> local(part.points.size());
    for (std::size_t i = 0; i < part.points.size(); ++i) {
      const FramePoint& p = part.points[i];
      if (p.b == kInvalid) {
        if (index[p.a] == kInvalid) index[p.a] = add(point_at(m, p, s));
        local[i] = index[p.a];
      } else {
        const auto [it, inserted] = edge_point.try_emplace(std::uint64_t{p.a} << 32 | p.b, 0);
        if (inserted) it->second = add(point_at(m, p, s));
        local[i] = it->second;
      }
    }
    for (const Index t : part.triangles) out.triangles.push_back(local[t]);
  }
  weld_exact_duplicates(out.positions, out.triangles, true);
  remove_unreferenced_vertices(out.positions, out.triangles);
  return out;
}

std::array<std::vector<double>, 2> end_normals(const Metamesh& m) {
  const Index nv = m.mesh.num_vertices(), nf = m.mesh.num_faces();
  std::array<std::vector<double>, 2> out;
  for (int end = 0; end < 2; ++end) {
    const auto& scaffold = end ? m.target_scaffold_face : m.source_scaffold_face;
    const auto& twin = end ? m.target_twin : m.source_twin;
    auto position = [&](Index v) {
      return end ? Eigen::Vector3d(m.target[3 * std::size_t(v)], m.target[3 * std::size_t(v) + 1],
                                   m.target[3 * std::size_t(v) + 2])
                 : m.mesh.position(v);
    };
    std::vector<Eigen::Vector3d> surface(nv, Eigen::Vector3d::Zero()), all(nv, Eigen::Vector3d::Zero());
    for (Index f = 0; f < nf; ++f) {
      const Index a = m.mesh.vertex(3 * f), b = m.mesh.vertex(3 * f + 1), c = m.mesh.vertex(3 * f + 2);
      const Eigen::Vector3d n = (position(b) - position(a)).cross(position(c) - position(a));  // 2 x area
      for (const Index v : {a, b, c}) {
        all[v] += n;
        if (!scaffold[f]) surface[v] += n;
      }
    }
    out[end].resize(3 * std::size_t(nv));
    for (Index v = 0; v < nv; ++v) {
      Eigen::Vector3d n = surface[v];
      if (twin[v] != kInvalid) n += surface[twin[v]];
      if (n.squaredNorm() == 0) n = all[v];
      n = n.squaredNorm() > 0 ? n.normalized() : Eigen::Vector3d(0, 0, 1);
      for (int k = 0; k < 3; ++k) out[end][3 * std::size_t(v) + k] = n[k];
    }
  }
  return out;
}

MorphChecks check_morph(const Morph& morph, const Metamesh& metamesh, const Mesh& source,
                        const Mesh& target) {
  MorphChecks checks;
  const std::size_t n = morph.times.size();
  // The keyframes in between need only their edge counts (count_edge_kinds: validate_mesh's
  // definitions); the ends get the whole report.
  std::vector<EdgeKinds> edges(n);
  auto measure = [&](std::size_t k, const Mesh& input) {
    const FrameSurface frame = frame_surface(morph, metamesh, k);
    return measure_end(Mesh(frame.positions, frame.triangles), input);
  };
  detail::invoke_both(
      [&] {
        tbb::parallel_for(std::size_t(1), std::max<std::size_t>(n, 2) - 1, [&](std::size_t k) {
          const FrameSurface frame = frame_surface(morph, metamesh, k);
          edges[k] = count_edge_kinds(frame.triangles, Index(frame.positions.size() / 3));
        });
      },
      [&] {
        // A single keyframe is both ends.
        detail::invoke_both([&] { checks.start = measure(0, source); },
                            [&] { checks.end = measure(n - 1, target); });
      });
  edges.front().nonmanifold_edges = checks.start.topology.nonmanifold_edges;
  edges.back().nonmanifold_edges = checks.end.topology.nonmanifold_edges;
  for (std::size_t k = 0; k < n; ++k) {
    checks.nonmanifold_edges += edges[k].nonmanifold_edges;
    if (k != 0 && k + 1 != n) checks.boundary_edges += edges[k].boundary_edges;
  }
  checks.start_genus = checks.start.genus;
  checks.end_genus = checks.end.genus;
  checks.start_closed = checks.start.topology.closed();
  checks.end_closed = checks.end.topology.closed();
  checks.start_distance = checks.start.distance();
  checks.end_distance = checks.end.distance();
  return checks;
}

}  // namespace genusmap
