#pragma once
/// Minimisation of the symmetric Dirichlet energy of a planar triangulation with fixed vertices,
/// every step free of flips: the distortion optimisation behind the patch embeddings and the
/// composite map.
///
/// Face f's Jacobian is K_f = A_f D_f B_f: D_f = [x_b - x_a, x_c - x_a] the edges of the face's
/// current planar triangle, B_f the inverse of its reference triangle's edge matrix (so D_f B_f maps
/// the reference triangle onto the current one) and A_f a fixed linear map after it (the identity
/// for a patch embedding; for the composite map the inverse Jacobian of the other mesh's face).
/// The energy is sum_f w_f SD(K_f), SD(K) = |K|_F^2 + |K^-1|_F^2 (4 for a rotation, infinite for a
/// degenerate or flipped triangle).
///
/// One iteration (Rabinovich, Poranne, Panozzo, Sorkine-Hornung, "Scalable Locally Injective
/// Mappings", ACM TOG 2017): per face the SVD K = U S V^T and the weights
/// w_i^2 = (s_i - s_i^-3) / (s_i - 1) = (1 + s_i)(1 + s_i^2) / s_i^3, which make the quadratic proxy
/// sum_f w_f |W_f (K_f - R_f)|^2 (R_f = U V^T, W_f = U diag(w) U^T) touch the energy with the same
/// gradient; its minimiser x* gives the direction x* - x = -H^-1 grad E, H the proxy's Hessian, a
/// cotangent-like stiffness of every face times the 2 x 2 matrix M_f = A_f^T W_f^2 A_f. Under
/// SlimCoupling::kIsotropic M_f is replaced by its mean eigenvalue times the identity, so u and v
/// share one scalar system (one factorisation for both, the Tutte system's pattern); kAnisotropic
/// keeps M_f and solves the coupled 2n system. Either way the direction descends, as H is positive
/// definite. The step: the largest before any triangle's signed area reaches zero (Smith and
/// Schaefer, "Bijective parameterization with free boundaries", ACM TOG 2015, s.4), times 0.8, at
/// most 1, then halved until the energy decreases, and by enough (Armijo, 1e-4). Every accepted iterate has
/// every triangle positive (checked on the computed coordinates), so a triangulation that starts
/// locally injective with its boundary fixed on a convex polygon stays a bijection onto it.
///
/// Everything is sequential and deterministic; callers run one solver per task.
#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "csr.h"
#include "mesh.h"
#include "sparse_cholesky.h"

namespace genusmap::numeric {

/// How the proxy's per-face 2 x 2 matrix enters the system: the isotropic system costs about a
/// fifth of the coupled one per iteration, the coupled one descends much further per iteration
/// where faces are strongly anisotropic or compressed by orders of magnitude (a Tutte map's
/// protrusions).
enum class SlimCoupling : std::uint8_t {
  kIsotropic,    ///< mean eigenvalue: one scalar system for both coordinates
  kAnisotropic,  ///< the full matrix: one coupled system of twice the size
};

/// SD(K) = |K|_F^2 + |K^-1|_F^2 of a 2 x 2 matrix, infinite when det K <= 0 or not finite.
double symmetric_dirichlet(const Eigen::Matrix2d& k);

/// The largest t in (0, inf] such that every triangle keeps a positive signed area along
/// x + s d for all s in [0, t): the smallest positive root over the triangles of the quadratic
/// cross(e1 + s f1, e2 + s f2), e the edges from the first corner and f their directions.
/// Infinity when no triangle's area reaches zero. \pre every triangle positive at x.
double max_flip_free_step(std::span<const Index> triangles, std::span<const Eigen::Vector2d> x,
                          std::span<const Eigen::Vector2d> d);

/// The energy's terms: term i is w_i SD(left[i] D_f right[i]) of face f = face[i], w_i > 0. An
/// empty `face` is one term per face (f = i); an empty `left` is the identity. Several terms may
/// sample one face (the composite map, whose other mesh's Jacobian varies across a face).
struct DistortionTerms {
  std::span<const Eigen::Matrix2d> right;
  std::span<const double> weight;
  std::span<const Eigen::Matrix2d> left;
  std::span<const Index> face;

  std::size_t size() const { return weight.size(); }
  Index face_of(std::size_t i) const { return face.empty() ? Index(i) : face[i]; }
};

/// sum_i w_i SD(K_i) at x, infinite when a triangle's signed area (0.5 cross(b - a, c - a) as
/// computed) is not positive.
double distortion_energy(std::span<const Index> triangles, std::span<const Eigen::Vector2d> x,
                         const DistortionTerms& terms);

class SymmetricDirichletSolver {
public:
  /// triangles: 3 local vertex ids per face, counter-clockwise; vertices [0, free_vertices) move,
  /// [free_vertices, vertices) stay. Builds the scalar system's pattern and its nested-dissection
  /// order (the coupled system's follows from it when first used). \pre every free vertex is in a
  /// face and reaches a fixed vertex through face edges (the proxy is then positive definite).
  SymmetricDirichletSolver(std::span<const Index> triangles, Index vertices, Index free_vertices);

  /// distortion_energy() of this solver's triangles.
  double energy(std::span<const Eigen::Vector2d> x, const DistortionTerms& terms) const {
    return distortion_energy(triangles_, x, terms);
  }

  struct Step {
    double energy_before = 0, energy_after = 0;  ///< sums, as energy()
    double step = 0;                             ///< the accepted multiple of the SLIM direction
    double max_step = 0;                         ///< the flip-free bound before the 0.8 factor
    int halvings = 0;                            ///< Armijo backtracking steps
    bool moved = false;                          ///< false: no step decreased the energy (x unchanged)
  };
  /// How an iteration gets its proxy Hessian.
  enum class Hessian : std::uint8_t {
    kNew,    ///< assembled at x and factorised
    kReuse,  ///< the last factorisation of this coupling (a quasi-Newton step: still a descent
             ///< direction, as any positive-definite matrix gives, at about a third of the cost);
             ///< a new one when there is none
  };
  /// One SLIM iteration with the flip-free line search, x updated in place (free vertices only).
  /// \pre energy(x, terms) finite; every face in at least one term.
  Step iterate(std::span<Eigen::Vector2d> x, const DistortionTerms& terms, SlimCoupling coupling,
               Hessian hessian = Hessian::kNew);

  Index faces() const { return Index(triangles_.size() / 3); }

private:
  /// One of the two systems: its pattern, elimination tree and factorisation.
  struct System {
    DissectionTree tree;
    SparseRows matrix;
    MultifrontalCholesky cholesky;
    bool factorised = false;
  };
  void build_coupled();

  std::span<const Index> triangles_;
  Index free_ = 0;
  std::vector<Index> position_;  // free vertex -> its row in tree order (scalar numbering)
  std::vector<int> slot_;        // 9 per face: scalar entry of (corner k, corner l), -1 if fixed
  System scalar_, coupled_;      // coupled_: vertex row k's coordinates are rows 2k, 2k + 1
  bool coupled_built_ = false;
  std::vector<Eigen::Vector2d> gradient_, direction_, trial_;
};

}  // namespace genusmap::numeric
