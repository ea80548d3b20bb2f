// Compact morph files (`genusmap morph --quantize`, `--compress meshopt`): the bytes of the plain,
// the quantized (KHR_mesh_quantization) and the meshopt-compressed (EXT_meshopt_compression) GLB
// of the same 30-keyframe morph, the ratios against the plain file measured in the same run, the
// largest position error over the animation box's diagonal and the write times, on the generated
// 100k + 100k genus 2 -> genus 0 pair and on the shared real pairs. Targets (issue 19): quantized
// >= 2x smaller, meshopt >= 5x smaller, error <= 1e-4 of the diagonal. Never fails.
// With --faces N (the suite): the generated genus 2 -> genus 0 pair of N faces.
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

using namespace genusmap;

namespace {

struct Variant {
  const char* name;
  io::GltfCompression compression;
  io::GltfMorphFigures figures;
  double seconds = 0;
};

void run_pair(const std::string& name, const Mesh& source, const Mesh& target, int repeats,
              bench::Report* report) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  const CrossParameterization map = cross_parameterize(source, target);
  MorphOptions options;
  options.frames = 30;
  const Morph morph = build_morph(map, options);
  const io::MorphAnimation animation = io::morph_animation(morph, map.metamesh, 2.0);
  const auto out = std::filesystem::temp_directory_path() /
                   ("genusmap-compression-bench-" + std::to_string(getpid()) + ".glb");
  Variant variants[] = {
      {"plain", {}, {}, 0}, {"quantized", {true, false}, {}, 0}, {"meshopt", {true, true}, {}, 0}};
  for (Variant& v : variants) {
    v.seconds = 1e30;
    for (int i = 0; i < repeats; ++i) {
      const auto start = bench::Clock::now();
      v.figures = io::write_morph_animation_gltf(animation, out, v.compression);
      v.seconds = std::min(v.seconds, bench::seconds_since(start));
    }
  }
  std::filesystem::remove(out);
  std::printf("%s: %u -> %u faces, metamesh %u faces, 30 keyframes, 2 threads\n", name.c_str(),
              source.num_faces(), target.num_faces(), map.metamesh.mesh.num_faces());
  const double plain = double(variants[0].figures.bytes);
  for (const Variant& v : variants) {
    const double ratio = plain / double(v.figures.bytes);
    const char* target_text = v.compression.meshopt ? (ratio >= 5 ? "target 5x: met" : "target 5x: NOT met")
                              : v.compression.quantize
                                  ? (ratio >= 2 ? "target 2x: met" : "target 2x: NOT met")
                                  : "baseline";
    std::printf(
        "  %-9s %10ju bytes  %5.2fx smaller  error %.2e of the diagonal%s  write %.3f s  [%s]\n", v.name,
        v.figures.bytes, ratio, v.figures.max_position_error,
        v.compression.quantize ? (v.figures.max_position_error <= 1e-4 ? " (<= 1e-4)" : " (> 1e-4!)") : "",
        v.seconds, target_text);
    if (report) {
      report->stage_seconds(std::string("GLB write, ") + v.name, double(source.num_faces()), 2, v.seconds);
      report->json()["output"][v.name] = {
          {"bytes", v.figures.bytes}, {"ratio", ratio}, {"max_position_error", v.figures.max_position_error}};
    }
  }
  std::fflush(stdout);
}

void run_size(const bench::SuiteOptions& options) {
  const bench::GeneratedPair pair = bench::generated_pair(2, 0, Index(options.faces));
  bench::Report report("compression_bench", pair.source.num_faces());
  run_pair("genus 2 -> genus 0, " + std::to_string(options.faces) + " faces", pair.source, pair.target,
           options.repeats_or(1), &report);
  report.write(options.json);
}

void run_default(const bench::SuiteOptions&) {
  {
    const bench::GeneratedPair pair = bench::generated_pair(2, 0, 100000);
    run_pair("generated genus 2 -> genus 0, 100k + 100k", pair.source, pair.target, 1, nullptr);
  }
#ifdef GENUSMAP_SHARED_MESHES
  const std::filesystem::path folder = GENUSMAP_SHARED_MESHES;
  const std::pair<const char*, const char*> pairs[] = {{"spot.obj", "cow.off"},
                                                       {"fertility.off", "armadillo-14k.obj"},
                                                       {"skull-5k.obj", "elephant.obj"},
                                                       {"bunny-30k.obj", "kitten-750v.obj"}};
  for (const auto& [a, b] : pairs) {
    if (!std::filesystem::exists(folder / a) || !std::filesystem::exists(folder / b)) {
      std::printf("%s -> %s: not in %s, skipped\n", a, b, folder.c_str());
      continue;
    }
    try {
      Mesh source = io::read_mesh(folder / a).mesh, target = io::read_mesh(folder / b).mesh;
      source.build_corner_table();
      target.build_corner_table();
      run_pair(std::string(a) + " -> " + b, source, target, 1, nullptr);
    } catch (const std::exception& e) {
      std::printf("%s -> %s: %s\n", a, b, e.what());
    }
  }
#endif
}

}  // namespace

int main(int argc, char** argv) {
  return bench::suite_main("compression_bench", argc, argv, bench::with_peak_memory(run_size),
                           bench::with_peak_memory(run_default));
}
