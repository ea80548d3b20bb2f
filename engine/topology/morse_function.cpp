#include "morse_function.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "cotangent.h"
#include "laplacian.h"
#include "multigrid_cg.h"
#include "reductions.h"

namespace genusmap {

namespace {

using Clock = std::chrono::steady_clock;
using numeric::for_blocks;
using numeric::for_rows;
using numeric::kBlock;
using numeric::num_blocks;
using numeric::ScratchArray;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// ---- Weights and tolerances -------------------------------------------------------------------

// Cotangent edge weights are clamped to this floor: non-negative weights give the discrete maximum
// principle, strictly positive ones its strict form. topology.md: with 1e-6 a direct solve gave
// exactly 1 minimum, 1 maximum and 2g saddles on 30 closed meshes, where plain cotangent weights
// failed on cow.off and knight-502v.off.
constexpr double kMinWeight = 1e-6;
// A zero-area corner would have an infinite cotangent: numeric::DegenerateCorner::kFloorSine caps
// |cot| at 1e10.

// Relative residuals |b - A x| / |b| of the iterative solve, one verified attempt each, every one
// continuing from the last. Measured with this solver (from zero): every procedural and shared mesh,
// cow.off included, verifies at 1e-3 already; topology.md saw spurious critical points on cow.off at
// 1e-6 with other preconditioners. 1e-6 leaves values within about 1e-7 of the direct solution.
constexpr double kTolerances[] = {1e-6, 1e-8, 1e-10, 1e-12, 1e-14};
constexpr int kMaxIterationsPerAttempt = 300;
// Systems this small are solved directly: as fast (measured on the public suite: 3-8 ms at 3-7k
// vertices either way), and exact.
constexpr int kDirectRows = 5000;

// ---- Input checks ------------------------------------------------------------------------------

void atomic_min(std::atomic<Index>& target, Index value) {
  Index current = target.load(std::memory_order_relaxed);
  while (value < current && !target.compare_exchange_weak(current, value)) {
  }
}

/// \throw InvalidInput unless every vertex has a closed fan of faces around it.
void require_closed(const Mesh& mesh) {
  std::atomic<Index> unused{kInvalid}, open{kInvalid};
  tbb::parallel_for(tbb::blocked_range<Index>(0, mesh.num_vertices(), 4096),
                    [&](const tbb::blocked_range<Index>& r) {
                      for (Index v = r.begin(); v != r.end(); ++v) {
                        if (mesh.vertex_corner(v) == kInvalid)
                          atomic_min(unused, v);
                        else if (mesh.is_boundary_vertex(v))
                          atomic_min(open, v);
                      }
                    });
  if (open != kInvalid)
    throw InvalidInput("vertex " + std::to_string(open.load()) +
                       " is on a boundary: a fair Morse function needs a closed surface");
  if (unused != kInvalid)
    throw InvalidInput("vertex " + std::to_string(unused.load()) +
                       " belongs to no face: a fair Morse function needs one closed surface");
}

/// Edge-connected components, for the message of a failed solve only.
Index count_components(const Mesh& mesh) {
  std::vector<Index> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), Index{0});
  auto root = [&](Index v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  Index components = mesh.num_vertices();
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index a = root(mesh.vertex(c)), b = root(mesh.vertex(Mesh::next(c)));
    if (a != b) {
      parent[std::max(a, b)] = std::min(a, b);
      --components;
    }
  }
  return components;
}

/// The genus of a mesh fair_morse_function() can take. \throw InvalidInput otherwise.
Index checked_genus(const Mesh& mesh) {
  const Index nv = mesh.num_vertices();
  require_closed(mesh);
  // Closed and orientable (it has a corner table), so chi = 2 (components - genus).
  const long long chi = (long long)nv - mesh.num_corners() / 2 + mesh.num_faces();
  if (nv < 4 || chi > 2)
    throw InvalidInput(
        "a fair Morse function needs one connected surface; this mesh has Euler characteristic " +
        std::to_string(chi) + ", so several components");
  if (3ull * mesh.num_corners() + nv > std::uint64_t(std::numeric_limits<int>::max()))
    throw InvalidInput("a mesh of " + std::to_string(mesh.num_faces()) +
                       " faces is too large for the Morse function solver's 32-bit sparse indices");
  return Index((2 - chi) / 2);
}

