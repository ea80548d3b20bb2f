// Cross-parameterization throughput (seed s.5): the whole map -- loops, genus reduction,
// silhouettes, layout, aligned sides, embeddings, metamesh refinement and the map both ways -- of
// generated pairs of different genus, about 100k faces each (target: 1 s on 2 cores), with the
// time of every stage. Prints figures; never fails. Figures are the best of 3 runs.
// With --faces N (the suite, bench_report.h): the genus-3 -> genus-1 pair (--genus G: G -> 1) of N
// faces on --threads (2 and 1), best of --repeats, and the baseline of the embedding stage: the
// same Tutte systems of the source's patches (matrix and both right-hand sides) solved by CHOLMOD
// against the engine's embed_patches, both on 2 threads with the patches in parallel. The
// embedding stage's time includes the distortion optimisation after the Tutte solve and the
// composite map's (printed apart).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "bench_main.h"
#include "cross_parameterization.h"
#include "laplacian_systems.h"
#include "patch_embedding.h"
#ifdef GENUSMAP_HAVE_CHOLMOD
#include "cholmod_baseline.h"
#endif

using namespace genusmap;

namespace {

CrossParameterization best_map(const Mesh& source, const Mesh& target, int threads, int repeats) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  CrossParameterization best;
  double best_total = 1e30;
  for (int i = 0; i < repeats; ++i) {
    CrossParameterization map = cross_parameterize(source, target);
    if (map.seconds.total < best_total) {
      best_total = map.seconds.total;
      best = std::move(map);
    }
  }
  return best;
}

void print(const char* name, const CrossParameterization& best, int threads, int source_genus,
           int target_genus, const Mesh& source, const Mesh& target) {
  const auto& s = best.seconds;
  std::printf("%s, %d thread%s: genus %d (%u faces) -> genus %d (%u faces)\n", name, threads,
              bench::plural(threads), source_genus, source.num_faces(), target_genus, target.num_faces());
  std::printf("  total %.3f s  [target 1 s for 100k faces on 2 cores]\n", s.total);
  std::printf(
      "  prepare both %.3f s (in parallel): source loops %.3f, reduction %.3f, silhouette %.3f; "
      "target loops %.3f, reduction %.3f, silhouette %.3f\n",
      s.prepare, s.source_loops, s.source_reduction, s.source_silhouette, s.target_loops, s.target_reduction,
      s.target_silhouette);
  std::printf(
      "  align %.3f s, embedding %.3f s (of it: distortion optimisation %.3f s, composite %.3f s), metamesh "
      "%.3f s (%d passes, %u -> %u vertices), map %.3f s\n",
      s.align, s.embedding, s.embedding_optimization, s.composite_optimization, s.metamesh,
      best.metamesh.refinement_passes, best.metamesh.source_vertices, best.metamesh.mesh.num_vertices(),
      s.map);
  std::fflush(stdout);
}

void run(const char* name, int source_genus, int target_genus, Index faces, int threads) {
  const bench::GeneratedPair pair = bench::generated_pair(source_genus, target_genus, faces);
  const Mesh &source = pair.source, &target = pair.target;
  const CrossParameterization best = best_map(source, target, threads, 3);
  print(name, best, threads, source_genus, target_genus, source, target);
  const auto start = bench::Clock::now();
  const MetameshQuality q = measure_metamesh(best.metamesh, best.source, best.target);
  std::printf(
      "  quality (not in the total, %.3f s): Hausdorff t=1 %.3f%% / %.3f%% of the diagonal, max "
      "correspondence "
      "error %.3f%%\n",
      bench::seconds_since(start), 100 * q.target_to_metamesh, 100 * q.metamesh_to_target,
      100 * best.metamesh.max_error);
}

