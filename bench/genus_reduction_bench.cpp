// Genus reduction throughput (seed s.5): reduce_genus() on generated tori of about 100k and 1M
// faces with one meridian, and on chains of tori (genus g, one meridian per handle). Prints
// figures; never fails. Baseline in the same run: the bare topology edit (copy, cut_along_loop,
// fill_boundary_loop with fan_patch), i.e. what reduce_genus adds is its checks and the scaffold.
// Figures are best of 5 with freed memory kept by the allocator (see main). With --faces N
// [--threads 2,1] [--json FILE]: the torus of N faces only, for the suite (bench_report.h).
#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <tbb/global_control.h>

#include "bench_main.h"
#include "fixtures.h"
#include "genus_reduction.h"
#include "mesh.h"
#include "procedural.h"

using namespace genusmap;
using bench::best_seconds;
using bench::peak_rss_mib;

namespace {

struct Fixture {
  std::string name;
  Mesh mesh;
  std::vector<std::vector<Index>> loops;
};

Fixture torus_chain(Index genus, Index nu, Index nv) {
  test::TorusChain chain = test::torus_chain(genus, nu, nv);
  return {"chain of " + std::to_string(genus) + " tori", std::move(chain.mesh), std::move(chain.meridians)};
}

Fixture torus(Index target_faces) {
  // nu x nv quads, nu = 2 nv: 2 nu nv = target faces.
  const Index nv = Index(std::lround(std::sqrt(target_faces / 4.0)));
  Fixture f;
  f.mesh = make_torus(2.0, 0.7, 2 * nv, nv);
  f.mesh.build_corner_table();
  f.loops.emplace_back();
  for (Index j = 0; j < nv; ++j) f.loops[0].push_back(nv / 2 * nv + j);
  f.name = "torus, one meridian";
  return f;
}

/// The bare edit reduce_genus() builds on: no checks, a one-vertex fan per hole.
Mesh cut_and_fan(const Mesh& mesh, const std::vector<std::vector<Index>>& loops) {
  Mesh out = mesh;
  for (const auto& loop : loops) out.cut_along_loop(loop);
  for (const auto& hole : out.boundary_loops()) out.fill_boundary_loop(hole, Mesh::fan_patch(out, hole));
  return out;
}

double min_scaffold_angle_degrees(const GenusReduction& r) {
  double smallest = 180;
  for (Index f = 0; f < r.mesh.num_faces(); ++f) {
    if (!r.scaffold_face[f]) continue;
    for (Index k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = r.mesh.position(r.mesh.vertex(3 * f + k));
      const Eigen::Vector3d u = (r.mesh.position(r.mesh.vertex(3 * f + (k + 1) % 3)) - p).normalized();
      const Eigen::Vector3d v = (r.mesh.position(r.mesh.vertex(3 * f + (k + 2) % 3)) - p).normalized();
      smallest = std::min(smallest, std::acos(std::clamp(u.dot(v), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  }
  return smallest;
}

void run(const Fixture& f) {
  const Index faces = f.mesh.num_faces();
  Index loop_vertices = 0;
  for (const auto& loop : f.loops) loop_vertices += Index(loop.size());
  GenusReduction result;
  const double all_threads = best_seconds(5, [&] { result = reduce_genus(f.mesh, f.loops); });
  double one_thread = 0;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    one_thread = best_seconds(5, [&] { reduce_genus(f.mesh, f.loops); });
  }
  const double baseline = best_seconds(5, [&] { cut_and_fan(f.mesh, f.loops); });
  const Index scaffold_faces = result.mesh.num_faces() - faces;
  std::printf("%s: %u faces, %zu loop(s), %u loop vertices\n", f.name.c_str(), faces, f.loops.size(),
              loop_vertices);
  std::printf("  reduce_genus, all threads   %8.4f s  %7.2f M input faces/s\n", all_threads,
              faces / all_threads / 1e6);
  std::printf("  reduce_genus, 1 thread      %8.4f s  %7.2f M input faces/s  (parallel speed-up %.2fx)\n",
              one_thread, faces / one_thread / 1e6, one_thread / all_threads);
  std::printf("  baseline: cut + fan fill    %8.4f s  (reduce_genus takes %.2fx the bare edit)\n", baseline,
              all_threads / baseline);
  std::printf("  scaffold                    %8u faces (%.2f%% of the result), smallest angle %.1f degrees\n",
              scaffold_faces, 100.0 * scaffold_faces / result.mesh.num_faces(),
              min_scaffold_angle_degrees(result));
  std::fflush(stdout);
}

/// Before either run: the allocator's settings and the header line.
void prepare() {
  // Keep freed memory in the process: otherwise every repetition pays first-touch page faults on
  // fresh pages for the mesh copy, which on a virtual machine cost more than the work measured.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  std::printf("genusmap genus reduction bench (%u hardware threads)\n",
              std::max(1u, std::thread::hardware_concurrency()));
}

/// One size for the suite: the torus with one meridian on each of options.threads. Best of 5 at
/// least: a single reduction is short.
void run_size(const bench::SuiteOptions& options) {
  prepare();
  if (options.faces < 100) throw std::invalid_argument("a torus needs 100 faces at least");
  const Fixture f = torus(options.faces);
  const int repeats = std::max(5, options.repeats);
  const double faces = f.mesh.num_faces();
  bench::Report report("genus_reduction_bench", faces);
  bench::for_each_thread_count(options, [&](int threads) {
    const double seconds = best_seconds(repeats, [&] { reduce_genus(f.mesh, f.loops); });
    std::printf("%s: %.0f faces, reduce_genus on %d thread%s %.4f s\n", f.name.c_str(), faces, threads,
                bench::plural(threads), seconds);
    report.stage_seconds("reduce_genus (torus, 1 loop)", faces, threads, seconds);
    if (threads == 2) {
      const double baseline = best_seconds(repeats, [&] { cut_and_fan(f.mesh, f.loops); });
      std::printf("  baseline: cut + fan fill %.4f s\n", baseline);
      report.baseline("genus reduction vs cut + fan fill", "reduce_genus, 2 threads", seconds,
                      "the bare edit: copy, cut_along_loop, fill_boundary_loop with fan_patch", baseline,
                      "same mesh and loop; reduce_genus adds its checks and the scaffold disks");
    }
  });
  report.write(options.json);
}

void run_default(const bench::SuiteOptions&) {
  prepare();
  for (Index faces : {100'000u, 1'000'000u}) run(torus(faces));
  // Several loops: g handles of about faces / g each.
  for (const auto& [genus, faces] : {std::pair<Index, Index>{8, 100'000}, {8, 1'000'000}, {32, 1'000'000}}) {
    const Index nv = Index(std::lround(std::sqrt(faces / genus / 4.0)));
    run(torus_chain(genus, 2 * nv, nv));
  }
  std::printf("peak memory of this run %.1f MiB\n", peak_rss_mib());
}

}  // namespace

int main(int argc, char** argv) {
  return bench::suite_main("genus_reduction_bench", argc, argv, run_size, run_default);
}
