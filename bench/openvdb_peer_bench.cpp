// The peer baseline alone: an OpenVDB level-set morph of two meshes, timed per stage, so its figures
// can be set beside genusmap's morph bench. Prints figures; never fails a build.
//   openvdb_peer_bench SRC DST [--frames 10] [--voxel 0.01] [--threads N] [--repeats 3] [--as-given]
//   openvdb_peer_bench --generated [--faces 100k] [--frames 10] [--voxel 0.01] [--threads N] [--repeats 3]
//                      [--as-given] [--json FILE]
// --generated morphs the pair map_bench uses: generated genus 3 -> genus 1, 100k faces each (or
// --faces). --json writes the figures for the suite (bench_report.h): the peer's stages, and the
// baseline set against morph_bench's end-to-end time of the same pair, which the suite measures in a
// process of its own.
// The target's bounding box is fitted onto the source's unless --as-given (see LevelSetFit).
// Figures are the best of --repeats runs (by total time).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <thread>

#include <tbb/global_control.h>

#include "bench_report.h"
#include "bench_timing.h"
#include "mesh_io.h"
#include "openvdb_morph.h"
#include "procedural.h"

using namespace genusmap;

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: openvdb_peer_bench SRC DST [options]\n"
               "       openvdb_peer_bench --generated [--faces N (100k)] [options]\n"
               "options: --frames N (10), --voxel FRACTION (0.01), --threads N (all), --repeats N (3),\n"
               "         --as-given (do not fit the target onto the source), --json FILE\n");
  return 2;
}

LevelSetMorphTiming report(const char* name, const Mesh& source, const Mesh& target, int frames,
                           double voxel_fraction, LevelSetFit fit, int threads, int repeats) {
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
  std::fflush(stdout);
  return t;
}

void write_json(const std::filesystem::path& path, const Mesh& source, const LevelSetMorphTiming& t,
                int threads, double voxel_fraction, int repeats) {
  bench::Report out("openvdb_peer_bench", source.num_faces());
  const double faces = source.num_faces();
  out.stage_seconds("level sets of both meshes", faces, threads, t.to_level_set_s);
  out.stage_seconds("advection", faces, threads, t.morph_s);
  out.stage_seconds("meshing every frame", faces, threads, t.to_mesh_s);
  out.stage_seconds("OpenVDB morph total", faces, threads, t.total_s);
  char check[256];
  std::snprintf(
      check, sizeof check,
      "%d frames, voxel %.3g%% of the box, %zu CFL steps, last frame %zu faces, Euler characteristic %ld, "
      "mismatch %.2f voxels; no correspondence",
      t.frames, 100 * voxel_fraction, t.cfl_steps, t.faces_per_frame.empty() ? 0 : t.faces_per_frame.back(),
      t.final_euler_characteristic, t.final_mismatch_voxels);
  out.json()["baselines"].push_back(
      {{"name", "morph: OpenVDB level-set morph"},
       {"genusmap", "morph_bench end to end: map, implicit fit, 30 keyframes with a bijective map, GLB; " +
                        std::to_string(threads) + " threads"},
       {"peer", "OpenVDB 10 level sets, LevelSetMorphing and volumeToMesh of the same pair, " +
                    std::to_string(threads) + " threads"},
       {"peer_seconds", t.total_s},
       {"versus",
        {{"bench", "morph_bench"}, {"stage", "end to end (map + morph + GLB)"}, {"threads", threads}}},
       {"check", check}});
  out.json()["repeats"] = repeats;
  out.json()["cfl_steps_per_frame"] = t.cfl_steps_per_frame;
  out.json()["faces_per_frame"] = t.faces_per_frame;
  out.write(path);
}

}  // namespace

int main(int argc, char** argv) {
  std::string paths[2];
  int path_count = 0, frames = 10, threads = int(std::thread::hardware_concurrency()), repeats = 3;
  unsigned faces = 100000;
  std::filesystem::path json_path;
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
    } else if (arg == "--faces" && has_value) {
      faces = bench::parse_face_count(argv[++i]);
      if (faces == 0) return usage();
    } else if (arg == "--json" && has_value) {
      json_path = argv[++i];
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
      // The same construction as map_bench's and morph_bench's pairs.
      const Mesh source = make_genus_surface(3, faces), target = make_genus_surface(1, faces);
      const std::string name = "pair of " + std::to_string(faces) + " faces, genus 3 -> genus 1";
      const LevelSetMorphTiming t =
          report(name.c_str(), source, target, frames, voxel_fraction, fit, threads, repeats);
      if (!json_path.empty()) write_json(json_path, source, t, threads, voxel_fraction, repeats);
    } else {
      const io::ImportedMesh source = io::read_mesh(paths[0]), target = io::read_mesh(paths[1]);
      const std::string name = paths[0] + " -> " + paths[1];
      const LevelSetMorphTiming t =
          report(name.c_str(), source.mesh, target.mesh, frames, voxel_fraction, fit, threads, repeats);
      if (!json_path.empty()) write_json(json_path, source.mesh, t, threads, voxel_fraction, repeats);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "openvdb_peer_bench: %s\n", e.what());
    return 1;
  }
  std::printf("peak memory %.0f MiB\n", bench::peak_rss_mib());
}