// ---- Critical points ---------------------------------------------------------------------------

/// Lower-link components of every vertex under the strict total order below(u, v); the critical
/// vertices sorted by that order.
template <class Below>
CriticalPoints classify(const Mesh& mesh, const Below& below) {
  assert(mesh.has_corner_table());
  const Index nv = mesh.num_vertices();
  struct Found {
    Index vertex;
    Index components;  // of the lower link; kInvalid: the whole link (a maximum)
  };
  std::vector<std::vector<Found>> found(num_blocks(nv));
  for_blocks(nv, [&](std::size_t begin, std::size_t end) {
    std::vector<Found>& out = found[begin / kBlock];
    for (Index v = Index(begin); v < Index(end); ++v) {
      const Index start = mesh.vertex_corner(v);
      if (start == kInvalid) continue;
      // The link is a cycle: count its runs of lower vertices.
      const bool first = below(mesh.vertex(Mesh::next(start)), v);
      bool previous = first;
      Index lower = first, size = 1, components = 0;
      for (Index c = mesh.swing_next(start); c != start; c = mesh.swing_next(c)) {
        assert(c != kInvalid);
        const bool is_lower = below(mesh.vertex(Mesh::next(c)), v);
        components += is_lower && !previous;
        lower += is_lower;
        ++size;
        previous = is_lower;
      }
      components += first && !previous;
      if (lower == 0)
        out.push_back({v, 0});
      else if (lower == size)
        out.push_back({v, kInvalid});
      else if (components >= 2)
        out.push_back({v, components});
    }
  });
  std::vector<Found> all;
  for (const auto& block : found) all.insert(all.end(), block.begin(), block.end());
  std::sort(all.begin(), all.end(),
            [&](const Found& l, const Found& r) { return below(l.vertex, r.vertex); });
  CriticalPoints cp;
  cp.vertices.reserve(all.size());
  for (const Found& f : all) {
    cp.vertices.push_back(f.vertex);
    if (f.components == 0) {
      cp.type.push_back(CriticalType::kMinimum);
      cp.multiplicity.push_back(1);
      ++cp.minima;
    } else if (f.components == kInvalid) {
      cp.type.push_back(CriticalType::kMaximum);
      cp.multiplicity.push_back(1);
      ++cp.maxima;
    } else {
      cp.type.push_back(CriticalType::kSaddle);
      cp.multiplicity.push_back(std::uint8_t(std::min<Index>(f.components - 1, 255)));
      cp.saddles += f.components - 1;
    }
  }
  return cp;
}

/// Simulation of Simplicity: by value, ties by vertex index. The same order as the ranks built from
/// it, so classifying with it is classify_critical_points() without the sort.
struct SosBelow {
  std::span<const double> f;
  bool operator()(Index u, Index v) const { return f[u] < f[v] || (f[u] == f[v] && u < v); }
};

// ---- Fixed vertices ----------------------------------------------------------------------------

/// The fixed vertices (minimum, maximum): first and last in the SoS order of screen height.
/// \throw InvalidInput when a coordinate is not finite.
std::pair<Index, Index> fixed_vertices(const Mesh& mesh, const Orientation& orientation) {
  const Index nv = mesh.num_vertices();
  ScratchArray<double> height(nv);
  {
    const Eigen::Vector3d up = orientation.rotation.row(1);
    const auto x = mesh.x(), y = mesh.y(), z = mesh.z();
    for_rows(nv, [&](std::size_t v) { height[v] = up.x() * x[v] + up.y() * y[v] + up.z() * z[v]; });
  }
  // NaN or infinite coordinates make some height non-finite (0 * inf is NaN too).
  if (numeric::parallel_max(nv, [&](std::size_t v) { return std::isfinite(height[v]) ? 0.0 : 1.0; }) > 0)
    throw InvalidInput("the mesh has non-finite vertex coordinates");
  const SosBelow height_below{height};
  using Extremes = std::pair<Index, Index>;
  return tbb::parallel_reduce(
      tbb::blocked_range<Index>(0, nv), Extremes{0, 0},
      [&](const tbb::blocked_range<Index>& r, Extremes e) {
        for (Index v = r.begin(); v != r.end(); ++v) {
          if (height_below(v, e.first)) e.first = v;
          if (height_below(e.second, v)) e.second = v;
        }
        return e;
      },
      [&](Extremes l, Extremes r) {
        return Extremes{height_below(r.first, l.first) ? r.first : l.first,
                        height_below(l.second, r.second) ? r.second : l.second};
      });
}

