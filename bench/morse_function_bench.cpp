// Fair Morse function throughput at ~100k and ~1M faces (genus-8 plates) and on the public mesh
// suite. Prints figures; never fails. Targets: the whole topology stage of a 1M-face mesh in <= 3 s
// on 2 cores, the solve in <= 0.5x the time of the baseline measured in the same run: the same
// Dirichlet system (clamped cotangent weights, assembled here from Eigen triplets) solved by Eigen's
// SimplicialLDLT. Run: build/bench/morse_function_bench
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/SparseCholesky>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "bench_timing.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morse_function.h"
#include "procedural.h"

using namespace genusmap;
using bench::Clock;
using bench::best_seconds;
using bench::peak_rss_mib;
using bench::seconds_since;

namespace {

struct Baseline {
  double assembly_seconds = 0, solve_seconds = 0;  // solve: factorisation and substitution
  std::vector<double> value;
  bool ok = false;
};

/// The textbook route: clamped cotangent weights (as morse_function.cpp documents them) into Eigen
/// triplets, the fixed rows and columns eliminated, SimplicialLDLT.
Baseline ldlt_baseline(const Mesh& mesh, Index minimum, Index maximum) {
  Baseline base;
  const auto assembly_start = Clock::now();
  const Index nv = mesh.num_vertices();
  auto cot = [&](Index c) {
    const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
    const Eigen::Vector3d e1 = mesh.position(mesh.vertex(Mesh::next(c))) - p;
    const Eigen::Vector3d e2 = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
    return e1.dot(e2) / std::max(e1.cross(e2).norm(), 1e-10 * e1.norm() * e2.norm());
  };
  std::vector<Index> unknown(nv, kInvalid);
  Index n = 0;
  for (Index v = 0; v < nv; ++v)
    if (v != minimum && v != maximum) unknown[v] = n++;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(std::size_t(mesh.num_corners()) * 2);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index from = mesh.vertex(Mesh::next(c)), to = mesh.vertex(Mesh::prev(c));
    if (unknown[from] == kInvalid) continue;
    const double w = std::max(0.5 * (cot(c) + cot(mesh.opposite(c))), 1e-6);
    triplets.emplace_back(unknown[from], unknown[from], w);
    if (unknown[to] != kInvalid)
      triplets.emplace_back(unknown[from], unknown[to], -w);
    else if (to == maximum)
      b[unknown[from]] += w;
  }
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.setFromTriplets(triplets.begin(), triplets.end());
  base.assembly_seconds = seconds_since(assembly_start);

  const auto solve_start = Clock::now();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
  if (ldlt.info() != Eigen::Success) return base;
  const Eigen::VectorXd x = ldlt.solve(b);
  base.solve_seconds = seconds_since(solve_start);
  base.value.assign(nv, 0.0);
  base.value[maximum] = 1.0;
  for (Index v = 0; v < nv; ++v)
    if (unknown[v] != kInvalid) base.value[v] = x[unknown[v]];
  base.ok = true;
  return base;
}

std::vector<Index> ranks_of(const std::vector<double>& value) {
  std::vector<Index> order(value.size());
  for (Index v = 0; v < order.size(); ++v) order[v] = v;
  std::sort(order.begin(), order.end(),
            [&](Index a, Index b) { return value[a] < value[b] || (value[a] == value[b] && a < b); });
  std::vector<Index> rank(value.size());
  for (Index i = 0; i < order.size(); ++i) rank[order[i]] = i;
  return rank;
}

struct Figures {
  Index faces = 0, vertices = 0;
  double cold = 0, best = 0, solve = 0, ldlt = 0;
};

