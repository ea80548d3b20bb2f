#include "implicit_morph.h"

#include <cmath>
#include <memory>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/LU>

#include "errors.h"

namespace genusmap {

namespace {

/// One scaffold disk seen in its patch's domain.
struct DomainLoop {
  Index patch = kInvalid;
  Eigen::Vector2d centre{0, 0};
  double radius = 0;
  std::vector<Eigen::Vector2d> boundary;
};

std::vector<DomainLoop> domain_loops(const ParameterizedMesh& m) {
  std::vector<DomainLoop> loops;
  for (const ScaffoldPatch& disk : m.reduction.patches) {
    if (disk.landmark) continue;  // a landmark tunnel stays open: no implicit function closes it
    DomainLoop loop;
    loop.patch = m.partition.face_patch[disk.first_face];
    loop.centre = domain_uv(m.partition, m.embedding, disk.centre, loop.patch);
    for (Index v : disk.boundary) {
      loop.boundary.push_back(domain_uv(m.partition, m.embedding, v, loop.patch));
      loop.radius = std::max(loop.radius, (loop.boundary.back() - loop.centre).norm());
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

Eigen::Vector3d at(const Eigen::Vector2d& uv, double t) { return {uv.x(), uv.y(), t}; }

}  // namespace

bool PatchImplicit::add(const Eigen::Vector2d& uv, double t, double value) {
  const Eigen::Vector3d x = at(uv, t);
  for (const auto& c : constraints)
    if ((c.point - x).norm() < 1e-12) return false;  // coincident: keep the first
  constraints.push_back({x, value});
  return true;
}

double PatchImplicit::drift_bound(const Eigen::Vector2d& uv) const {
  // d/ds |x(s) - c| = T (sT - c_t) / |x(s) - c|, at most T min(1, T / r) for a constraint at
  // planar distance r (c_t is 0 or T, so |sT - c_t| <= T).
  double slope = std::abs(affine[3]);
  const std::size_t n = centre_u.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double du = uv.x() - centre_u[j], dv = uv.y() - centre_v[j];
    const double r = std::sqrt(du * du + dv * dv);
    slope += std::abs(weight[j]) * (r > time_scale ? time_scale / r : 1.0);
  }
  return slope * time_scale;
}

double PatchImplicit::operator()(const Eigen::Vector2d& uv, double s) const {
  double psi = 0;
  evaluate(uv, {&s, 1}, {&psi, 1});
  return psi;
}

namespace {

/// sum_j w_j sqrt((u - cu_j)^2 + (v - cv_j)^2 + (t_i - ct_j)^2) for each time t_i: structure of
/// arrays and the planar distances once, so the loops over constraints vectorise; compiled for
/// AVX2 as well, chosen at run time where the processor has it.
__attribute__((target_clones("avx2", "default"))) void radial_sums(const double* cu, const double* cv,
                                                                   const double* ct, const double* w,
                                                                   std::size_t n, double u, double v,
                                                                   const double* t, std::size_t times,
                                                                   double* out, double* r2) {
  for (std::size_t j = 0; j < n; ++j) {
    const double du = u - cu[j], dv = v - cv[j];
    r2[j] = du * du + dv * dv;
  }
  if (times == 1) {
    // One time: four partial sums (a fixed order, so the same bits on every run) vectorise.
    double sum[4] = {0, 0, 0, 0};
    std::size_t j = 0;
    for (; j + 4 <= n; j += 4)
      for (std::size_t l = 0; l < 4; ++l) {
        const double dt = t[0] - ct[j + l];
        sum[l] += w[j + l] * std::sqrt(r2[j + l] + dt * dt);
      }
    for (; j < n; ++j) {
      const double dt = t[0] - ct[j];
      sum[0] += w[j] * std::sqrt(r2[j] + dt * dt);
    }
    out[0] = (sum[0] + sum[1]) + (sum[2] + sum[3]);
    return;
  }
  // Many times: one accumulator per time, constraints in order; the loop over times vectorises.
  for (std::size_t i = 0; i < times; ++i) out[i] = 0;
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t i = 0; i < times; ++i) {
      const double dt = t[i] - ct[j];
      out[i] += w[j] * std::sqrt(r2[j] + dt * dt);
    }
}

}  // namespace

void PatchImplicit::evaluate(const Eigen::Vector2d& uv, std::span<const double> s,
                             std::span<double> out) const {
  const std::size_t n = centre_u.size();
  thread_local std::vector<double> r2, t;
  r2.resize(n);
  t.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) t[i] = s[i] * time_scale;
  radial_sums(centre_u.data(), centre_v.data(), centre_t.data(), weight.data(), n, uv.x(), uv.y(), t.data(),
              s.size(), out.data(), r2.data());
  for (std::size_t i = 0; i < s.size(); ++i)
    out[i] += affine[0] + affine[1] * uv.x() + affine[2] * uv.y() + affine[3] * t[i];
}

std::vector<PatchImplicit> seed_patch_implicits(const ParameterizedMesh& source,
                                                const ParameterizedMesh& target,
                                                const ImplicitOptions& options) {
  const std::vector<DomainLoop> loops[2] = {domain_loops(source), domain_loops(target)};
  std::vector<PatchImplicit> out;
  for (Index p = 0; p < source.partition.patches.size(); ++p) {
    PatchImplicit f;
    f.patch = p;
    for (const auto& mesh_loops : loops)
      for (const DomainLoop& loop : mesh_loops)
        if (loop.patch == p) f.time_scale = std::max(f.time_scale, loop.radius);
    if (f.time_scale == 0) continue;  // no loop of either mesh in this patch
    f.time_scale *= options.time_scale;
    const double plane[2] = {0.0, f.time_scale};
    const std::size_t corners = source.partition.patches[p].corners.size();
    for (double t : plane)
      for (std::size_t k = 0; k < corners; ++k) f.add(patch_boundary_point(corners, k, 0), t, 1.0);
    for (int mesh = 0; mesh < 2; ++mesh)
      for (const DomainLoop& loop : loops[mesh]) {
        if (loop.patch != p) continue;
        const std::size_t n = loop.boundary.size();
        const std::size_t stride =
            std::max<std::size_t>(1, (n + options.loop_samples - 1) / options.loop_samples);
        for (std::size_t j = 0; j < n; j += stride) f.add(loop.boundary[j], plane[mesh], 0.0);
        f.add(loop.centre, plane[mesh], -1.0);
        for (const Eigen::Vector2d& offset :
             {Eigen::Vector2d(1, 0), Eigen::Vector2d(-1, 0), Eigen::Vector2d(0, 1), Eigen::Vector2d(0, -1)}) {
          const Eigen::Vector2d q = loop.centre + 1.5 * loop.radius * offset;
          bool conflict = q.norm() >= 1.0;
          for (const DomainLoop& other : loops[mesh])
            if (&other != &loop && other.patch == p && (q - other.centre).norm() < 1.5 * other.radius)
              conflict = true;
          if (!conflict) f.add(q, plane[mesh], 1.0);
        }
      }
    out.push_back(std::move(f));
  }
  return out;
}

/// The bordered form of the constraint system. With the constraints ordered as at the last full
/// factorisation (the first m, then the affine part's 4 rows, then the k added since), the system
/// is [[A, B], [B^T, C]] x = r: A (m + 4 square) the system of the first m, B's column j the added
/// constraint j's distances to the first m and its affine row (1, u, v, t), C the added
/// constraints' distances among themselves. With A = LU (kept), Y = A^-1 B and the Schur complement
/// S = C - B^T Y, the added weights are S^-1 (r_k - B^T A^-1 r_m) and the rest A^-1 r_m - Y of them.
/// Y and B^T Y grow by the new columns only, so a round that adds k' costs O(m^2 k' + m k k').
struct ImplicitFactorCache::State {
  std::vector<Eigen::Vector3d> points;  ///< the constraints absorbed: the first m, then the k added
  Eigen::Index m = 0;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;  ///< of A
  Eigen::MatrixXd b, y, schur;              ///< B, Y = A^-1 B, S (C - B^T Y)
};

ImplicitFactorCache::ImplicitFactorCache() = default;
ImplicitFactorCache::ImplicitFactorCache(const ImplicitFactorCache&) {}
ImplicitFactorCache::ImplicitFactorCache(ImplicitFactorCache&&) noexcept = default;
ImplicitFactorCache& ImplicitFactorCache::operator=(const ImplicitFactorCache& other) {
  if (this != &other) state.reset();
  return *this;
}
ImplicitFactorCache& ImplicitFactorCache::operator=(ImplicitFactorCache&&) noexcept = default;
ImplicitFactorCache::~ImplicitFactorCache() = default;

namespace {

/// The added constraints pass a third of the system: factorise it whole again.
constexpr double kRefactorShare = 1.0 / 3.0;

/// |A x - r| of f's whole system (constraints in their own order, then the affine part), without
/// forming it: O(n^2), rows in parallel, each row's sum in a fixed order.
double residual_norm(const PatchImplicit& f, const Eigen::VectorXd& weights, const Eigen::Vector4d& affine) {
  const std::size_t n = f.constraints.size();
  Eigen::VectorXd rows(Eigen::Index(n) + 4);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Eigen::Vector3d& ci = f.constraints[i].point;
      double sum = affine[0] + affine[1] * ci.x() + affine[2] * ci.y() + affine[3] * ci.z();
      for (std::size_t j = 0; j < n; ++j)
        sum += weights[Eigen::Index(j)] * (ci - f.constraints[j].point).norm();
      rows[Eigen::Index(i)] = sum - f.constraints[i].value;
    }
  });
  Eigen::Vector4d side = Eigen::Vector4d::Zero();
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Vector3d& c = f.constraints[j].point;
    side += weights[Eigen::Index(j)] * Eigen::Vector4d(1, c.x(), c.y(), c.z());
  }
  rows.tail<4>() = side;
  return rows.norm();
}

