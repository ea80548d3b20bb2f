// The whole topology stage (fair Morse function, classification, Reeb graph, pairing, Jacobi loops,
// genus reduction) at ~100k and ~1M faces on generated genus-8 surfaces, plus the shared meshes.
// Targets on 2 cores: 1M faces in <= 3 s, and <= 0.5x one Eigen SimplicialLDLT solve of the same
// clamped-cotangent Laplacian, measured here in the same run; 100k -> 1M at most 11x.
// Prints figures; never fails. With --faces N [--genus G] [--threads 2,1] [--repeats R]
// [--json FILE]: one generated size for the suite (bench_report.h).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "bench_main.h"
#include "genus_reduction.h"
#include "jacobi_loops.h"
#include "laplacian_systems.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "procedural.h"

using namespace genusmap;
using bench::Clock;
using bench::seconds_since;

namespace {

/// Baseline: the Dirichlet problem of the fair Morse function (f = 0 at the minimum, 1 at the
/// maximum, clamped cotangent weights; the engine's system, laplacian_systems.h) assembled and solved
/// by Eigen's SimplicialLDLT.
double direct_solve_seconds(const Mesh& mesh, Index minimum, Index maximum) {
  const auto start = Clock::now();
  const bench::LaplaceSystem system = bench::morse_dirichlet_system(mesh, minimum, maximum);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(system.matrix);
  const Eigen::VectorXd f = solver.solve(system.rhs.col(0));
  if (!(f.allFinite())) std::printf("  (direct solve failed)\n");
  return seconds_since(start);
}

struct Figures {
  double total = 0, solve = 0, classify = 0, reeb = 0, pairing = 0, loops = 0, reduction = 0;
};

Figures run(const std::string& name, const Mesh& input, bool with_baseline, int repeats = 1) {
  Mesh mesh = input;
  mesh.build_corner_table();
  const int genus = validate_mesh(mesh).genus.value_or(-1);
  Figures best;
  best.total = 1e30;
  TunnelLoops found;
  GenusReduction reduced;
  MorseSolveStats stats;
  for (int i = 0; i < repeats; ++i) {
    const auto start = Clock::now();
    found = find_tunnel_loops(mesh);
    const auto reduce_start = Clock::now();
    std::vector<std::vector<Index>> loops;
    for (const auto& loop : found.loops.loops) loops.push_back(loop.vertices);
    reduced = reduce_genus(found.loops.mesh, loops);
    const Figures f{seconds_since(start),       found.solve_seconds,   found.classify_seconds,
                    found.reeb_seconds,         found.pairing_seconds, found.trace_seconds,
                    seconds_since(reduce_start)};
    if (f.total < best.total) {
      best = f;
      stats = found.function.stats;
    }
  }
  std::printf("%s: %u faces, genus %d -> %zu loops, reduced genus %d\n", name.c_str(), mesh.num_faces(),
              genus, found.loops.loops.size(), validate_mesh(reduced.mesh).genus.value_or(-1));
  std::printf(
      "  solve %.3f s (%d iterations, residual %.1e, %d attempts)  classify %.3f  reeb %.3f  pairing %.4f"
      "  loops %.3f  reduction %.3f\n",
      best.solve, stats.iterations, stats.residual, stats.attempts, best.classify, best.reeb, best.pairing,
      best.loops, best.reduction);
  std::printf("  whole topology stage %.3f s (%.2f M faces/s)\n", best.total,
              mesh.num_faces() / best.total / 1e6);
  if (with_baseline) {
    const double direct = direct_solve_seconds(mesh, found.function.minimum, found.function.maximum);
    std::printf(
        "  baseline: one SimplicialLDLT solve %.3f s; topology stage / direct solve = %.2f (target <= 0.5)\n",
        direct, best.total / direct);
  }
  std::fflush(stdout);
  return best;
}

/// One size for the suite: a generated genus-g surface on each of options.threads. No direct-solve
/// baseline here: morse_function_bench times the direct solves of the same system.
void run_size(const bench::SuiteOptions& options) {
  const int genus = options.genus_or(8);
  const int repeats = options.repeats_or(3);
  const Mesh mesh = make_genus_surface(genus, options.faces);
  const std::string name = "genus-" + std::to_string(genus) + " plate " + std::to_string(mesh.num_faces());
  const double faces = mesh.num_faces();
  bench::Report report("topology_bench", faces);
  bench::for_each_thread_count(options, [&](int threads) {
    std::printf("%d thread%s\n", threads, bench::plural(threads));
    const Figures f = run(name, mesh, false, repeats);
    report.stage_seconds("fair Morse function", faces, threads, f.solve);
    report.stage_seconds("critical points", faces, threads, f.classify);
    report.stage_seconds("Reeb graph", faces, threads, f.reeb);
    report.stage_seconds("saddle pairing", faces, threads, f.pairing);
    report.stage_seconds("Jacobi loops", faces, threads, f.loops);
    report.stage_seconds("genus reduction", faces, threads, f.reduction);
    report.stage_seconds("topology total", faces, threads, f.total);
  });
  report.json()["genus"] = genus;
  report.json()["repeats"] = repeats;
  report.write(options.json);
}

void run_default(const bench::SuiteOptions&) {
  std::printf("genusmap topology bench\n");
  const Figures small = run("genus-8 plate 100k", make_genus_surface(8, 100000), true);
  const Figures large = run("genus-8 plate 1M", make_genus_surface(8, 1000000), true);
  std::printf("100k -> 1M faces: %.1fx (target <= 11x)\n", large.total / small.total);
  const std::filesystem::path shared = GENUSMAP_SHARED_MESHES;
  if (std::filesystem::is_directory(shared)) {
    for (const char* file : {"torus-25v.obj", "kitten-750v.obj", "skull-5k.obj", "3holes.off",
                             "fertility.off", "bunny-30k.obj", "armadillo-14k.obj"})
      run(file, io::read_mesh(shared / file).mesh, false);
  } else {
    std::printf("shared meshes: skipped (../shared/meshes is absent)\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  return bench::suite_main("topology_bench", argc, argv, bench::with_peak_memory(run_size), run_default);
}
