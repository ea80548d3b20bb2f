#pragma once
/// Variational implicit functions for the tunnels (seed s.3 and s.5, "Variational Implicit
/// Function"): for every patch P of the base partition that holds cut loops of either mesh, a
/// function psi_P(u, v, t) = sum_j d_j |x - c_j| + a0 + a1 u + a2 v + a3 t over the patch domain and
/// time, whose negative region is where the surface is clipped: the source's scaffold disks at
/// t = 0, the target's at t = T (T = the parametric radius of P's largest loop), so tunnels close and
/// open in between.
///
/// IN PROGRESS (issue 5): the functions are solved and evaluated here and tested against their
/// constraints (and every scaffold vertex is negative in its mesh's plane); the morph frames
/// (clipping along the zero set) and the animated glTF do not use them yet. Known: with these
/// constraints alone 5-15% of the real surface's vertices near the loops are negative too at
/// t = 0 on generated plates, so a t = 0 frame that must equal the source needs the clip there to
/// follow the scaffold exactly (or more positive constraints on the loops' outer side).
#include <span>
#include <vector>

#include <Eigen/Core>

#include "metamesh.h"

namespace genusmap {

/// One constraint of a variational implicit function: psi(point) = value.
struct ImplicitConstraint {
  Eigen::Vector3d point;  ///< (u, v, t)
  double value = 0;
};

struct PatchImplicit {
  Index patch = kInvalid;
  double time_scale = 0;   ///< T: the target's time plane (the parametric radius of the largest loop)
  std::vector<ImplicitConstraint> constraints;
  Eigen::VectorXd weights;  ///< d_j, one per constraint
  Eigen::Vector4d affine = Eigen::Vector4d::Zero();  ///< a0 + a1 u + a2 v + a3 t
  /// psi at domain point uv and normalised time s in [0, 1] (t = s T).
  double operator()(const Eigen::Vector2d& uv, double s) const;
};

/// psi_P for every patch holding cut loops of either prepared mesh (one entry per such patch).
/// Constraints, in P's domain: +1 at P's base corners in both time planes; 0 at the loop vertices
/// (each scaffold disk's boundary) in its mesh's plane; -1 at each scaffold disk's centre; +1 at four
/// points around each loop (its centre +- 1.5 x its radius along u and v) unless that point lies in
/// another loop's disk of 1.5 x radius or outside the domain (seed Figure 10).
/// \throw TopologyError when the constraint system is singular (coincident constraints).
std::vector<PatchImplicit> solve_patch_implicits(const ParameterizedMesh& source, const ParameterizedMesh& target);

/// psi at every (patch, uv) pair at normalised time s, in parallel; +1 for a patch without a
/// function (nothing to clip there). implicits: from solve_patch_implicits.
std::vector<double> evaluate_implicits(std::span<const PatchImplicit> implicits, std::size_t patch_count,
                                       std::span<const Index> patch, std::span<const Eigen::Vector2d> uv, double s);

}  // namespace genusmap
