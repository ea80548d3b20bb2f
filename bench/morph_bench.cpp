// Morph throughput (seed s.3, s.6): `genusmap morph` of generated 100k-face pairs of different
// genus -- the map, the tunnels' implicit functions, 30 keyframes and the animated GLB -- per stage
// (target: 1 s on 2 cores), and in the same run the peer users would otherwise pick: an OpenVDB
// level-set morph of the same pair (voxel 1% of the bounding box, 10 frames), which keeps no
// correspondence. Prints figures and the ratio; never fails. Best of 3 runs.
// With --faces N (the suite, bench_report.h): the genus-3 -> genus-1 pair (--genus G: G -> 1) of N
// faces on --threads (2 and 1), best of --repeats; the suite runs the OpenVDB peer in a process of
// its own (openvdb_peer_bench), so this process's peak memory is genusmap's alone.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <tbb/global_control.h>

#include "bench_main.h"
#include "gltf_morph_animation_writer.h"
#include "mesh_io.h"
#include "morph.h"
#include "morph_scene.h"
#ifdef GENUSMAP_HAVE_OPENVDB_PEER
#include "openvdb_morph.h"
#endif

using namespace genusmap;

namespace {

struct MorphTiming {
  CrossParameterization::Seconds map;
  double fit = 0, keyframes = 0, animation = 0, write = 0, total = 0;
  std::uintmax_t bytes = 0;
  std::size_t metamesh_faces = 0, fixed_faces = 0, part_triangles = 0, parts = 0;
};

MorphTiming morph_once(const Mesh& source, const Mesh& target, const std::filesystem::path& out) {
  MorphTiming t;
  const CrossParameterization map = cross_parameterize(source, target);
  t.map = map.seconds;
  const Morph morph = build_morph(map);
  t.fit = morph.seconds.fit;
  t.keyframes = morph.seconds.frames;
  auto start = bench::Clock::now();
  const io::MorphAnimation animation = io::morph_animation(morph, map.metamesh, 2.0);
  t.animation = bench::seconds_since(start);
  start = bench::Clock::now();
  io::write_morph_animation_gltf(animation, out);
  t.write = bench::seconds_since(start);
  t.total = t.map.total + t.fit + t.keyframes + t.animation + t.write;
  t.bytes = std::filesystem::file_size(out);
  t.metamesh_faces = map.metamesh.mesh.num_faces();
  t.fixed_faces = morph.fixed_faces.size();
  t.parts = morph.parts.size();
  for (const auto& p : morph.parts) t.part_triangles += p.triangles.size() / 3;
  return t;
}

MorphTiming run(const char* name, const Mesh& source, const Mesh& target, int threads, int source_genus,
                int target_genus, int repeats = 3) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const auto out =
      std::filesystem::temp_directory_path() / ("genusmap-morph-bench-" + std::to_string(getpid()) + ".glb");
  MorphTiming best;
  best.total = 1e30;
  for (int i = 0; i < repeats; ++i) {
    const MorphTiming t = morph_once(source, target, out);
    if (t.total < best.total) best = t;
  }
  std::filesystem::remove(out);
  std::printf("%s, %d thread%s: genus %d (%u faces) -> genus %d (%u faces), 30 keyframes\n", name, threads,
              bench::plural(threads), source_genus, source.num_faces(), target_genus, target.num_faces());
  std::printf("  total %.3f s  [target 1 s for 100k faces on 2 cores]\n", best.total);
  std::printf(
      "  map %.3f s (prepare %.3f, embedding %.3f, metamesh %.3f), implicit fit %.3f s, keyframes %.3f s, "
      "animation %.3f s, GLB write %.3f s\n",
      best.map.total, best.map.prepare, best.map.embedding, best.map.metamesh, best.fit, best.keyframes,
      best.animation, best.write);
  std::printf("  metamesh %zu faces, %zu whole throughout, %zu parts with %zu triangles; GLB %.1f MiB\n",
              best.metamesh_faces, best.fixed_faces, best.parts, best.part_triangles,
              double(best.bytes) / (1 << 20));
  std::fflush(stdout);
  return best;
}

