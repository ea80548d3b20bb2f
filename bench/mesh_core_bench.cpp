// Import and connectivity throughput of the mesh core, at 100k and 1M faces (generated tori).
// Prints figures; never fails. Targets: corner table of 1M faces in <= 0.3 s on 2 cores, core
// arrays <= 100 bytes per face. Baseline in the same run: edge matching by sorting edge keys.
// With --faces N [--threads 2,1] [--json FILE]: one size for the suite (bench_report.h).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <tuple>

#include <tbb/global_control.h>
#include <tbb/parallel_sort.h>

#include "bench_main.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "procedural.h"

using namespace genusmap;
using bench::best_seconds;
using bench::Clock;
using bench::peak_rss_mib;
using bench::seconds_since;

namespace {

/// The textbook alternative: sort (min, max, corner) keys, pair neighbours.
std::vector<Index> opposites_by_sorting(const Mesh& mesh) {
  using Key = std::tuple<Index, Index, Index>;
  std::vector<Key> keys(mesh.num_corners());
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Index a = mesh.vertex(Mesh::next(c)), b = mesh.vertex(Mesh::prev(c));
    keys[c] = {std::min(a, b), std::max(a, b), c};
  }
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<Index> opposite(mesh.num_corners(), kInvalid);
  for (std::size_t i = 0; i + 1 < keys.size(); ++i)
    if (std::get<0>(keys[i]) == std::get<0>(keys[i + 1]) &&
        std::get<1>(keys[i]) == std::get<1>(keys[i + 1])) {
      opposite[std::get<2>(keys[i])] = std::get<2>(keys[i + 1]);
      opposite[std::get<2>(keys[i + 1])] = std::get<2>(keys[i]);
      ++i;
    }
  return opposite;
}

/// A torus of about target_faces faces: nu x nv quads, nu = 2 nv, 2 nu nv = target faces.
Mesh torus(Index target_faces) {
  const Index nv = Index(std::lround(std::sqrt(target_faces / 4.0)));
  return make_torus(2.0, 0.7, 2 * nv, nv);
}

std::filesystem::path temporary_obj(Index faces) {
  return std::filesystem::temp_directory_path() /
         ("genusmap-bench-" + std::to_string(faces) + "-" + std::to_string(getpid()) + ".obj");
}

void run_size(Index target_faces) {
  const Mesh generated = torus(target_faces);
  const Index faces = generated.num_faces();
  const auto path = temporary_obj(faces);
  io::write_mesh(generated, path);
  const double file_mib = std::filesystem::file_size(path) / 1048576.0;

  Mesh mesh;
  Index welded = 0;
  const double import_s = best_seconds(1, [&] {
    io::ImportedMesh in = io::read_mesh(path);
    welded = in.welded_vertices;
    mesh = std::move(in.mesh);
  });
  std::filesystem::remove(path);

  const double build_2 = best_seconds(5, [&] { mesh.build_corner_table(); });
  double build_1 = 0;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    build_1 = best_seconds(3, [&] { mesh.build_corner_table(); });
  }
  const double sort_s = best_seconds(3, [&] { opposites_by_sorting(mesh); });
  const double validate_s = best_seconds(3, [&] { validate_mesh(mesh); });
  const TopologyReport topology = validate_mesh(mesh);

  std::printf("faces %u (vertices %u, OBJ %.1f MiB, genus %d, welded %u)\n", faces, mesh.num_vertices(),
              file_mib, topology.genus.value_or(-1), welded);
  std::printf("  import (Assimp + weld)      %8.3f s  %6.2f M faces/s\n", import_s, faces / import_s / 1e6);
  std::printf("  corner table, 2 threads     %8.3f s  %6.2f M faces/s\n", build_2, faces / build_2 / 1e6);
  std::printf("  corner table, 1 thread      %8.3f s  %6.2f M faces/s  (parallel speed-up %.2fx)\n", build_1,
              faces / build_1 / 1e6, build_1 / build_2);
  std::printf("  baseline: sorted edge keys  %8.3f s  (corner table is %.1fx faster)\n", sort_s,
              sort_s / build_2);
  std::printf("  validation report           %8.3f s  %6.2f M faces/s\n", validate_s,
              faces / validate_s / 1e6);
  std::printf("  core arrays                 %8.1f bytes/face (target <= 100)\n",
              double(mesh.memory_bytes()) / faces);
  std::printf("  peak memory of this run     %8.1f MiB\n", peak_rss_mib());
  std::fflush(stdout);
}

/// One size for the suite, in this process (the suite runs one process per size and thread count).
void suite_size(const bench::SuiteOptions& options) {
  const Mesh generated = torus(options.faces);
  const Index faces = generated.num_faces();
  const auto path = temporary_obj(faces);
  io::write_mesh(generated, path);
  const int repeats = options.repeats_or(3);
  bench::Report report("mesh_core_bench", faces);
  bench::for_each_thread_count(options, [&](int threads) {
    Mesh mesh;
    const double import_s = best_seconds(1, [&] { mesh = io::read_mesh(path).mesh; });
    const double build_s = best_seconds(std::max(repeats, 3), [&] { mesh.build_corner_table(); });
    const double validate_s = best_seconds(std::max(repeats, 3), [&] { validate_mesh(mesh); });
    std::printf("%u faces, %d thread%s: import %.3f s, corner table %.4f s, validation %.4f s\n", faces,
                threads, bench::plural(threads), import_s, build_s, validate_s);
    report.stage_seconds("import (OBJ through Assimp, weld)", faces, threads, import_s);
    report.stage_seconds("corner table", faces, threads, build_s);
    report.stage_seconds("validation report", faces, threads, validate_s);
    if (threads == 2) {
      const double sort_s = best_seconds(3, [&] { opposites_by_sorting(mesh); });
      std::printf("  baseline: sorted edge keys %.4f s\n", sort_s);
      report.baseline("corner table vs sorted edge keys", "build_corner_table, 2 threads", build_s,
                      "edge matching by sorting (min, max, corner) keys with tbb::parallel_sort", sort_s,
                      "both pair every corner with its opposite");
    }
    report.json()["bytes_per_face"] = double(mesh.memory_bytes()) / faces;
  });
  report.json()["obj_mib"] = std::filesystem::file_size(path) / 1048576.0;
  std::filesystem::remove(path);
  report.write(options.json);
}

void print_header() {
  std::printf("genusmap mesh core bench (%u hardware threads)\n",
              std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace

int main(int argc, char** argv) {
  return bench::suite_main(
      "mesh_core_bench", argc, argv,
      [](const bench::SuiteOptions& options) {
        print_header();
        suite_size(options);
      },
      [](const bench::SuiteOptions&) {
        print_header();
        for (Index faces : {100000u, 1000000u}) {
          std::fflush(stdout);
          // One process per size, so the peak memory figure belongs to that size alone.
          const pid_t child = fork();
          if (child == 0) {
            run_size(faces);
            _exit(0);
          }
          int status = 0;
          waitpid(child, &status, 0);
        }
      });
}
