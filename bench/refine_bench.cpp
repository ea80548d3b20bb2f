// OpenSubdiv refinement throughput: refined faces per second for a static surface (Loop levels 1
// and 2, Catmull-Clark level 1; topology + stencils, then the stencils applied) and for a morph
// animation (every part at both ends, normals shared across parts), on 1 and 2 threads.
// Usage: refine_bench [--faces N (default 100k)] [--repeats R (default 3)] [--json FILE]
#include <cstdio>

#include <tbb/global_control.h>

#include "bench_main.h"
#include "cross_parameterization.h"
#include "morph.h"
#include "morph_refine.h"
#include "morph_scene.h"
#include "procedural.h"
#include "subdivision.h"

using namespace genusmap;

namespace {

std::vector<double> packed(const Mesh& mesh) {
  std::vector<double> p(3 * std::size_t(mesh.num_vertices()));
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    p[3 * v] = mesh.x()[v];
    p[3 * v + 1] = mesh.y()[v];
    p[3 * v + 2] = mesh.z()[v];
  }
  return p;
}

struct Timing {
  double build = 0, apply = 0;  // best seconds: topology refinement + stencils; stencils applied
  std::size_t faces = 0;
};

Timing time_static(const Mesh& mesh, const SubdivisionOptions& options, int threads, int repeats) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  Timing t;
  const std::vector<double> positions = packed(mesh);
  t.build = bench::best_seconds(repeats, [&] {
    t.faces = build_subdivision(mesh.triangles(), mesh.num_vertices(), options).triangles().size() / 3;
  });
  const Subdivision s = build_subdivision(mesh.triangles(), mesh.num_vertices(), options);
  t.apply = bench::best_seconds(repeats, [&] { (void)s.apply(positions); });
  return t;
}

void run(const bench::SuiteOptions& options) {
  const unsigned faces = options.faces_or(100'000);
  const int repeats = options.repeats_or(3);
  const Mesh mesh = make_genus_surface(3, faces);
  std::printf("refine_bench: genus-3 surface of %u faces, best of %d\n", mesh.num_faces(), repeats);

  bench::Report report("refine_bench", mesh.num_faces());
  double headline = 0;
  struct Case {
    const char* name;
    SubdivisionOptions options;
  };
  for (const Case& c : {Case{"loop level 1", {1, SubdivisionScheme::loop, true}},
                        Case{"loop level 2", {2, SubdivisionScheme::loop, true}},
                        Case{"catmark level 1", {1, SubdivisionScheme::catmark, true}}}) {
    const Timing one = time_static(mesh, c.options, 1, repeats),
                 two = time_static(mesh, c.options, 2, repeats);
    const double total1 = one.build + one.apply, total2 = two.build + two.apply;
    std::printf(
        "  %-16s -> %zu faces: 2 threads %.3f s (stencils %.3f, apply %.3f), %.3g refined faces/s; "
        "1 thread %.3f s (speed-up %.2fx)\n",
        c.name, two.faces, total2, two.build, two.apply, double(two.faces) / total2, total1, total1 / total2);
    report.stage(std::string(c.name) + ": topology + stencils", mesh.num_faces(), one.build, two.build);
    report.stage(std::string(c.name) + ": stencils applied", mesh.num_faces(), one.apply, two.apply);
    if (c.options.level == 1 && c.options.scheme == SubdivisionScheme::loop) {
      headline = double(two.faces) / total2;
      report.json()["input_faces"] = mesh.num_faces();
      report.json()["refined_faces"] = two.faces;
      report.json()["levels"] = 1;
      report.json()["seconds"] = total2;
      report.json()["threads"] = 2;
    }
  }

  // A morph animation: a genus 3 -> genus 1 pair of a tenth of the size, 30 keyframes.
  const unsigned pair_faces = std::max(2000u, faces / 10);
  const bench::GeneratedPair pair = bench::generated_pair(3, 1, pair_faces);
  const CrossParameterization map = cross_parameterize(pair.source, pair.target);
  const Morph morph = build_morph(map);
  const io::MorphAnimation animation = io::morph_animation(morph, map.metamesh, 2.0);
  std::size_t animation_faces = animation.fixed.triangles.size() / 3;
  for (const auto& part : animation.parts) animation_faces += part.triangles.size() / 3;
  double seconds[3] = {0, 0, 0};
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    seconds[threads] = bench::best_seconds(repeats, [&] {
      (void)io::refine_morph_animation(animation, {1, SubdivisionScheme::loop, true});
    });
  }
  std::printf(
      "  morph animation of a %u-face pair (%zu triangles in %zu parts) -> %zu: 2 threads %.3f s, %.3g "
      "refined faces/s; 1 thread %.3f s (speed-up %.2fx)\n",
      pair_faces, animation_faces, animation.parts.size() + 1, 4 * animation_faces, seconds[2],
      4.0 * double(animation_faces) / seconds[2], seconds[1], seconds[1] / seconds[2]);
  report.stage("morph animation loop level 1 (all parts, both ends, normals)", double(animation_faces),
               seconds[1], seconds[2]);
  report.json()["refined_faces_per_second"] = headline;
  std::printf("refined faces per second (loop level 1, 2 threads): %.3g\n", headline);
  report.write(options.json);
}

}  // namespace

int main(int argc, char** argv) { return bench::suite_main("refine_bench", argc, argv, run); }