void peer(const char* name, const Mesh& source, const Mesh& target, double genusmap_seconds) {
#ifdef GENUSMAP_HAVE_OPENVDB_PEER
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  LevelSetMorphTiming best;
  best.total_s = 1e30;
  for (int i = 0; i < 3; ++i) {
    const LevelSetMorphTiming t = openvdb_level_set_morph(source, target, 10, 0.01);
    if (t.total_s < best.total_s) best = t;
  }
  std::printf(
      "  peer, OpenVDB level-set morph of %s (2 threads, voxel 1%%, 10 frames): %.3f s (level sets %.3f, "
      "morph %.3f in %zu steps, meshing %.3f), %zu faces in all, no correspondence\n",
      name, best.total_s, best.to_level_set_s, best.morph_s, best.cfl_steps, best.to_mesh_s,
      best.output_faces);
  std::printf(
      "  ratio: OpenVDB %.3f s / genusmap %.3f s = %.1fx (genusmap: 30 keyframes with a bijective map)\n",
      best.total_s, genusmap_seconds, best.total_s / genusmap_seconds);
#else
  (void)source, (void)target, (void)genusmap_seconds;
  std::printf("  peer for %s: OpenVDB not found at configure time (libopenvdb-dev), ratio not measured\n",
              name);
#endif
}

/// One size for the suite: the stages on each of options.threads.
void run_size(const bench::SuiteOptions& options) {
  const bench::SuitePair pair = bench::suite_pair(options);
  const int repeats = options.repeats_or(3);
  bench::Report report("morph_bench", pair.faces);
  for (const int threads : options.threads) {
    const MorphTiming t = run(pair.name.c_str(), pair.meshes.source, pair.meshes.target, threads,
                              pair.source_genus, pair.target_genus, repeats);
    report.stage_seconds("map (cross-parameterization)", pair.faces, threads, t.map.total);
    report.stage_seconds("implicit fit", pair.faces, threads, t.fit);
    report.stage_seconds("keyframes (30)", pair.faces, threads, t.keyframes);
    report.stage_seconds("animation layout", pair.faces, threads, t.animation);
    report.stage_seconds("GLB write", pair.faces, threads, t.write);
    report.stage_seconds("end to end (map + morph + GLB)", pair.faces, threads, t.total);
    report.json()["output"] = {{"metamesh_faces", t.metamesh_faces},
                               {"fixed_faces", t.fixed_faces},
                               {"parts", t.parts},
                               {"part_triangles", t.part_triangles},
                               {"glb_bytes", t.bytes}};
  }
  report.json()["input"] = {{"source_genus", pair.source_genus},
                            {"target_genus", pair.target_genus},
                            {"source_faces", pair.meshes.source.num_faces()},
                            {"target_faces", pair.meshes.target.num_faces()}};
  report.json()["repeats"] = repeats;
  report.write(options.json);
}

void run_default(const bench::SuiteOptions&) {
  {
    const bench::GeneratedPair pair = bench::generated_pair(3, 1, 100000);
    const double seconds = run("100k pair", pair.source, pair.target, 2, 3, 1).total;
    peer("the same pair", pair.source, pair.target, seconds);
    run("100k pair", pair.source, pair.target, 1, 3, 1);
  }
  {
    const bench::GeneratedPair pair = bench::generated_pair(0, 5, 100000);
    run("100k pair", pair.source, pair.target, 2, 0, 5);
  }
#ifdef GENUSMAP_SHARED_MESHES
  const std::filesystem::path folder = GENUSMAP_SHARED_MESHES;
  if (std::filesystem::exists(folder / "fertility.off") &&
      std::filesystem::exists(folder / "kitten-750v.obj")) {
    Mesh source = io::read_mesh(folder / "fertility.off").mesh,
         target = io::read_mesh(folder / "kitten-750v.obj").mesh;
    source.build_corner_table();
    target.build_corner_table();
    const double seconds = run("fertility -> kitten", source, target, 2, 4, 1).total;
    peer("fertility -> kitten", source, target, seconds);
  }
#endif
}

}  // namespace

int main(int argc, char** argv) {
  return bench::suite_main("morph_bench", argc, argv, bench::with_peak_memory(run_size),
                           bench::with_peak_memory(run_default));
}