/// Factorises the system of f's constraints whole: the cache's A is all of them, nothing added.
void factorise_whole(PatchImplicit& f, ImplicitFactorCache::State& state) {
  const Eigen::Index n = Eigen::Index(f.constraints.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + 4, n + 4);
  tbb::parallel_for(Eigen::Index(0), n, [&](Eigen::Index i) {
    const Eigen::Vector3d& ci = f.constraints[std::size_t(i)].point;
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = (ci - f.constraints[std::size_t(j)].point).norm();
  });
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d& ci = f.constraints[std::size_t(i)].point;
    const Eigen::Vector4d row(1, ci.x(), ci.y(), ci.z());
    a.block<1, 4>(i, n) = row.transpose();
    a.block<4, 1>(n, i) = row;
  }
  state.m = n;
  state.lu.compute(a);
  state.points.clear();
  for (const ImplicitConstraint& c : f.constraints) state.points.push_back(c.point);
  state.b.resize(n + 4, 0);
  state.y.resize(n + 4, 0);
  state.schur.resize(0, 0);
}

/// Absorbs the constraints f gained since the cache last saw it: B, Y and S grow by their columns.
void absorb_added(const PatchImplicit& f, ImplicitFactorCache::State& state) {
  const Eigen::Index m = state.m, old_k = Eigen::Index(state.points.size()) - m;
  const Eigen::Index k = Eigen::Index(f.constraints.size()) - m, added = k - old_k;
  if (added == 0) return;
  Eigen::MatrixXd b_new(m + 4, added);
  tbb::parallel_for(Eigen::Index(0), added, [&](Eigen::Index j) {
    const Eigen::Vector3d& cj = f.constraints[std::size_t(m + old_k + j)].point;
    for (Eigen::Index i = 0; i < m; ++i) b_new(i, j) = (state.points[std::size_t(i)] - cj).norm();
    b_new.block<4, 1>(m, j) = Eigen::Vector4d(1, cj.x(), cj.y(), cj.z());
  });
  const Eigen::MatrixXd y_new = state.lu.solve(b_new);
  // C among all k added, then S = C - B^T Y over the grown B and Y.
  Eigen::MatrixXd b(m + 4, k), y(m + 4, k);
  b << state.b, b_new;
  y << state.y, y_new;
  Eigen::MatrixXd schur(k, k);
  schur.topLeftCorner(old_k, old_k) = state.schur;
  for (Eigen::Index j = old_k; j < k; ++j) {
    const Eigen::Vector3d& cj = f.constraints[std::size_t(m + j)].point;
    for (Eigen::Index i = 0; i < k; ++i) {
      const double c = (f.constraints[std::size_t(m + i)].point - cj).norm();
      schur(i, j) = c - b.col(i).dot(y.col(j));
      if (i < old_k) schur(j, i) = c - b.col(j).dot(y.col(i));
    }
  }
  state.b = std::move(b);
  state.y = std::move(y);
  state.schur = std::move(schur);
  for (Eigen::Index j = old_k; j < k; ++j) state.points.push_back(f.constraints[std::size_t(m + j)].point);
}

