// Fair Morse function throughput at ~100k and ~1M faces (genus-8 plates) and on the public mesh
// suite. Prints figures; never fails. Targets: the whole topology stage of a 1M-face mesh in <= 3 s
// on 2 cores, the solve in <= 0.5x the time of the baseline measured in the same run: the same
// Dirichlet system (clamped cotangent weights, rebuilt by laplacian_systems.h) solved by Eigen's
// SimplicialLDLT, and by CHOLMOD's supernodal Cholesky when the build found it.
// Run: build/bench/morse_function_bench; with --faces N [--genus G] [--threads 2,1] [--repeats R]
// [--json FILE] one generated size for the suite (bench_report.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <Eigen/SparseCholesky>

#include "bench_main.h"
#ifdef GENUSMAP_HAVE_CHOLMOD
#include "cholmod_baseline.h"
#endif
#include "laplacian_systems.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morse_function.h"
#include "procedural.h"

using namespace genusmap;
using bench::best_seconds;
using bench::Clock;
using bench::seconds_since;

namespace {

struct Baseline {
  double assembly_seconds = 0, solve_seconds = 0;  // solve: ordering, factorisation and substitution
  std::vector<double> value;
  bool ok = false;
};

/// The engine's Dirichlet system (laplacian_systems.h) solved by a sparse direct factorisation:
/// Eigen's SimplicialLDLT, or CHOLMOD's supernodal LL^T when `cholmod`.
Baseline direct_baseline(const Mesh& mesh, Index minimum, Index maximum, bool cholmod) {
  Baseline base;
  const auto assembly_start = Clock::now();
  const bench::LaplaceSystem system = bench::morse_dirichlet_system(mesh, minimum, maximum);
  base.assembly_seconds = seconds_since(assembly_start);

  Eigen::VectorXd x;
  if (cholmod) {
#ifdef GENUSMAP_HAVE_CHOLMOD
    const bench::CholmodSolve solved = bench::cholmod_solve(system.matrix, system.rhs);
    if (!solved.ok) return base;
    base.solve_seconds = solved.seconds();
    x = solved.x.col(0);
#else
    return base;
#endif
  } else {
    const auto solve_start = Clock::now();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(system.matrix);
    if (ldlt.info() != Eigen::Success) return base;
    x = ldlt.solve(system.rhs.col(0));
    base.solve_seconds = seconds_since(solve_start);
  }
  base.value.assign(mesh.num_vertices(), 0.0);
  base.value[maximum] = 1.0;
  for (std::size_t i = 0; i < system.vertex.size(); ++i) base.value[system.vertex[i]] = x[Eigen::Index(i)];
  base.ok = true;
  return base;
}

Baseline ldlt_baseline(const Mesh& mesh, Index minimum, Index maximum) {
  return direct_baseline(mesh, minimum, maximum, false);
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

/// Times fair_morse_function on the current thread limit: cold, then the best of `repeats`.
struct Timed {
  MorseFunction f;  ///< of the best call, with its solver statistics
  double cold = 0, best = 0;
};

Timed time_morse(const Mesh& mesh, int repeats) {
  const auto run = bench::fastest_of(repeats, [&] { return fair_morse_function(mesh); });
  return {run.result, run.first_seconds, run.seconds};
}

void print_timed(const Timed& t, int repeats) {
  const MorseSolveStats& s = t.f.stats;
  std::printf("  fair_morse_function   cold %.3f s, best of %d %.3f s\n", t.cold, repeats, t.best);
  std::printf("    assembly            %.3f s\n", s.assembly_seconds);
  std::printf("    multigrid setup     %.3f s\n", s.setup_seconds);
  std::printf("    solve (with setup)  %.3f s, %d CG iterations, residual %.1e, %d attempt(s)%s\n",
              s.solve_seconds, s.iterations, s.residual, s.attempts, s.direct ? ", direct" : "");
  std::printf("    verification, sort  %.3f s (the rest)\n", t.best - s.assembly_seconds - s.solve_seconds);
}

/// The direct solves of the same system, printed against genusmap's solve; given to `report`
/// (for the suite) when there is one. Returns the SimplicialLDLT time (0 when it failed).
double direct_baselines(const Mesh& mesh, const Timed& t, int repeats, bench::Report* report) {
  double ldlt_seconds = 0;
  const std::string genusmap_solve =
      std::string("fair_morse_function's solve (") +
      (t.f.stats.direct ? "SimplicialLDLT: the engine solves this size directly"
                        : "multigrid-preconditioned CG") +
      ", verification included, assembly excluded), 2 threads";
  for (const bool cholmod : {false, true}) {
#ifndef GENUSMAP_HAVE_CHOLMOD
    if (cholmod) {
      std::printf("  baseline CHOLMOD: not found at configure time (libsuitesparse-dev), not measured\n");
      if (report) report->note("CHOLMOD baseline not built (libsuitesparse-dev missing at configure time)");
      continue;
    }
#endif
    const char* peer = cholmod ? "CHOLMOD supernodal" : "SimplicialLDLT";
    Baseline base;
    for (int i = 0; i < repeats; ++i) {
      Baseline b = direct_baseline(mesh, t.f.minimum, t.f.maximum, cholmod);
      if (i == 0 || (b.ok && b.solve_seconds < base.solve_seconds)) base = std::move(b);
    }
    if (!base.ok) {
      std::printf("  baseline %s failed to factorise\n", peer);
      continue;
    }
    if (!cholmod) ldlt_seconds = base.solve_seconds;
    double largest = 0;
    for (Index v = 0; v < mesh.num_vertices(); ++v)
      largest = std::max(largest, std::abs(base.value[v] - t.f.value[v]));
    const CriticalPoints base_cp = classify_critical_points(mesh, ranks_of(base.value));
    std::printf("  baseline: assembly %.3f s, %s %.3f s (%u minima, %u maxima)\n", base.assembly_seconds,
                peer, base.solve_seconds, base_cp.minima, base_cp.maxima);
    std::printf("  solve / %s %.3f%s; max |f - f_%s| = %.1e\n", peer,
                t.f.stats.solve_seconds / base.solve_seconds, cholmod ? "" : " (target <= 0.5)",
                cholmod ? "CHOLMOD" : "LDLT", largest);
    if (report) {
      char check[160];
      std::snprintf(check, sizeof check,
                    "%zu unknowns; max |f - f_peer| %.1e; peer's f: %u minima, %u maxima, %u saddles",
                    std::size_t(mesh.num_vertices()) - 2, largest, base_cp.minima, base_cp.maxima,
                    base_cp.saddles);
      report->baseline(std::string("Morse Laplacian: ") + (cholmod ? "CHOLMOD" : "SimplicialLDLT"),
                       genusmap_solve, t.f.stats.solve_seconds,
                       std::string(peer) + " of the same Dirichlet system (ordering, factorisation, solve)",
                       base.solve_seconds, check);
    }
  }
  return ldlt_seconds;
}

Figures run_generated(int genus, Index target_faces, int repeats, bool with_single_thread) {
  Figures fig;
  Mesh mesh = make_genus_surface(genus, target_faces);
  mesh.build_corner_table();
  fig.faces = mesh.num_faces();
  fig.vertices = mesh.num_vertices();
  std::printf("\ngenus-%d plate: %u faces, %u vertices\n", genus, fig.faces, fig.vertices);
  const Timed t = time_morse(mesh, repeats);
  fig.cold = t.cold;
  fig.best = t.best;
  fig.solve = t.f.stats.solve_seconds;
  print_timed(t, repeats);
  CriticalPoints cp;
  const double classify = best_seconds(3, [&] { cp = classify_critical_points(mesh, t.f.rank); });
  std::printf("  classify_critical_points %.4f s: %u minima, %u maxima, %u saddles\n", classify, cp.minima,
              cp.maxima, cp.saddles);
  if (with_single_thread) {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const double t1 = best_seconds(1, [&] { fair_morse_function(mesh); });
    std::printf("  one thread            %.3f s (%.2fx from %d threads)\n", t1, t1 / fig.best,
                tbb::info::default_concurrency());
  }
  fig.ldlt = direct_baselines(mesh, t, 1, nullptr);
  return fig;
}

/// One size for the suite, on each of options.threads; the direct solves with 2 threads.
void run_size(const bench::SuiteOptions& options) {
  const int genus = options.genus_or(8);
  const int repeats = options.repeats_or(3);
  Mesh mesh = make_genus_surface(genus, options.faces);
  mesh.build_corner_table();
  const double faces = mesh.num_faces();
  std::printf("\ngenus-%d plate: %u faces, %u vertices\n", genus, mesh.num_faces(), mesh.num_vertices());
  bench::Report report("morse_function_bench", faces);
  bench::for_each_thread_count(options, [&](int threads) {
    std::printf("%d thread%s\n", threads, bench::plural(threads));
    const Timed t = time_morse(mesh, repeats);
    print_timed(t, repeats);
    const double classify = best_seconds(3, [&] { classify_critical_points(mesh, t.f.rank); });
    report.stage_seconds("fair Morse function (whole call)", faces, threads, t.best);
    report.stage_seconds("Morse solve (AMG + CG, verified)", faces, threads, t.f.stats.solve_seconds);
    report.stage_seconds("classify critical points", faces, threads, classify);
    report.json()["solver"][std::to_string(threads)] = {
        {"iterations", t.f.stats.iterations},       {"residual", t.f.stats.residual},
        {"attempts", t.f.stats.attempts},           {"direct", t.f.stats.direct},
        {"setup_seconds", t.f.stats.setup_seconds}, {"assembly_seconds", t.f.stats.assembly_seconds}};
    if (threads == 2) direct_baselines(mesh, t, repeats, &report);
  });
  report.json()["genus"] = genus;
  report.json()["repeats"] = repeats;
  report.write(options.json);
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
      MorseSolveStats stats;  // of the fastest solve
      for (int i = 0; i < 3; ++i) {
        f = fair_morse_function(mesh);
        if (i == 0 || f.stats.solve_seconds < stats.solve_seconds) stats = f.stats;
      }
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

int main(int argc, char** argv) {
  return bench::suite_main("morse_function_bench", argc, argv, run_size, [](const bench::SuiteOptions&) {
    std::printf("fair Morse function bench, %d threads\n", tbb::info::default_concurrency());
    const Figures small = run_generated(8, 100'000, 5, false);
    const Figures large = run_generated(8, 1'000'000, 3, true);
    std::printf("\nscaling 100k -> 1M faces (x%.1f): fair_morse_function x%.1f, solve x%.1f, LDLT x%.1f\n",
                double(large.faces) / small.faces, large.best / small.best, large.solve / small.solve,
                small.ldlt > 0 ? large.ldlt / small.ldlt : 0.0);
    run_suite();
  });
}
