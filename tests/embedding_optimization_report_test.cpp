// Not part of the suite: `genusmap_tests "[embedding_optimization_report]"` prints, per pair of
// the map-quality issue (and a generated 100k pair), the patch embeddings' symmetric Dirichlet
// energy after the Tutte solve and after the optimisation, the composite map's energy over the
// metamesh, the metamesh's size and whether it converged, and the stage times, with the
// optimisation off and on; `"[embedding_optimization_cost]"` the stages' CPU seconds on one
// thread and the metamesh built on their result. GENUSMAP_REPORT_PAIRS="a.obj:b.off,..." picks
// other shared pairs ("generated:100k" the generated one); GENUSMAP_REPORT_* variables (read
// below) change the schedules, to compare them.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <tbb/global_control.h>
#include <Eigen/Geometry>
#include <ctime>

#include "cross_parameterization.h"
#include "mesh_io.h"
#include "patch_embedding.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// Area-weighted mean energy over a mesh's patches (weights: the patches' 3-D areas).
struct MeshEnergy {
  double tutte = 0, optimized = 0, worst_patch = 0;
};
MeshEnergy mesh_energy(const ParameterizedMesh& m) {
  MeshEnergy e;
  double total = 0;
  for (std::size_t p = 0; p < m.partition.patches.size(); ++p) {
    double area = 0;
    for (const Index f : m.partition.patches[p].faces) {
      const Mesh& mesh = m.mesh();
      const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                            c = mesh.position(mesh.vertex(3 * f + 2));
      area += 0.5 * (b - a).cross(c - a).norm();
    }
    const PatchEmbedding& pe = m.embedding.patches[p];
    e.tutte += area * pe.tutte_energy;
    e.optimized += area * pe.energy;
    e.worst_patch = std::max(e.worst_patch, pe.energy);
    total += area;
  }
  e.tutte /= total;
  e.optimized /= total;
  return e;
}

/// The composite map's symmetric Dirichlet energy per metamesh face off both scaffolds (target
/// scaled to the source's area), collapsed faces (area <= 1e-10 longest edge^2 at either end)
/// left out as measure_metamesh does: area-weighted mean, 95th percentile by area, max.
struct Composite {
  double mean = 0, p95 = 0, max = 0;
  std::size_t collapsed = 0;
};
Composite composite_energy(const Metamesh& meta) {
  const Mesh& m = meta.mesh;
  const auto at = [&](Index v, bool target) {
    return target ? Eigen::Vector3d(meta.target[3 * std::size_t(v)], meta.target[3 * std::size_t(v) + 1],
                                    meta.target[3 * std::size_t(v) + 2])
                  : m.position(v);
  };
  std::vector<Index> faces;
  double area0 = 0, area1 = 0;
  const auto area = [&](Index f, bool target) {
    const Eigen::Vector3d a = at(m.vertex(3 * f), target), b = at(m.vertex(3 * f + 1), target),
                          c = at(m.vertex(3 * f + 2), target);
    return 0.5 * (b - a).cross(c - a).norm();
  };
  for (Index f = 0; f < m.num_faces(); ++f)
    if (!meta.source_scaffold_face[f] && !meta.target_scaffold_face[f]) {
      faces.push_back(f);
      area0 += area(f, false);
      area1 += area(f, true);
    }
  const double scale = std::sqrt(area0 / area1);
  std::vector<std::pair<double, double>> energy_area;
  Composite c;
  double sum = 0, weight = 0;
  for (const Index f : faces) {
    std::array<Eigen::Vector3d, 3> p0, p1;
    for (int k = 0; k < 3; ++k) {
      p0[k] = at(m.vertex(3 * f + k), false);
      p1[k] = scale * at(m.vertex(3 * f + k), true);
    }
    const auto collapsed = [](const std::array<Eigen::Vector3d, 3>& p) {
      const double l2 =
          std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm(), (p[0] - p[2]).squaredNorm()});
      return (p[1] - p[0]).cross(p[2] - p[0]).norm() <= 1e-10 * l2;
    };
    const double e = symmetric_dirichlet(p0[0], p0[1], p0[2], p1[0], p1[1], p1[2]);
    if (!std::isfinite(e) || collapsed(p0) || collapsed(p1)) {
      ++c.collapsed;
      continue;
    }
    const double w = area(f, false);
    sum += w * e;
    weight += w;
    c.max = std::max(c.max, e);
    energy_area.emplace_back(e, w);
  }
  c.mean = sum / weight;
  std::sort(energy_area.begin(), energy_area.end());
  double below = 0;
  for (const auto& [e, w] : energy_area) {
    below += w;
    if (below >= 0.95 * weight) {
      c.p95 = e;
      break;
    }
  }
  return c;
}

