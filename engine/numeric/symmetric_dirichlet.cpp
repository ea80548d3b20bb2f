#include "symmetric_dirichlet.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

#include "portable_math.h"

namespace genusmap::numeric {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Smith and Schaefer's safety factor: the step goes at most this far toward the first collapse.
constexpr double kFlipFreeFraction = 0.8;
/// Armijo's sufficient-decrease constant, and the most halvings before a step is given up.
constexpr double kArmijo = 1e-4;
constexpr int kMaxHalvings = 40;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

/// The edge matrix [b - a, c - a] of face f at x.
Eigen::Matrix2d edges(std::span<const Index> triangles, std::span<const Eigen::Vector2d> x, std::size_t f) {
  const Eigen::Vector2d& a = x[triangles[3 * f]];
  Eigen::Matrix2d d;
  d.col(0) = x[triangles[3 * f + 1]] - a;
  d.col(1) = x[triangles[3 * f + 2]] - a;
  return d;
}

/// The SLIM matrix W^2 = U diag(w_1^2, w_2^2) U^T of K = U S V^T (det K > 0), in closed form: K is
/// Q Rot(a2) + R Refl(a1) with E, F, G, H below, its singular values Q + R and Q - R and its left
/// singular vectors Rot((a1 + a2) / 2), so U diag(p, q) U^T = (p + q) / 2 I + (p - q) / 2 Refl(a1 + a2).
Eigen::Matrix2d slim_weight_matrix(const Eigen::Matrix2d& k) {
  const double e = 0.5 * (k(0, 0) + k(1, 1)), f = 0.5 * (k(0, 0) - k(1, 1));
  const double g = 0.5 * (k(1, 0) + k(0, 1)), h = 0.5 * (k(1, 0) - k(0, 1));
  const double q = portable::hypot(e, h), r = portable::hypot(f, g);
  const double s1 = q + r, s2 = k.determinant() / s1;  // no cancellation for a small s2
  // (s - s^-3) / (s - 1), written without the removable singularity at s = 1.
  const auto weight2 = [](double s) { return (1 + s) * (1 + s * s) / (s * s * s); };
  const double p = weight2(s1), w = weight2(s2);
  Eigen::Matrix2d m = 0.5 * (p + w) * Eigen::Matrix2d::Identity();
  if (r > 0 && q > 0) {
    const double c2 = (f * e - g * h) / (r * q), s2a = (g * e + f * h) / (r * q);
    const double half = 0.5 * (p - w);
    m(0, 0) += half * c2;
    m(1, 1) -= half * c2;
    m(0, 1) += half * s2a;
    m(1, 0) += half * s2a;
  }
  return m;
}

/// dSD/dK = 2 K (1 + det^-2) - 2 |K|^2 det^-3 cof(K), cof(K) the derivative of det K.
Eigen::Matrix2d symmetric_dirichlet_gradient(const Eigen::Matrix2d& k) {
  const double det = k.determinant(), norm2 = k.squaredNorm();
  Eigen::Matrix2d cofactor;
  cofactor << k(1, 1), -k(1, 0), -k(0, 1), k(0, 0);
  return 2 * (1 + 1 / (det * det)) * k - (2 * norm2 / (det * det * det)) * cofactor;
}

/// The smallest positive root of a2 s^2 + a1 s + a0 (a0 > 0), or infinity. The roots as q / a2
/// and a0 / q with q = -(a1 + sign(a1) sqrt(disc)) / 2, so neither cancels.
double first_positive_root(double a2, double a1, double a0) {
  const double disc = a1 * a1 - 4 * a2 * a0;
  if (!(disc >= 0)) return kInfinity;
  const double q = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));
  double best = kInfinity;
  for (const double root : {q / a2, a0 / q})
    if (std::isfinite(root) && root > 0) best = std::min(best, root);
  return best;
}

}  // namespace

double symmetric_dirichlet(const Eigen::Matrix2d& k) {
  const double det = k.determinant();
  if (!(det > 0) || !std::isfinite(det)) return kInfinity;
  const double norm2 = k.squaredNorm();  // |K^-1|_F = |K|_F / det for a 2 x 2 matrix
  return norm2 + norm2 / (det * det);
}

double max_flip_free_step(std::span<const Index> triangles, std::span<const Eigen::Vector2d> x,
                          std::span<const Eigen::Vector2d> d) {
  double best = kInfinity;
  for (std::size_t f = 0; f < triangles.size() / 3; ++f) {
    const Index a = triangles[3 * f], b = triangles[3 * f + 1], c = triangles[3 * f + 2];
    const Eigen::Vector2d e1 = x[b] - x[a], e2 = x[c] - x[a];
    const Eigen::Vector2d f1 = d[b] - d[a], f2 = d[c] - d[a];
    const double a2 = cross2(f1, f2), a1 = cross2(e1, f2) + cross2(f1, e2), a0 = cross2(e1, e2);
    if (a2 == 0 && a1 == 0) continue;  // the area does not change
    best = std::min(best, first_positive_root(a2, a1, a0));
  }
  return best;
}

