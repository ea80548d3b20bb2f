// Landmarks (engine/param/landmarks.h): map + morph of a generated 100k-face genus-3 -> genus-2 pair with
// 2 landmark tunnels and 10 landmark vertex pairs (target: 1.5 s on 2 cores), against the same pair
// with the vertex pairs only and without landmarks. The pairs are spread over the front and
// back regions of both meshes (chosen from a landmark-free map, not timed). Best of --repeats (3).
// Prints figures; never fails. With --faces N / --threads / --json: the suite's contract.
#include <algorithm>
#include <cstdio>
#include <limits>

#include "bench_main.h"
#include "cross_parameterization.h"
#include "morph.h"

using namespace genusmap;

namespace {

/// The input vertex furthest along `d` (bounding box scaled to [-1, 1]^3) strictly inside `patch`
/// and off the cut loops, other than those in `taken`.
Index extreme_in_patch(const ParameterizedMesh& m, const Eigen::Vector3d& d, Index patch,
                       const std::vector<Index>& taken) {
  const Mesh& mesh = m.mesh();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Index v = 0; v < m.input_vertices; ++v)
    lo = lo.cwiseMin(mesh.position(v)), hi = hi.cwiseMax(mesh.position(v));
  const Eigen::Vector3d centre = (lo + hi) / 2, half = (hi - lo) / 2;
  Index best = kInvalid;
  double best_value = -std::numeric_limits<double>::infinity();
  for (Index v = 0; v < m.input_vertices; ++v) {
    if (m.partition.vertex_corner[v] != kInvalid || m.partition.vertex_side[v] != kInvalid) continue;
    if (std::find(taken.begin(), taken.end(), v) != taken.end()) continue;
    bool inside = true;
    const Index start = mesh.vertex_corner(v);
    Index c = start;
    do {
      const Index f = Mesh::face(c);
      inside = inside && m.partition.face_patch[f] == patch && !m.reduction.scaffold_face[f];
      c = mesh.swing_next(c);
    } while (c != start && c != kInvalid);
    const double value = d.dot((mesh.position(v) - centre).cwiseQuotient(half));
    if (inside && value > best_value) best_value = value, best = v;
  }
  return best;
}

std::vector<LandmarkPair> spread_landmarks(const Mesh& source, const Mesh& target, int count) {
  const CrossParameterization plain = cross_parameterize(source, target);
  const std::vector<Eigen::Vector3d> spread = {
      {0.5, 0.5, 0}, {-0.5, 0.5, 0}, {0.5, -0.5, 0}, {-0.5, -0.5, 0}, {0, 0, 0}};
  std::vector<LandmarkPair> out;
  std::vector<Index> taken_s, taken_t;
  for (int k = 0; k < count; ++k) {
    const Index patch = Index(k % 2);
    const Eigen::Vector3d& d = spread[std::size_t(k / 2) % spread.size()];
    const Index s = extreme_in_patch(plain.source, d, patch, taken_s),
                t = extreme_in_patch(plain.target, d, patch, taken_t);
    if (s == kInvalid || t == kInvalid) continue;
    taken_s.push_back(s);
    taken_t.push_back(t);
    out.push_back({s, t});
  }
  return out;
}

struct Timing {
  double map = 0, landmarks = 0, morph = 0, total = 0;
  CrossParameterization::Seconds stages;
  std::size_t patches = 0, metamesh_vertices = 0, merged = 0;
  int passes = 0;
};

Timing once(const Mesh& source, const Mesh& target, const std::vector<LandmarkPair>& landmarks, int tunnels,
            bool merge = true) {
  CrossParameterizationOptions options;
  options.landmarks = landmarks;
  options.merge_patches = merge;
  for (int k = 0; k < tunnels; ++k)
    options.tunnels.push_back(
        {{Index(k), std::nullopt, std::nullopt}, {Index(k), std::nullopt, std::nullopt}});
  const auto start = bench::Clock::now();
  const CrossParameterization map = cross_parameterize(source, target, options);
  Timing t;
  t.map = bench::seconds_since(start);
  t.landmarks = map.seconds.landmarks;
  t.stages = map.seconds;
  t.metamesh_vertices = map.metamesh.mesh.num_vertices();
  t.passes = map.metamesh.refinement_passes;
  const auto morph_start = bench::Clock::now();
  const Morph morph = build_morph(map);
  t.morph = bench::seconds_since(morph_start);
  t.total = bench::seconds_since(start);
  t.patches = map.source.partition.patches.size();
  t.merged = map.merged_sides;
  return t;
}

