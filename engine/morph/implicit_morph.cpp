#include "implicit_morph.h"

#include <cmath>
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

void solve_implicit(PatchImplicit& f) {
  const Eigen::Index n = Eigen::Index(f.constraints.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + 4, n + 4);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + 4);
  tbb::parallel_for(Eigen::Index(0), n, [&](Eigen::Index i) {
    const Eigen::Vector3d& ci = f.constraints[std::size_t(i)].point;
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = (ci - f.constraints[std::size_t(j)].point).norm();
  });
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d& ci = f.constraints[std::size_t(i)].point;
    const Eigen::Vector4d row(1, ci.x(), ci.y(), ci.z());
    a.block<1, 4>(i, n) = row.transpose();
    a.block<4, 1>(n, i) = row;
    rhs[i] = f.constraints[std::size_t(i)].value;
  }
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(a);
  const Eigen::VectorXd x = lu.solve(rhs);
  if (!x.allFinite() || (a * x - rhs).norm() > 1e-8 * std::max(1.0, rhs.norm()))
    throw TopologyError("the implicit function of patch " + std::to_string(f.patch) +
                        " has a singular constraint system");
  f.weights = x.head(n);
  f.affine = x.tail<4>();
  f.centre_u.resize(std::size_t(n));
  f.centre_v.resize(std::size_t(n));
  f.centre_t.resize(std::size_t(n));
  f.weight.resize(std::size_t(n));
  for (std::size_t j = 0; j < std::size_t(n); ++j) {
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
