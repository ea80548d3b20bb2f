#pragma once
/// Variational implicit functions for the tunnels (seed s.3 and s.5, "Variational Implicit
/// Function"): for every patch P of the base partition that holds cut loops of either mesh, a
/// function psi_P(u, v, t) = sum_j d_j |x - c_j| + a0 + a1 u + a2 v + a3 t over the patch domain and
/// time, whose negative region is where the surface is clipped: the source's scaffold disks at
/// t = 0, the target's at t = T (T = the parametric radius of P's largest loop), so tunnels close and
/// open in between.
///
/// The seed's constraints alone leave part of the surface near the loops negative at the end
/// planes; morph.h adds constraints where the sign disagrees with the scaffolds until it agrees.
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "parameterized_mesh.h"

namespace genusmap {

/// One constraint of a variational implicit function: psi(point) = value.
struct ImplicitConstraint {
  Eigen::Vector3d point;  ///< (u, v, t)
  double value = 0;
};

struct ImplicitOptions {
  double time_scale = 1.0;        ///< T = time_scale x the parametric radius of the patch's largest loop
  std::size_t loop_samples = 32;  ///< zero constraints per loop at most (evenly along it)
};

/// What solve_implicit keeps between solves of one function whose constraints only grow: the LU
/// of the system as it was at its last full factorisation and what the constraints added since
/// contribute (see implicit_morph.cpp). A copy starts without it (its next solve factorises anew).
class ImplicitFactorCache {
public:
  struct State;
  ImplicitFactorCache();
  ImplicitFactorCache(const ImplicitFactorCache&);
  ImplicitFactorCache(ImplicitFactorCache&&) noexcept;
  ImplicitFactorCache& operator=(const ImplicitFactorCache&);
  ImplicitFactorCache& operator=(ImplicitFactorCache&&) noexcept;
  ~ImplicitFactorCache();
  std::unique_ptr<State> state;
};

struct PatchImplicit {
  Index patch = kInvalid;
  double time_scale = 0;  ///< T: the target's time plane
  std::vector<ImplicitConstraint> constraints;
  Eigen::VectorXd weights;                           ///< d_j, one per constraint
  Eigen::Vector4d affine = Eigen::Vector4d::Zero();  ///< a0 + a1 u + a2 v + a3 t
  /// The solved function as arrays (constraint centres and weights), for evaluation.
  std::vector<double> centre_u, centre_v, centre_t, weight;
  /// psi at domain point uv and normalised time s in [0, 1] (t = s T). \pre solved.
  double operator()(const Eigen::Vector2d& uv, double s) const;
  /// psi at uv at each of the times s (out: one value per time).
  void evaluate(const Eigen::Vector2d& uv, std::span<const double> s, std::span<double> out) const;
  /// A bound on |psi(uv, s) - psi(uv, 0)| / s over s in (0, 1]: where psi(uv, 0) exceeds it, psi
  /// stays positive at every time. O(constraints).
  double drift_bound(const Eigen::Vector2d& uv) const;
  /// Adds psi(uv, t) = value (t in [0, T]) unless a constraint is already there; false then.
  bool add(const Eigen::Vector2d& uv, double t, double value);
  ImplicitFactorCache factor;  ///< solve_implicit's, for the next solve after more add()s
};

/// The seed's constraints for every patch holding cut loops of either prepared mesh (one entry per
/// such patch), not yet solved. In P's domain: +1 at P's base corners in both time planes; 0 at
/// the loop vertices (each scaffold disk's boundary, at most options.loop_samples of them per
/// loop) in its mesh's plane; -1 at each scaffold disk's centre; +1 at four points around each
/// loop (its centre +- 1.5 x its radius along u and v) unless that point lies in another loop's
/// disk of 1.5 x radius or outside the domain (seed Figure 10).
std::vector<PatchImplicit> seed_patch_implicits(const ParameterizedMesh& source,
                                                const ParameterizedMesh& target,
                                                const ImplicitOptions& options = {});

/// Solves f's weights and affine part densely from its constraints. The first solve factorises the
/// whole system (Eigen's partial-pivoting LU); a solve after constraints were added (add(), never
/// removed) reuses that factorisation and solves only the added constraints' Schur complement, in
/// O(n^2 k) for k added to n instead of O(n^3), until they are a third of the system; then, or when
/// the residual check fails, it factorises anew. The same constraints added in the same order give
/// the same bits. \throw TopologyError when the constraint system is singular (coincident
/// constraints).
void solve_implicit(PatchImplicit& f);

/// seed_patch_implicits, each solved.
std::vector<PatchImplicit> solve_patch_implicits(const ParameterizedMesh& source,
                                                 const ParameterizedMesh& target,
                                                 const ImplicitOptions& options = {});

/// psi at every (patch, uv) pair at normalised time s, in parallel; +1 for a patch without a
/// function (nothing to clip there). implicits: from solve_patch_implicits.
std::vector<double> evaluate_implicits(std::span<const PatchImplicit> implicits, std::size_t patch_count,
                                       std::span<const Index> patch, std::span<const Eigen::Vector2d> uv,
                                       double s);

}  // namespace genusmap