SymmetricDirichletSolver::SymmetricDirichletSolver(std::span<const Index> triangles, Index vertices,
                                                   Index free_vertices)
    : triangles_(triangles), free_(free_vertices) {
  assert(free_vertices <= vertices);
  const std::size_t faces = triangles.size() / 3;
  // Free-vertex graph: both directions of every face edge between free vertices.
  std::vector<std::pair<Index, Index>> pairs;
  pairs.reserve(6 * faces);
  for (std::size_t f = 0; f < faces; ++f)
    for (int k = 0; k < 3; ++k) {
      const Index i = triangles[3 * f + k], j = triangles[3 * f + (k + 1) % 3];
      assert(i < vertices && j < vertices);
      if (i < free_ && j < free_) {
        pairs.emplace_back(i, j);
        pairs.emplace_back(j, i);
      }
    }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<int> start(std::size_t(free_) + 1, 0), neighbour(pairs.size());
  for (const auto& pair : pairs) ++start[pair.first + 1];
  for (Index i = 0; i < free_; ++i) start[i + 1] += start[i];
  for (std::size_t e = 0; e < pairs.size(); ++e) neighbour[e] = int(pairs[e].second);
  scalar_.tree = nested_dissection(start, neighbour);
  position_.assign(free_, kInvalid);
  for (Index k = 0; k < free_; ++k) position_[scalar_.tree.order[k]] = k;

  // The scalar pattern in tree order: row k holds its vertex's neighbours and itself, sorted.
  SparseRows& a = scalar_.matrix;
  a.column.reserve(pairs.size() + free_);
  std::vector<int> row;
  for (Index k = 0; k < free_; ++k) {
    const Index v = scalar_.tree.order[k];
    row.assign(1, int(k));
    for (int e = start[v]; e < start[v + 1]; ++e) row.push_back(int(position_[neighbour[e]]));
    std::sort(row.begin(), row.end());
    a.column.insert(a.column.end(), row.begin(), row.end());
    a.row_start.push_back(int(a.column.size()));
  }
  a.value.assign(a.column.size(), 0.0);
  slot_.assign(9 * faces, -1);
  for (std::size_t f = 0; f < faces; ++f)
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) {
        const Index i = triangles[3 * f + k], j = triangles[3 * f + l];
        if (i >= free_ || j >= free_) continue;
        const int r = int(position_[i]), c = int(position_[j]);
        const auto begin = a.column.begin() + a.row_start[r], end = a.column.begin() + a.row_start[r + 1];
        const auto it = std::lower_bound(begin, end, c);
        assert(it != end && *it == c);
        slot_[9 * f + 3 * k + l] = int(it - a.column.begin());
      }
  gradient_.resize(free_);
  direction_.resize(vertices);
  trial_.resize(vertices);
}

void SymmetricDirichletSolver::build_coupled() {
  // Scalar entry (k, j) becomes the 2 x 2 block of rows 2k, 2k + 1 and columns 2j, 2j + 1; the
  // tree's parts keep their vertices, each now two positions.
  const SparseRows& a = scalar_.matrix;
  SparseRows& b = coupled_.matrix;
  b.column.reserve(4 * a.column.size());
  for (Index k = 0; k < free_; ++k)
    for (int l = 0; l < 2; ++l) {
      for (int e = a.row_start[k]; e < a.row_start[k + 1]; ++e) {
        b.column.push_back(2 * a.column[e]);
        b.column.push_back(2 * a.column[e] + 1);
      }
      b.row_start.push_back(int(b.column.size()));
    }
  b.value.assign(b.column.size(), 0.0);
  DissectionTree& tree = coupled_.tree;
  tree.order.resize(2 * std::size_t(free_));
  for (Index k = 0; k < free_; ++k) {
    tree.order[2 * k] = 2 * scalar_.tree.order[k];
    tree.order[2 * k + 1] = 2 * scalar_.tree.order[k] + 1;
  }
  tree.nodes = scalar_.tree.nodes;
  for (auto& node : tree.nodes) {
    node.begin *= 2;
    node.end *= 2;
  }
  coupled_built_ = true;
}

double distortion_energy(std::span<const Index> triangles, std::span<const Eigen::Vector2d> x,
                         const DistortionTerms& terms) {
  for (std::size_t f = 0; f < triangles.size() / 3; ++f) {
    const Eigen::Matrix2d d = edges(triangles, x, f);
    if (!(0.5 * cross2(d.col(0), d.col(1)) > 0)) return kInfinity;
  }
  double sum = 0;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const Eigen::Matrix2d d = edges(triangles, x, terms.face_of(i));
    const Eigen::Matrix2d k = terms.left.empty() ? Eigen::Matrix2d(d * terms.right[i])
                                                 : Eigen::Matrix2d(terms.left[i] * d * terms.right[i]);
    sum += terms.weight[i] * symmetric_dirichlet(k);
  }
  return sum;
}