std::string composite_text(const CompositeOptimization& c) {
  std::string text;
  char item[96];
  for (const auto& p : c.patches) {
    std::snprintf(item, sizeof item, " [%.4g] %.4g->%.4g (%d)", p.estimate, p.energy_before, p.energy_after,
                  p.iterations);
    text += item;
  }
  return text;
}

struct Pair {
  std::string name;
  Mesh source, target;
};

std::vector<Pair> report_pairs() {
  std::vector<std::pair<std::string, std::string>> names = {{"spot.obj", "cow.off"},
                                                            {"kitten-750v.obj", "bunny-3k.off"},
                                                            {"fertility.off", "armadillo-14k.obj"},
                                                            {"skull-5k.obj", "elephant.obj"},
                                                            {"3holes.off", "fertility.off"},
                                                            {"bunny-30k.obj", "kitten-750v.obj"},
                                                            {"fish-945v.obj", "knight-502v.off"},
                                                            {"torus-2304v.obj", "spot.obj"}};
  bool generated = true;
  if (const char* chosen = std::getenv("GENUSMAP_REPORT_PAIRS")) {
    names.clear();
    generated = false;
    std::stringstream list(chosen);
    std::string item;
    while (std::getline(list, item, ','))
      if (const auto colon = item.find(':'); colon != std::string::npos) {
        if (item == "generated:100k")
          generated = true;
        else
          names.emplace_back(item.substr(0, colon), item.substr(colon + 1));
      }
  }
  std::vector<Pair> pairs;
  if (!shared_meshes().empty())
    for (const auto& [s, t] : names) {
      Pair pair{s + " -> " + t, io::read_mesh(shared_meshes() / s).mesh,
                io::read_mesh(shared_meshes() / t).mesh};
      pair.source.build_corner_table();
      pair.target.build_corner_table();
      pairs.push_back(std::move(pair));
    }
  if (generated) {
    Pair pair{"generated genus 3 -> 1, 100k faces each", make_genus_surface(3, 100000),
              make_genus_surface(1, 100000)};
    pair.source.build_corner_table();
    pair.target.build_corner_table();
    pairs.push_back(std::move(pair));
  }
  return pairs;
}

}  // namespace