// ---- Solve and verification ------------------------------------------------------------------

/// Candidate values of the fair Morse function: the fixed values, the solution scattered onto the
/// free vertices, and the check of its critical points.
class Candidate {
public:
  Candidate(const Mesh& mesh, const MorseDirichletSystem& system, Index genus, Index minimum, Index maximum)
      : mesh_(mesh), system_(system), genus_(genus), minimum_(minimum), maximum_(maximum) {
    value_.resize(mesh.num_vertices());
    value_[minimum] = 0.0;
    value_[maximum] = 1.0;
  }

  /// Takes x (one value per unknown) and checks it: exactly one minimum and one maximum, at the
  /// fixed vertices, and 2g saddles counted with multiplicity.
  bool verify(std::span<const double> x) {
    for_rows(system_.matrix.rows,
             [&](std::size_t i) { value_[system_.unknowns.vertex_of(Index(i))] = x[i]; });
    // A broken solve can leave NaN, which no order (and no sort) can take.
    finite_ = numeric::parallel_max(value_.size(),
                                    [&](std::size_t v) { return std::isfinite(value_[v]) ? 0.0 : 1.0; }) == 0;
    if (!finite_) return false;
    critical_ = classify(mesh_, SosBelow{value_});
    // minima - saddles + maxima = chi holds for any order; the saddles are counted all the same.
    return critical_.minima == 1 && critical_.maxima == 1 && critical_.saddles == 2 * genus_ &&
           critical_.vertices.front() == minimum_ && critical_.vertices.back() == maximum_;
  }

  bool finite() const { return finite_; }  ///< of the last candidate checked (true before any)
  const CriticalPoints& critical() const { return critical_; }
  std::vector<double>& value() { return value_; }

private:
  const Mesh& mesh_;
  const MorseDirichletSystem& system_;
  Index genus_, minimum_, maximum_;
  std::vector<double> value_;
  CriticalPoints critical_;
  bool finite_ = true;
};

/// Conjugate gradients with the multigrid, from zero, one attempt per tolerance while the check
/// fails, each continuing from the last. True when an attempt verified.
bool solve_iteratively(const MorseDirichletSystem& system, Candidate& candidate, MorseSolveStats& stats) {
  const auto start = Clock::now();
  const Index n = Index(system.matrix.rows);
  // From zero: the screen height rescaled to the fixed values is no better a start (measured: the
  // same iteration counts, give or take one), the harmonic function having log-like peaks at the
  // fixed vertices that the height lacks.
  ScratchArray<double> x(n);
  for_rows(n, [&](std::size_t i) { x[i] = 0; });
  numeric::SmoothedAggregation mg(system.matrix);
  stats.setup_seconds = seconds_since(start);
  stats.attempts = 0;
  for (double tol : kTolerances) {
    if (!mg.usable()) break;
    const numeric::IterationResult it =
        numeric::conjugate_gradients(mg, system.rhs, x, tol, kMaxIterationsPerAttempt);
    stats.iterations += it.iterations;
    stats.residual = it.residual;
    ++stats.attempts;
    if (candidate.verify(x)) return true;
  }
  return false;
}

/// A sparse Cholesky factorisation: the whole solve below the multigrid's size, and the last resort
/// above it. True when the values verified; `factorised` false when the matrix is singular.
bool solve_directly(const MorseDirichletSystem& system, Candidate& candidate, MorseSolveStats& stats,
                    bool& factorised) {
  const Index n = Index(system.matrix.rows);
  bool ok = false;
  const Eigen::SparseMatrix<double> matrix = system.matrix.eigen();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
  factorised = ldlt.info() == Eigen::Success;
  if (factorised) {
    const Eigen::Map<const Eigen::VectorXd> b(system.rhs.data(), Eigen::Index(n));
    const Eigen::VectorXd x = ldlt.solve(b);
    const double b_norm = b.norm();
    stats.residual = b_norm > 0 ? (b - matrix * x).norm() / b_norm : 0;
    ok = candidate.verify(std::span<const double>(x.data(), n));
  }
  stats.direct = true;
  if (int(n) > kDirectRows) ++stats.attempts;
  return ok;
}