SymmetricDirichletSolver::Step SymmetricDirichletSolver::iterate(std::span<Eigen::Vector2d> x,
                                                                 const DistortionTerms& terms,
                                                                 SlimCoupling coupling, Hessian hessian) {
  Step step;
  const bool isotropic = coupling == SlimCoupling::kIsotropic;
  if (!isotropic && !coupled_built_) build_coupled();
  System& system = isotropic ? scalar_ : coupled_;
  const SparseRows& scalar = scalar_.matrix;
  const bool assemble = hessian == Hessian::kNew || !system.factorised;
  std::vector<double>& value = system.matrix.value;
  if (assemble) std::fill(value.begin(), value.end(), 0.0);
  std::fill(gradient_.begin(), gradient_.end(), Eigen::Vector2d::Zero());
  double sum = 0;
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const Index f = terms.face_of(i);
    const Eigen::Matrix2d d = edges(triangles_, x, f);
    const Eigen::Matrix2d& b = terms.right[i];
    const Eigen::Matrix2d a = terms.left.empty() ? Eigen::Matrix2d::Identity() : terms.left[i];
    const Eigen::Matrix2d k = a * d * b;
    const double w = terms.weight[i];
    sum += w * symmetric_dirichlet(k);
    // dE/dD = w A^T (dSD/dK) B^T; D's columns are x_b - x_a and x_c - x_a.
    const Eigen::Matrix2d p = w * a.transpose() * symmetric_dirichlet_gradient(k) * b.transpose();
    const Index ia = triangles_[3 * f], ib = triangles_[3 * f + 1], ic = triangles_[3 * f + 2];
    if (ia < free_) gradient_[ia] -= p.col(0) + p.col(1);
    if (ib < free_) gradient_[ib] += p.col(0);
    if (ic < free_) gradient_[ic] += p.col(1);
    if (!assemble) continue;

    // Proxy Hessian: 2 w (g_k . g_l) M for corners k, l, g the gradients of the reference
    // triangle's hat functions (B's rows for b and c, minus their sum for a).
    const Eigen::Matrix2d m = a.transpose() * slim_weight_matrix(k) * a;
    std::array<Eigen::Vector2d, 3> g;
    g[1] = b.row(0).transpose();
    g[2] = b.row(1).transpose();
    g[0] = -(g[1] + g[2]);
    const double mean = 0.5 * m.trace();
    for (int kk = 0; kk < 3; ++kk)
      for (int ll = 0; ll < 3; ++ll) {
        const int s = slot_[9 * f + 3 * kk + ll];
        if (s < 0) continue;
        const double c = 2 * w * g[kk].dot(g[ll]);
        if (isotropic) {
          value[s] += c * mean;
          continue;
        }
        const Index row = position_[triangles_[3 * f + kk]];
        const int rank = s - scalar.row_start[row];
        for (int i = 0; i < 2; ++i) {
          const int at = system.matrix.row_start[2 * row + i] + 2 * rank;
          value[at] += c * m(i, 0);
          value[at + 1] += c * m(i, 1);
        }
      }
  }
  step.energy_before = step.energy_after = sum;
  if (free_ == 0 || !std::isfinite(sum)) return step;
  if (assemble) {
    system.factorised = system.cholesky.factorize(system.matrix, system.tree);
    if (!system.factorised) return step;
  }

  // The coupled system has one right-hand side: the second column rides along as zeros.
  Eigen::MatrixX2d rhs = Eigen::MatrixX2d::Zero(isotropic ? free_ : 2 * free_, 2);
  for (Index v = 0; v < free_; ++v) {
    if (isotropic) {
      rhs.row(position_[v]) = -gradient_[v].transpose();
    } else {
      rhs(2 * position_[v], 0) = -gradient_[v].x();
      rhs(2 * position_[v] + 1, 0) = -gradient_[v].y();
    }
  }
  system.cholesky.solve(rhs);
  double slope = 0;
  for (Index v = 0; v < free_; ++v) {
    direction_[v] = isotropic ? Eigen::Vector2d(rhs.row(position_[v]).transpose())
                              : Eigen::Vector2d(rhs(2 * position_[v], 0), rhs(2 * position_[v] + 1, 0));
    slope += gradient_[v].dot(direction_[v]);
  }
  std::fill(direction_.begin() + free_, direction_.end(), Eigen::Vector2d::Zero());
  if (!(slope < 0)) return step;  // not a descent direction (a solve lost to rounding)

  step.max_step = max_flip_free_step(triangles_, x, direction_);
  double t = std::min(1.0, kFlipFreeFraction * step.max_step);
  std::copy(x.begin(), x.end(), trial_.begin());
  for (int halving = 0; halving <= kMaxHalvings; ++halving, t *= 0.5) {
    for (Index v = 0; v < free_; ++v) trial_[v] = x[v] + t * direction_[v];
    const double e = energy(trial_, terms);
    if (e < sum && e <= sum + kArmijo * t * slope) {
      std::copy(trial_.begin(), trial_.begin() + free_, x.begin());
      step.energy_after = e;
      step.step = t;
      step.halvings = halving;
      step.moved = true;
      return step;
    }
  }
  return step;
}

}  // namespace genusmap::numeric
