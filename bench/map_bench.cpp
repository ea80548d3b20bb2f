// Cross-parameterization throughput (seed s.5): the whole map -- loops, genus reduction,
// silhouettes, layout, aligned sides, embeddings, metamesh refinement and the map both ways -- of
// generated pairs of different genus, about 100k faces each (target: 1 s on 2 cores), with the
// time of every stage. Prints figures; never fails. Figures are the best of 3 runs.
#include <cstdio>
#include <string>

#include <tbb/global_control.h>

#include "bench_timing.h"
#include "cross_parameterization.h"
#include "procedural.h"

using namespace genusmap;

namespace {

void run(const char* name, int source_genus, int target_genus, Index faces, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  Mesh source = make_genus_surface(source_genus, faces), target = make_genus_surface(target_genus, faces);
  source.build_corner_table();
  target.build_corner_table();
  CrossParameterization best;
  double best_total = 1e30;
  for (int i = 0; i < 3; ++i) {
    CrossParameterization map = cross_parameterize(source, target);
    if (map.seconds.total < best_total) {
      best_total = map.seconds.total;
      best = std::move(map);
    }
  }
  const auto& s = best.seconds;
  std::printf("%s, %d thread%s: genus %d (%u faces) -> genus %d (%u faces)\n", name, threads, threads > 1 ? "s" : "",
              source_genus, source.num_faces(), target_genus, target.num_faces());
  std::printf("  total %.3f s  [target 1 s for 100k faces on 2 cores]\n", s.total);
  std::printf("  prepare both %.3f s (in parallel): source loops %.3f, reduction %.3f, silhouette %.3f; "
              "target loops %.3f, reduction %.3f, silhouette %.3f\n",
              s.prepare, s.source_loops, s.source_reduction, s.source_silhouette, s.target_loops, s.target_reduction,
              s.target_silhouette);
  std::printf("  align %.3f s, embedding %.3f s, metamesh %.3f s (%d passes, %u -> %u vertices), map %.3f s\n", s.align,
              s.embedding, s.metamesh, best.metamesh.refinement_passes, best.metamesh.source_vertices,
              best.metamesh.mesh.num_vertices(), s.map);
  const auto start = bench::Clock::now();
  const MetameshQuality q = measure_metamesh(best.metamesh, best.source, best.target);
  std::printf("  quality (not in the total, %.3f s): Hausdorff t=1 %.3f%% / %.3f%% of the diagonal, max correspondence "
              "error %.3f%%\n",
              bench::seconds_since(start), 100 * q.target_to_metamesh, 100 * q.metamesh_to_target,
              100 * best.metamesh.max_error);
}

}  // namespace

int main() {
  run("100k pair", 3, 1, 100000, 2);
  run("100k pair", 3, 1, 100000, 1);
  run("100k pair", 0, 5, 100000, 2);
  run("20k pair", 3, 1, 20000, 2);
  std::printf("peak memory %.0f MiB\n", bench::peak_rss_mib());
}