/// Why no solve verified, as the error a user sees.
[[noreturn]] void refuse(const Mesh& mesh, const Candidate& candidate, bool factorised, Index genus,
                         const MorseSolveStats& stats) {
  const Index components = count_components(mesh);
  if (components > 1)
    throw MorseSolveError("the mesh has " + std::to_string(components) +
                              " components: a fair Morse function needs one connected surface",
                          stats);
  if (!factorised || !candidate.finite())
    throw MorseSolveError(
        "the Morse function system of this mesh is singular or gives non-finite values even "
        "when solved directly: its geometry is degenerate",
        stats);
  const CriticalPoints& cp = candidate.critical();
  throw MorseSolveError(
      "the fair Morse function of this mesh has " + std::to_string(cp.minima) + " minima, " +
          std::to_string(cp.maxima) + " maxima and " + std::to_string(cp.saddles) +
          " saddles even after a direct solve, where 1, 1 and 2g = " + std::to_string(2 * genus) +
          " are expected: its geometry is beyond a harmonic height function in double precision "
          "(a long thin dead end, or degenerate triangles)",
      stats);
}

/// order and rank: the vertices sorted by (value, index).
void sort_by_value(MorseFunction& f) {
  const Index nv = Index(f.value.size());
  struct Key {
    double value;
    Index vertex;
    bool operator<(const Key& o) const { return value < o.value || (value == o.value && vertex < o.vertex); }
  };
  ScratchArray<Key> keys(nv);
  for_rows(nv, [&](std::size_t v) { keys[v] = {f.value[v], Index(v)}; });
  tbb::parallel_sort(keys.begin(), keys.end());
  f.order.resize(nv);
  f.rank.resize(nv);
  for_rows(nv, [&](std::size_t i) {
    f.order[i] = keys[i].vertex;
    f.rank[keys[i].vertex] = Index(i);
  });
}

}  // namespace

CriticalPoints classify_critical_points(const Mesh& mesh, std::span<const Index> rank) {
  assert(rank.size() == mesh.num_vertices());
  return classify(mesh, [rank](Index u, Index v) { return rank[u] < rank[v]; });
}

MorseDirichletSystem morse_dirichlet_system(const Mesh& mesh, Index minimum, Index maximum) {
  assert(mesh.has_corner_table() && minimum != maximum);
  MorseDirichletSystem s;
  s.unknowns = {std::min(minimum, maximum), std::max(minimum, maximum)};
  const Index n = mesh.num_vertices() - 2;
  s.rhs.resize(n);
  ScratchArray<double> cot(mesh.num_corners());
  numeric::corner_cotangents(mesh, numeric::DegenerateCorner::kFloorSine, cot);
  // Clamped: also replaces NaN.
  const auto weight = [&](Index c) {
    const double w = numeric::cotangent_edge_weight(mesh, cot, c);
    return w >= kMinWeight ? w : kMinWeight;
  };
  s.matrix = numeric::dirichlet_laplacian(
      mesh, n, s.unknowns, weight, [&](Index v) { return v == maximum ? 1.0 : 0.0; }, s.rhs);
  return s;
}

MorseFunction fair_morse_function(const Mesh& mesh, const Orientation& orientation) {
  assert(mesh.has_corner_table());
  const auto start_time = Clock::now();
  MorseSolveStats stats;
  const Index genus = checked_genus(mesh);
  const auto [minimum, maximum] = fixed_vertices(mesh, orientation);
  const MorseDirichletSystem system = morse_dirichlet_system(mesh, minimum, maximum);
  stats.assembly_seconds = seconds_since(start_time);

  Candidate candidate(mesh, system, genus, minimum, maximum);
  const auto solve_start = Clock::now();
  bool ok = system.matrix.rows > kDirectRows && solve_iteratively(system, candidate, stats);
  bool factorised = true;
  if (!ok) ok = solve_directly(system, candidate, stats, factorised);
  stats.solve_seconds = seconds_since(solve_start);
  if (!ok) refuse(mesh, candidate, factorised, genus, stats);

  // A single minimum and maximum at the fixed vertices put every value in [0, 1].
  MorseFunction result;
  result.minimum = minimum;
  result.maximum = maximum;
  result.value = std::move(candidate.value());
  sort_by_value(result);
  result.stats = stats;
  return result;
}

}  // namespace genusmap
