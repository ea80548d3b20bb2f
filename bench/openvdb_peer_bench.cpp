// The peer baseline alone: an OpenVDB level-set morph of two meshes, timed per stage, so its figures
// can be set beside genusmap's morph bench. Prints figures; never fails a build.
//   openvdb_peer_bench SRC DST [--frames 10] [--voxel 0.01] [--threads N] [--repeats 3] [--as-given]
//   openvdb_peer_bench --generated [--frames 10] [--voxel 0.01] [--threads N] [--repeats 3] [--as-given]
// --generated morphs the pair map_bench uses: generated genus 3 -> genus 1, 100k faces each.
// The target's bounding box is fitted onto the source's unless --as-given (see LevelSetFit).
// Figures are the best of --repeats runs (by total time).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <thread>

#include <tbb/global_control.h>

#include "bench_timing.h"
#include "mesh_io.h"
#include "openvdb_morph.h"
#include "procedural.h"

using namespace genusmap;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: openvdb_peer_bench SRC DST [options]\n"
               "       openvdb_peer_bench --generated [options]\n"
               "options: --frames N (10), --voxel FRACTION (0.01), --threads N (all), --repeats N (3),\n"
               "         --as-given (do not fit the target onto the source)\n");
  return 2;
}

void report(const char* name, const Mesh& source, const Mesh& target, int frames, double voxel_fraction,
            LevelSetFit fit, int threads, int repeats) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  LevelSetMorphTiming t;
  for (int i = 0; i < repeats; ++i) {
    LevelSetMorphTiming run = openvdb_level_set_morph(source, target, frames, voxel_fraction, fit);
    if (i == 0 || run.total_s < t.total_s) t = std::move(run);
  }
  std::printf(
      "%s, %d thread%s, best of %d: %u faces -> %u faces, %d frames, voxel %.4g (%.3g%% of the union box "
      "diagonal)\n",
      name, threads, threads > 1 ? "s" : "", repeats, source.num_faces(), target.num_faces(), t.frames,
      t.voxel_size, 100 * voxel_fraction);
  if (fit == LevelSetFit::target_onto_source)
    std::printf("  target fitted onto the source's bounding box (scale %.4g)\n", t.target_scale);
  else
    std::printf("  both meshes as given\n");
  std::printf("  total %.3f s: to level set %.3f s (both), morph %.3f s, to mesh %.3f s (%.3f s per frame)\n",
              t.total_s, t.to_level_set_s, t.morph_s, t.to_mesh_s, t.to_mesh_s / t.frames);
  std::printf(
      "  gap %.1f voxels (measured in %.3f s, not in the total): advected %.1f time units in %zu CFL steps\n",
      t.gap_voxels, t.time_span_s, t.time_span, t.cfl_steps);
  std::printf("  last frame: Euler characteristic %ld, mismatch to the target %.2f voxels near the surface\n",
              t.final_euler_characteristic, t.final_mismatch_voxels);
  if (t.faces_per_frame.back() == 0)
    std::printf("  the morph ends with no surface: the target is too small for this voxel size\n");
  std::printf("  CFL steps per frame:");
  for (std::size_t n : t.cfl_steps_per_frame) std::printf(" %zu", n);
  std::printf("\n  %zu output faces over all frames (quads as 2); per frame:", t.output_faces);
  for (std::size_t f : t.faces_per_frame) std::printf(" %zu", f);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string paths[2];
  int path_count = 0, frames = 10, threads = int(std::thread::hardware_concurrency()), repeats = 3;
  double voxel_fraction = 0.01;
  bool generated = false;
  LevelSetFit fit = LevelSetFit::target_onto_source;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--generated") {
      generated = true;
    } else if (arg == "--as-given") {
      fit = LevelSetFit::as_given;
    } else if (arg == "--frames" && has_value) {
      frames = std::atoi(argv[++i]);
    } else if (arg == "--voxel" && has_value) {
      voxel_fraction = std::atof(argv[++i]);
    } else if (arg == "--repeats" && has_value) {
      repeats = std::atoi(argv[++i]);
    } else if (arg == "--threads" && has_value) {
      threads = std::atoi(argv[++i]);
    } else if (arg.starts_with("--") || path_count == 2) {
      return usage();
    } else {
      paths[path_count++] = arg;
    }
  }
  if (generated ? path_count != 0 : path_count != 2) return usage();
  if (frames < 1 || !(voxel_fraction > 0 && voxel_fraction <= 0.5) || threads < 1 || repeats < 1) {
    std::fprintf(
        stderr,
        "openvdb_peer_bench: need --frames >= 1, 0 < --voxel <= 0.5, --threads >= 1, --repeats >= 1\n");
    return 2;
  }

  try {
    if (generated) {
      // The same construction as map_bench's 100k pair.
      const Mesh source = make_genus_surface(3, 100000), target = make_genus_surface(1, 100000);
      report("100k pair, genus 3 -> genus 1", source, target, frames, voxel_fraction, fit, threads, repeats);
    } else {
      const io::ImportedMesh source = io::read_mesh(paths[0]), target = io::read_mesh(paths[1]);
      const std::string name = paths[0] + " -> " + paths[1];
      report(name.c_str(), source.mesh, target.mesh, frames, voxel_fraction, fit, threads, repeats);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "openvdb_peer_bench: %s\n", e.what());
    return 1;
  }
  std::printf("peak memory %.0f MiB\n", bench::peak_rss_mib());
}