/// Whether the cache holds a prefix of f's constraints (the same points, in order).
bool cache_is_prefix(const PatchImplicit& f, const ImplicitFactorCache::State& state) {
  if (state.points.size() > f.constraints.size()) return false;
  for (std::size_t i = 0; i < state.points.size(); ++i)
    if (state.points[i] != f.constraints[i].point) return false;
  return true;
}

/// f's weights and affine part from the cache (which holds all of f's constraints).
void solve_from_cache(const PatchImplicit& f, const ImplicitFactorCache::State& state,
                      Eigen::VectorXd& weights, Eigen::Vector4d& affine) {
  const Eigen::Index m = state.m, k = Eigen::Index(f.constraints.size()) - m;
  Eigen::VectorXd r_m = Eigen::VectorXd::Zero(m + 4), r_k(k);
  for (Eigen::Index i = 0; i < m; ++i) r_m[i] = f.constraints[std::size_t(i)].value;
  for (Eigen::Index i = 0; i < k; ++i) r_k[i] = f.constraints[std::size_t(m + i)].value;
  Eigen::VectorXd x_m = state.lu.solve(r_m);
  Eigen::VectorXd x_k;
  if (k > 0) {
    x_k = Eigen::PartialPivLU<Eigen::MatrixXd>(state.schur).solve(r_k - state.b.transpose() * x_m);
    x_m -= state.y * x_k;
  }
  weights.resize(m + k);
  weights.head(m) = x_m.head(m);
  if (k > 0) weights.tail(k) = x_k;
  affine = x_m.tail<4>();
}

}  // namespace