/// The embedding stage's baseline: CHOLMOD on the Tutte systems of `m`'s patches, against the
/// engine's embed_patches on the same mesh and partition (whole call: assembly, ordering,
/// factorisation, solve and its checks; CHOLMOD: ordering, factorisation and solve, the assembly
/// excluded), both with the patches in parallel on 2 threads.
void embedding_baseline(const ParameterizedMesh& m, int repeats, bench::Report& report) {
#ifdef GENUSMAP_HAVE_CHOLMOD
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  const std::size_t patches = m.partition.patches.size();
  const double genusmap_seconds =
      bench::best_seconds(repeats, [&] { (void)embed_patches(m.mesh(), m.partition); });
  // The map's embedding is optimised after the Tutte solve: compare with the Tutte solve itself.
  const MeshEmbedding tutte = embed_patches(m.mesh(), m.partition);
  const auto assembly_start = bench::Clock::now();
  std::vector<bench::LaplaceSystem> systems(patches);
  tbb::parallel_for(std::size_t(0), patches, [&](std::size_t p) {
    systems[p] = bench::tutte_system(m.mesh(), m.partition, tutte, p);
  });
  const double assembly_seconds = bench::seconds_since(assembly_start);
  std::vector<bench::CholmodSolve> solved(patches);
  const double cholmod_seconds = bench::best_seconds(repeats, [&] {
    tbb::parallel_for(std::size_t(0), patches, [&](std::size_t p) {
      solved[p] = bench::cholmod_solve(systems[p].matrix, systems[p].rhs);
    });
  });
  // Same systems: the solutions agree with the engine's embedding of every cotangent patch.
  double largest = 0;
  std::size_t unknowns = 0, nonzeros = 0, mean_value_patches = 0;
  bool ok = true;
  for (std::size_t p = 0; p < patches; ++p) {
    unknowns += systems[p].vertex.size();
    nonzeros += systems[p].matrix.nonZeros();
    ok = ok && solved[p].ok;
    if (tutte.patches[p].weights != PatchWeights::kCotangent) {
      ++mean_value_patches;  // embedded again with mean-value weights: another system
      continue;
    }
    for (std::size_t i = 0; solved[p].ok && i < systems[p].vertex.size(); ++i) {
      const Eigen::Vector2d engine = tutte.vertex_uv[systems[p].vertex[i]];
      largest =
          std::max(largest, (engine - solved[p].x.row(Eigen::Index(i)).transpose()).cwiseAbs().maxCoeff());
    }
  }
  double analyze = 0, factorize = 0, solve = 0;
  for (const auto& s : solved) {
    analyze += s.analyze_seconds;
    factorize += s.factorize_seconds;
    solve += s.solve_seconds;
  }
  char check[256];
  std::snprintf(check, sizeof check,
                "%zu unknowns, %zu nonzeros in %zu patches; max |uv - uv_CHOLMOD| %.1e%s%s", unknowns,
                nonzeros, patches, largest, mean_value_patches ? " (mean-value patches skipped)" : "",
                ok ? "" : "; CHOLMOD FAILED on a patch");
  std::printf(
      "  baseline, embedding of the source's %zu patches (2 threads): genusmap embed_patches %.3f s; CHOLMOD "
      "supernodal %.3f s (analyze %.3f, factorize %.3f, solve %.3f, summed over patches), assembly %.3f s "
      "not "
      "counted; CHOLMOD / genusmap = %.2fx\n    %s\n",
      patches, genusmap_seconds, cholmod_seconds, analyze, factorize, solve, assembly_seconds,
      cholmod_seconds / genusmap_seconds, check);
  report.baseline("Tutte systems: CHOLMOD",
                  "embed_patches of the source's prepared mesh, 2 threads (whole call)", genusmap_seconds,
                  "CHOLMOD supernodal LL^T of the same systems, patches in parallel (assembly excluded)",
                  cholmod_seconds, check);
#else
  (void)m, (void)repeats;
  std::printf("  baseline: CHOLMOD not found at configure time (libsuitesparse-dev), not measured\n");
  report.note("CHOLMOD baseline not built (libsuitesparse-dev missing at configure time)");
#endif
}

void run_size(const bench::SuiteOptions& options) {
  const bench::SuitePair pair = bench::suite_pair(options);
  const int repeats = options.repeats_or(3);
  bench::Report report("map_bench", pair.faces);
  for (const int threads : options.threads) {
    const CrossParameterization best = best_map(pair.meshes.source, pair.meshes.target, threads, repeats);
    print(pair.name.c_str(), best, threads, pair.source_genus, pair.target_genus, pair.meshes.source,
          pair.meshes.target);
    const auto& t = best.seconds;
    report.stage_seconds("prepare (loops, reduction, silhouettes)", pair.faces, threads, t.prepare);
    report.stage_seconds("align sides", pair.faces, threads, t.align);
    report.stage_seconds("embedding (Tutte + optimisation, both meshes)", pair.faces, threads, t.embedding);
    report.stage_seconds("embedding distortion optimisation (slower mesh)", pair.faces, threads,
                         t.embedding_optimization);
    report.stage_seconds("composite map optimisation", pair.faces, threads, t.composite_optimization);
    report.stage_seconds("metamesh", pair.faces, threads, t.metamesh);
    report.stage_seconds("map both ways", pair.faces, threads, t.map);
    report.stage_seconds("map total", pair.faces, threads, t.total);
    report.json()["prepare"][std::to_string(threads)] = {
        {"source_loops", t.source_loops},           {"source_reduction", t.source_reduction},
        {"source_silhouette", t.source_silhouette}, {"target_loops", t.target_loops},
        {"target_reduction", t.target_reduction},   {"target_silhouette", t.target_silhouette}};
    report.json()["metamesh"] = {{"vertices", best.metamesh.mesh.num_vertices()},
                                 {"faces", best.metamesh.mesh.num_faces()},
                                 {"refinement_passes", best.metamesh.refinement_passes}};
    if (threads == 2) embedding_baseline(best.source, repeats, report);
  }
  report.json()["repeats"] = repeats;
  report.write(options.json);
}

void run_default(const bench::SuiteOptions&) {
  run("100k pair", 3, 1, 100000, 2);
  run("100k pair", 3, 1, 100000, 1);
  run("100k pair", 0, 5, 100000, 2);
  run("20k pair", 3, 1, 20000, 2);
}

}  // namespace

int main(int argc, char** argv) {
  return bench::suite_main("map_bench", argc, argv, bench::with_peak_memory(run_size),
                           bench::with_peak_memory(run_default));
}