/// The suite's size (--faces, default 100k) on each of options.threads.
void run(const bench::SuiteOptions& options) {
  const unsigned faces = options.faces_or(100000);
  const int repeats = options.repeats_or(3);
  const int source_genus = options.genus_or(3);
  const bench::GeneratedPair pair = bench::generated_pair(source_genus, 2, faces);
  const Mesh &source = pair.source, &target = pair.target;
  const int tunnels = std::min(source_genus, 2);
  const std::vector<LandmarkPair> landmarks = spread_landmarks(source, target, 10);
  bench::Report report("landmarks_bench", source.num_faces());
  bench::for_each_thread_count(options, [&](int threads) {
    Timing with, unmerged, vertices_only, without;
    with.total = unmerged.total = vertices_only.total = without.total = 1e30;
    for (int r = 0; r < repeats; ++r) {
      const Timing a = once(source, target, landmarks, tunnels), b = once(source, target, landmarks, 0),
                   c = once(source, target, {}, 0), d = once(source, target, landmarks, tunnels, false);
      if (a.total < with.total) with = a;
      if (b.total < vertices_only.total) vertices_only = b;
      if (c.total < without.total) without = c;
      if (d.total < unmerged.total) unmerged = d;
    }
    std::printf(
        "genus %d (%u faces) -> genus 2 (%u faces), %d thread%s, %d landmark tunnels, %zu landmark vertex "
        "pairs\n",
        source_genus, source.num_faces(), target.num_faces(), threads, bench::plural(threads), tunnels,
        landmarks.size());
    std::printf(
        "  map + morph %.3f s  [target 1.5 s on 2 cores]: map %.3f s (landmarks %.3f s, %zu patches after "
        "merging %zu sides), morph %.3f s\n",
        with.total, with.map, with.landmarks, with.patches, with.merged, with.morph);
    std::printf(
        "  map stages: prepare %.3f s, landmarks %.3f s, align %.3f s, embedding %.3f s, metamesh %.3f s, "
        "map %.3f s; metamesh %zu vertices after %d passes (%zu, %d without landmarks)\n",
        with.stages.prepare, with.stages.landmarks, with.stages.align, with.stages.embedding,
        with.stages.metamesh, with.stages.map, with.metamesh_vertices, with.passes, without.metamesh_vertices,
        without.passes);
    std::printf(
        "  without merging patches: %.3f s (%zu patches, metamesh %.3f s, %zu vertices after %d passes)\n",
        unmerged.total, unmerged.patches, unmerged.stages.metamesh, unmerged.metamesh_vertices,
        unmerged.passes);
    std::printf(
        "  vertex pairs only: %.3f s (landmarks %.3f s); without landmarks: %.3f s (map %.3f s, morph %.3f "
        "s)\n",
        vertices_only.total, vertices_only.landmarks, without.total, without.map, without.morph);
    std::fflush(stdout);
    report.stage_seconds("landmarks (2 tunnels, 10 pairs)", source.num_faces(), threads, with.landmarks);
    report.stage_seconds("map + morph with 2 tunnels and 10 pairs", source.num_faces(), threads, with.total);
    report.stage_seconds("map + morph with 2 tunnels and 10 pairs, unmerged", source.num_faces(), threads,
                         unmerged.total);
    report.stage_seconds("map + morph with 10 pairs", source.num_faces(), threads, vertices_only.total);
    report.stage_seconds("map + morph without landmarks", source.num_faces(), threads, without.total);
  });
  report.json()["landmark_pairs"] = landmarks.size();
  report.json()["landmark_tunnels"] = tunnels;
  report.write(options.json);
  bench::print_peak_memory();
}

}  // namespace

int main(int argc, char** argv) { return bench::suite_main("landmarks_bench", argc, argv, run); }
