#pragma once
/// Fair Morse function (seed s.5, after Ni, Garland and Hart 2004): harmonic, 0 at the vertex of
/// lowest screen height and 1 at the highest, with non-negative weights so the discrete maximum
/// principle holds; ties broken by Simulation of Simplicity (order by value, then vertex index).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "csr.h"
#include "errors.h"
#include "laplacian.h"
#include "mesh.h"
#include "orientation.h"
#include "scratch_allocator.h"

namespace genusmap {

/// How fair_morse_function() solved its system, for benches and reports.
struct MorseSolveStats {
  double assembly_seconds = 0;  ///< checks, fixed vertices, weights, Dirichlet system
  double setup_seconds = 0;     ///< multigrid hierarchy (part of solve_seconds)
  double solve_seconds = 0;     ///< everything from the assembled system to verified values
  int iterations = 0;           ///< conjugate-gradient iterations, all attempts; 0 if only solved directly
  double residual = 0;          ///< relative residual |b - A x| / |b| of the accepted values
  int attempts = 1;             ///< solves checked until the critical-point count was right
  bool direct = false;          ///< the last solve was a sparse Cholesky factorisation
};

struct MorseFunction {
  std::vector<double> value;  ///< #V; value[minimum] = 0, value[maximum] = 1
  std::vector<Index> order;   ///< #V vertices sorted by (value, index): the SoS order
  std::vector<Index> rank;    ///< #V position of each vertex in `order`; compare ranks, never values
  Index minimum = kInvalid, maximum = kInvalid;
  MorseSolveStats stats;  ///< of the solve that gave `value`
};

enum class CriticalType : std::uint8_t { kRegular, kMinimum, kMaximum, kSaddle };

struct CriticalPoints {
  /// The critical vertices in increasing rank, their type, and for saddles k of a k-fold saddle
  /// (lower link of k + 1 components; saturates at 255, `saddles` counts exactly); 1 for extrema.
  std::vector<Index> vertices;
  std::vector<CriticalType> type;
  std::vector<std::uint8_t> multiplicity;
  Index minima = 0, maxima = 0;
  Index saddles = 0;  ///< counted with multiplicity: minima - saddles + maxima = chi
};

/// Classifies every vertex from its lower link under the SoS order of `rank`: the link vertices of
/// smaller rank, walked around the vertex's fan. Parallel; the result does not depend on the number
/// of threads.
/// \pre corner table built, closed manifold mesh; rank is a permutation of 0..#V-1.
CriticalPoints classify_critical_points(const Mesh& mesh, std::span<const Index> rank);

/// Solves for the fair Morse function of screen height and verifies it: exactly one minimum, one
/// maximum and 2g saddles counted with multiplicity. A solve that breaks this is tightened, and a
/// mesh where it still fails raises TopologyError: never silently accepted.
/// The fixed vertices are the first and the last of the SoS order of screen height (lowest height,
/// ties to the lower index; highest height, ties to the higher index). Weights: cotangent weights
/// clamped to >= 1e-6. Solver: conjugate gradients preconditioned by smoothed-aggregation multigrid
/// to relative residuals 1e-6, then 1e-8 ... 1e-14 while the check fails, then a sparse Cholesky
/// factorisation (which alone solves meshes of up to 5000 vertices). The same mesh gives the same
/// bits whatever the number of threads.
/// \pre corner table built, closed manifold connected mesh of genus g.
/// \throw InvalidInput on a boundary, an unreferenced vertex, non-finite coordinates, or an Euler
///        characteristic above 2 (several components).
/// \throw MorseSolveError (a TopologyError) when no solve verifies: several components, or a geometry
///        beyond a harmonic function in double precision (a dead end many times longer than wide
///        flattens it to ties).
MorseFunction fair_morse_function(const Mesh& mesh, const Orientation& orientation = Orientation::standard());

/// The TopologyError of a fair Morse function that no solve verifies, with the statistics of the
/// solves tried.
class MorseSolveError : public TopologyError {
public:
  MorseSolveError(const std::string& what, const MorseSolveStats& stats)
      : TopologyError(what), stats_(stats) {}
  const MorseSolveStats& stats() const { return stats_; }

private:
  MorseSolveStats stats_;
};

/// The Dirichlet problem fair_morse_function() solves, for solvers outside the engine (benchmarks
/// time peers on it): L u = 0 at every vertex but `minimum` (u = 0) and `maximum` (u = 1), L the
/// cotangent Laplacian (numeric::DegenerateCorner::kFloorSine, edge weights clamped to >= 1e-6),
/// the two fixed rows and columns eliminated. A symmetric positive-definite matrix on a connected
/// mesh, b = the weights of the edges to the maximum; unknowns in vertex order.
struct MorseDirichletSystem {
  numeric::Csr matrix;
  numeric::ScratchArray<double> rhs;
  numeric::TwoFixedVertices unknowns;  ///< lo, hi: the minimum and the maximum, in index order
};

/// \pre corner table built, closed mesh; minimum != maximum (MorseFunction::minimum / maximum).
MorseDirichletSystem morse_dirichlet_system(const Mesh& mesh, Index minimum, Index maximum);

}  // namespace genusmap