Figures run_generated(Index target_faces, int repeats, bool with_single_thread) {
  Figures fig;
  Mesh mesh = make_genus_surface(8, target_faces);
  mesh.build_corner_table();
  fig.faces = mesh.num_faces();
  fig.vertices = mesh.num_vertices();
  std::printf("\ngenus-8 plate: %u faces, %u vertices\n", fig.faces, fig.vertices);

  // The first call pays for fresh memory, as a pipeline run does.
  auto start = Clock::now();
  MorseFunction f = fair_morse_function(mesh);
  fig.cold = seconds_since(start);
  MorseSolveStats stats = last_morse_solve_stats();
  MorseSolveStats best_stats = stats;
  fig.best = fig.cold;
  for (int i = 1; i < repeats; ++i) {
    start = Clock::now();
    f = fair_morse_function(mesh);
    const double t = seconds_since(start);
    if (t < fig.best) {
      fig.best = t;
      best_stats = last_morse_solve_stats();
    }
  }
  fig.solve = best_stats.solve_seconds;
  CriticalPoints cp;
  const double classify = best_seconds(3, [&] { cp = classify_critical_points(mesh, f.rank); });
  std::printf("  fair_morse_function   cold %.3f s, best of %d %.3f s\n", fig.cold, repeats, fig.best);
  std::printf("    assembly            %.3f s\n", best_stats.assembly_seconds);
  std::printf("    multigrid setup     %.3f s\n", best_stats.setup_seconds);
  std::printf("    solve (with setup)  %.3f s, %d CG iterations, residual %.1e, %d attempt(s)%s\n",
              best_stats.solve_seconds, best_stats.iterations, best_stats.residual, best_stats.attempts,
              best_stats.direct ? ", direct" : "");
  std::printf("    verification, sort  %.3f s (the rest)\n",
              fig.best - best_stats.assembly_seconds - best_stats.solve_seconds);
  std::printf("  classify_critical_points %.4f s: %u minima, %u maxima, %u saddles\n", classify, cp.minima,
              cp.maxima, cp.saddles);
  if (with_single_thread) {
    tbb::task_arena one(1);
    const double t1 = best_seconds(1, [&] { one.execute([&] { fair_morse_function(mesh); }); });
    std::printf("  one thread            %.3f s (%.2fx from %d threads)\n", t1, t1 / fig.best,
                tbb::info::default_concurrency());
  }

  const Baseline base = ldlt_baseline(mesh, f.minimum, f.maximum);
  if (!base.ok) {
    std::printf("  baseline SimplicialLDLT failed to factorise\n");
    return fig;
  }
  fig.ldlt = base.solve_seconds;
  double largest = 0;
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    largest = std::max(largest, std::abs(base.value[v] - f.value[v]));
  const CriticalPoints base_cp = classify_critical_points(mesh, ranks_of(base.value));
  std::printf("  baseline: triplet assembly %.3f s, SimplicialLDLT %.3f s (%u minima, %u maxima)\n",
              base.assembly_seconds, base.solve_seconds, base_cp.minima, base_cp.maxima);
  std::printf("  solve / LDLT          %.3f (target <= 0.5); max |f - f_LDLT| = %.1e\n", fig.solve / fig.ldlt,
              largest);
  return fig;
}

void run_suite() {
#ifdef GENUSMAP_SHARED_MESHES
  const std::filesystem::path folder = GENUSMAP_SHARED_MESHES;
#else
  const std::filesystem::path folder;  // the build did not say where ../shared/meshes is
#endif
  if (folder.empty() || !std::filesystem::is_directory(folder)) {
    std::printf("\n../shared/meshes is absent: suite skipped\n");
    return;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().extension() != ".md") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  std::printf("\npublic suite (closed meshes)\n");
  std::printf("  %-20s %7s %3s %9s %6s %5s %9s %9s %7s\n", "mesh", "verts", "g", "solve s", "iters", "tries",
              "LDLT s", "ratio", "crit");
  for (const auto& file : files) {
    try {
      Mesh mesh = io::read_mesh(file).mesh;
      const TopologyReport report = validate_mesh(mesh);
      if (!closed_surface_defect(report).empty()) continue;
      mesh.build_corner_table();
      MorseFunction f;
      MorseSolveStats stats;
      best_seconds(3, [&] {
        f = fair_morse_function(mesh);
        const MorseSolveStats s = last_morse_solve_stats();
        if (stats.solve_seconds == 0 || s.solve_seconds < stats.solve_seconds) stats = s;
      });
      const CriticalPoints cp = classify_critical_points(mesh, f.rank);
      double ldlt = 1e30;
      for (int i = 0; i < 3; ++i)
        ldlt = std::min(ldlt, ldlt_baseline(mesh, f.minimum, f.maximum).solve_seconds);
      std::printf("  %-20s %7u %3d %9.4f %6d %5d %9.4f %9.2f %2u/%u/%u%s\n", file.filename().string().c_str(),
                  mesh.num_vertices(), report.genus.value_or(-1), stats.solve_seconds, stats.iterations,
                  stats.attempts, ldlt, stats.solve_seconds / ldlt, cp.minima, cp.maxima, cp.saddles,
                  stats.direct ? " direct" : "");
    } catch (const std::exception& e) {
      std::printf("  %-20s failed: %s\n", file.filename().string().c_str(), e.what());
    }
  }
}

}  // namespace

int main() {
  try {
    std::printf("fair Morse function bench, %d threads\n", tbb::info::default_concurrency());
    const Figures small = run_generated(100'000, 5, false);
    const Figures large = run_generated(1'000'000, 3, true);
    std::printf("\nscaling 100k -> 1M faces (x%.1f): fair_morse_function x%.1f, solve x%.1f, LDLT x%.1f\n",
                double(large.faces) / small.faces, large.best / small.best, large.solve / small.solve,
                small.ldlt > 0 ? large.ldlt / small.ldlt : 0.0);
    run_suite();
  } catch (const std::exception& e) {
    std::printf("bench stopped: %s\n", e.what());
  }
  return 0;
}