void solve_implicit(PatchImplicit& f) {
  const std::size_t n = f.constraints.size();
  double rhs_norm = 0;
  for (const ImplicitConstraint& c : f.constraints) rhs_norm += c.value * c.value;
  const double tolerance = 1e-8 * std::max(1.0, std::sqrt(rhs_norm));
  auto& state = f.factor.state;
  Eigen::VectorXd weights;
  Eigen::Vector4d affine;
  bool solved = false;
  if (state && cache_is_prefix(f, *state) &&
      double(n - std::size_t(state->m)) <= kRefactorShare * double(n)) {
    absorb_added(f, *state);
    solve_from_cache(f, *state, weights, affine);
    solved = weights.allFinite() && affine.allFinite() && residual_norm(f, weights, affine) <= tolerance;
  }
  if (!solved) {
    state = std::make_unique<ImplicitFactorCache::State>();
    factorise_whole(f, *state);
    solve_from_cache(f, *state, weights, affine);
    if (!weights.allFinite() || !affine.allFinite() || residual_norm(f, weights, affine) > tolerance) {
      state.reset();
      throw TopologyError("the implicit function of patch " + std::to_string(f.patch) +
                          " has a singular constraint system");
    }
  }
  f.weights = std::move(weights);
  f.affine = affine;
  f.centre_u.resize(n);
  f.centre_v.resize(n);
  f.centre_t.resize(n);
  f.weight.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    f.centre_u[j] = f.constraints[j].point.x();
    f.centre_v[j] = f.constraints[j].point.y();
    f.centre_t[j] = f.constraints[j].point.z();
    f.weight[j] = f.weights[Eigen::Index(j)];
  }
}

std::vector<PatchImplicit> solve_patch_implicits(const ParameterizedMesh& source,
                                                 const ParameterizedMesh& target,
                                                 const ImplicitOptions& options) {
  std::vector<PatchImplicit> implicits = seed_patch_implicits(source, target, options);
  for (PatchImplicit& f : implicits) solve_implicit(f);
  return implicits;
}

std::vector<double> evaluate_implicits(std::span<const PatchImplicit> implicits, std::size_t patch_count,
                                       std::span<const Index> patch, std::span<const Eigen::Vector2d> uv,
                                       double s) {
  std::vector<const PatchImplicit*> of_patch(patch_count, nullptr);
  for (const auto& f : implicits) of_patch[f.patch] = &f;
  std::vector<double> psi(patch.size(), 1.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, patch.size(), 1024), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i)
      if (const PatchImplicit* f = of_patch[patch[i]]) psi[i] = (*f)(uv[i], s);
  });
  return psi;
}

}  // namespace genusmap