TEST_CASE("embedding optimisation report on the issue's pairs", "[.][embedding_optimization_report]") {
  if (shared_meshes().empty()) WARN("../shared/meshes is absent: the generated pair only");
  for (const Pair& pair : report_pairs()) {
    for (const bool optimize : {false, true}) {
      CrossParameterizationOptions options;
      options.optimize_embeddings = optimize;
      if (const char* it = std::getenv("GENUSMAP_REPORT_ITERATIONS"))
        options.embedding_optimization.schedule.max_iterations = std::atoi(it);
      options.optimize_composite = std::getenv("GENUSMAP_REPORT_NO_COMPOSITE") == nullptr;
      if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_ITERATIONS"))
        options.composite_optimization.schedule.max_iterations = std::atoi(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_COUPLED_ABOVE"))
        options.composite_optimization.schedule.coupled_above = std::atof(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_DECREASE"))
        options.composite_optimization.schedule.min_relative_decrease = std::atof(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_ABOVE"))
        options.composite_optimization.run_above = std::atof(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_COUPLED"))
        options.composite_optimization.schedule.max_coupled_iterations = std::atoi(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_COUPLED"))
        options.embedding_optimization.schedule.max_coupled_iterations = std::atoi(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_REFACTOR"))
        options.embedding_optimization.schedule.refactor_every =
            options.composite_optimization.schedule.refactor_every = std::atoi(c);
      if (const char* c = std::getenv("GENUSMAP_REPORT_COUPLED_ABOVE"))
        options.embedding_optimization.schedule.coupled_above = std::atof(c);
      const auto start = std::chrono::steady_clock::now();
      const CrossParameterization map = cross_parameterize(pair.source, pair.target, options);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const Composite c = composite_energy(map.metamesh);
      std::size_t flipped = 0, iterations = 0, degenerate = 0;
      for (const ParameterizedMesh* m : {&map.source, &map.target})
        for (const PatchEmbedding& e : m->embedding.patches) {
          flipped += e.flipped;
          iterations = std::max<std::size_t>(iterations, e.optimization_iterations);
          degenerate += e.degenerate_faces;
        }
      const MeshEnergy s = mesh_energy(map.source), t = mesh_energy(map.target);
      const double ratio = double(map.metamesh.mesh.num_vertices()) /
                           double(std::max(pair.source.num_vertices(), pair.target.num_vertices()));
      std::printf(
          "%-40s %-9s src E %.4g -> %.4g  dst E %.4g -> %.4g  composite mean %.4g p95 %.4g max %.3g (%zu "
          "collapsed)  meta %u (%.2fx) %s  flipped %zu  iters<=%zu degenerate %zu  embed %.3f s (opt %.3f) "
          "metamesh %.3f s  map %.3f s  composite opt %.3f s:%s\n",
          pair.name.c_str(), optimize ? "optimized" : "tutte", s.tutte, optimize ? s.optimized : s.tutte,
          t.tutte, optimize ? t.optimized : t.tutte, c.mean, c.p95, c.max, c.collapsed,
          map.metamesh.mesh.num_vertices(), ratio, map.metamesh.converged ? "converged" : "NOT converged",
          flipped, iterations, degenerate, map.seconds.embedding, map.seconds.embedding_optimization,
          map.seconds.metamesh, seconds, map.seconds.composite_optimization,
          composite_text(map.composite).c_str());
      std::fflush(stdout);
      CHECK(flipped == 0);
    }
  }
}

namespace {
double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
}  // namespace

// CPU seconds of the embedding stages on one thread (robust against a loaded machine).
TEST_CASE("embedding optimisation cost", "[.][embedding_optimization_cost]") {
  for (const Pair& pair : report_pairs()) {
    CrossParameterizationOptions options;
    options.optimize_embeddings = false;
    CrossParameterization map = cross_parameterize(pair.source, pair.target, options);
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    EmbeddingOptimizationOptions eo;
    if (const char* it = std::getenv("GENUSMAP_REPORT_ITERATIONS"))
      eo.schedule.max_iterations = std::atoi(it);
    if (const char* c = std::getenv("GENUSMAP_REPORT_COUPLED"))
      eo.schedule.max_coupled_iterations = std::atoi(c);
    if (const char* c = std::getenv("GENUSMAP_REPORT_COUPLED_ABOVE"))
      eo.schedule.coupled_above = std::atof(c);
    CompositeOptimizationOptions co;
    if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_ITERATIONS"))
      co.schedule.max_iterations = std::atoi(c);
    if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_COUPLED"))
      co.schedule.max_coupled_iterations = std::atoi(c);
    if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_COUPLED_ABOVE"))
      co.schedule.coupled_above = std::atof(c);
    if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_ABOVE")) co.run_above = std::atof(c);
    if (const char* c = std::getenv("GENUSMAP_REPORT_REFACTOR"))
      eo.schedule.refactor_every = co.schedule.refactor_every = std::atoi(c);
    if (const char* c = std::getenv("GENUSMAP_REPORT_COMPOSITE_DECREASE"))
      co.schedule.min_relative_decrease = std::atof(c);
    double tutte = 0, optimize = 0;
    const bool direct = std::getenv("GENUSMAP_REPORT_DIRECT") != nullptr;
    const bool no_composite = std::getenv("GENUSMAP_REPORT_NO_COMPOSITE") != nullptr;
    for (ParameterizedMesh* m : {&map.source, &map.target}) {
      double t0 = thread_cpu();
      m->embedding = embed_patches(m->mesh(), m->partition);
      double t1 = thread_cpu();
      if (!direct || m == &map.source) optimize_embedding(m->mesh(), m->partition, m->embedding, eo);
      double t2 = thread_cpu();
      build_locators(*m);
      tutte += t1 - t0;
      optimize += t2 - t1;
    }
    const double t3 = thread_cpu();
    CompositeOptimization c;
    if (!no_composite) c = optimize_composite(map.source, map.target, co);
    const double composite = thread_cpu() - t3;
    const double faces = pair.source.num_faces() + pair.target.num_faces();
    map.metamesh = build_metamesh(map.source, map.target, MetameshOptions{});
    const Composite q = composite_energy(map.metamesh);
    std::printf(
        "%-40s %7.0f faces: CPU Tutte %.3f s, optimisation %.3f s (%.2f s per 100k faces), composite %.3f s "
        "(%.2f s per 100k):%s  | metamesh composite mean %.4g p95 %.4g, %.2fx %s\n",
        pair.name.c_str(), faces, tutte, optimize, optimize / faces * 1e5, composite, composite / faces * 1e5,
        composite_text(c).c_str(), q.mean, q.p95,
        double(map.metamesh.mesh.num_vertices()) /
            double(std::max(pair.source.num_vertices(), pair.target.num_vertices())),
        map.metamesh.converged ? "converged" : "NOT converged");
    std::fflush(stdout);
  }
}
