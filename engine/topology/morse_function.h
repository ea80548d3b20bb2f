#pragma once
/// Fair Morse function (seed s.5, after Ni, Garland and Hart 2004): harmonic, 0 at the vertex of
/// lowest screen height and 1 at the highest, with non-negative weights so the discrete maximum
/// principle holds; ties broken by Simulation of Simplicity (order by value, then vertex index).
#include <cstdint>
#include <vector>

#include "mesh.h"
#include "orientation.h"

namespace genusmap {

struct MorseFunction {
  std::vector<double> value;  ///< #V; value[minimum] = 0, value[maximum] = 1
  std::vector<Index> order;   ///< #V vertices sorted by (value, index): the SoS order
  std::vector<Index> rank;    ///< #V position of each vertex in `order`; compare ranks, never values
  Index minimum = kInvalid, maximum = kInvalid;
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
/// \throw TopologyError when no solve verifies: several components, or a geometry beyond a harmonic
///        function in double precision (a dead end many times longer than wide flattens it to ties).
MorseFunction fair_morse_function(const Mesh& mesh, const Orientation& orientation = Orientation::standard());

/// Solver statistics of the last fair_morse_function() call in this thread that reached the solve
/// (also when it then raised TopologyError), for benches and reports.
struct MorseSolveStats {
  double assembly_seconds = 0;  ///< weights, Dirichlet system
  double setup_seconds = 0;     ///< multigrid hierarchy (part of solve_seconds)
  double solve_seconds = 0;     ///< everything from the assembled system to verified values
  int iterations = 0;           ///< conjugate-gradient iterations, all attempts; 0 if only solved directly
  double residual = 0;          ///< relative residual |b - A x| / |b| of the accepted values
  int attempts = 1;             ///< solves checked until the critical-point count was right
  bool direct = false;          ///< the last solve was a sparse Cholesky factorisation
};
MorseSolveStats last_morse_solve_stats();

}  // namespace genusmap
