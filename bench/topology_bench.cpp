// The whole topology stage (fair Morse function, classification, Reeb graph, pairing, Jacobi loops,
// genus reduction) at ~100k and ~1M faces on generated genus-8 surfaces, plus the shared meshes.
// Targets on 2 cores: 1M faces in <= 3 s, and <= 0.5x one Eigen SimplicialLDLT solve of the same
// clamped-cotangent Laplacian, measured here in the same run; 100k -> 1M at most 11x.
// Prints figures; never fails.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "bench_timing.h"
#include "genus_reduction.h"
#include "jacobi_loops.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "procedural.h"

using namespace genusmap;
using bench::Clock;
using bench::best_seconds;
using bench::peak_rss_mib;
using bench::seconds_since;

namespace {

/// Baseline: the Dirichlet problem of the fair Morse function (f = 0 at the lowest vertex, 1 at the
/// highest, cotangent weights clamped to 1e-6) solved by a sparse direct factorisation.
double direct_solve_seconds(const Mesh& mesh) {
  const Index n = mesh.num_vertices();
  Index lo = 0, hi = 0;
  for (Index v = 0; v < n; ++v) {
    if (mesh.y()[v] < mesh.y()[lo]) lo = v;
    if (mesh.y()[v] > mesh.y()[hi]) hi = v;
  }
  const auto start = Clock::now();
  std::vector<Eigen::Triplet<double>> entries;
  std::vector<double> diagonal(n, 0.0);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
    const Eigen::Vector3d a = mesh.position(mesh.vertex(Mesh::next(c))) - p;
    const Eigen::Vector3d b = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
    const double w = std::max(1e-6, 0.5 * a.dot(b) / std::max(1e-300, a.cross(b).norm()));
    const Index i = mesh.vertex(Mesh::next(c)), j = mesh.vertex(Mesh::prev(c));
    diagonal[i] += w;
    diagonal[j] += w;
    const bool fi = i == lo || i == hi, fj = j == lo || j == hi;
    if (!fi && !fj) {
      entries.emplace_back(i, j, -w);
      entries.emplace_back(j, i, -w);
    } else if (!fi && j == hi) {
      rhs[i] += w;
    } else if (!fj && i == hi) {
      rhs[j] += w;
    }
  }
  for (Index v = 0; v < n; ++v) entries.emplace_back(v, v, v == lo || v == hi ? 1.0 : diagonal[v]);
  rhs[hi] = 1.0;
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(matrix);
  const Eigen::VectorXd f = solver.solve(rhs);
  if (!(f.allFinite())) std::printf("  (direct solve failed)\n");
  return seconds_since(start);
}

struct Figures {
  double total = 0;
};

Figures run(const std::string& name, const Mesh& input, bool with_baseline) {
  Mesh mesh = input;
  mesh.build_corner_table();
  const int genus = validate_mesh(mesh).genus.value_or(-1);
  const auto start = Clock::now();
  const TunnelLoops found = find_tunnel_loops(mesh);
  const auto reduce_start = Clock::now();
  std::vector<std::vector<Index>> loops;
  for (const auto& loop : found.loops.loops) loops.push_back(loop.vertices);
  const GenusReduction reduced = reduce_genus(found.loops.mesh, loops);
  const double reduce = seconds_since(reduce_start);
  const double total = seconds_since(start);
  const MorseSolveStats stats = last_morse_solve_stats();
  std::printf("%s: %u faces, genus %d -> %zu loops, reduced genus %d\n", name.c_str(), mesh.num_faces(), genus,
              found.loops.loops.size(), validate_mesh(reduced.mesh).genus.value_or(-1));
  std::printf("  solve %.3f s (%d iterations, residual %.1e, %d attempts)  classify %.3f  reeb %.3f  pairing %.4f"
              "  loops %.3f  reduction %.3f\n",
              found.solve_seconds, stats.iterations, stats.residual, stats.attempts, found.classify_seconds,
              found.reeb_seconds, found.pairing_seconds, found.trace_seconds, reduce);
  std::printf("  whole topology stage %.3f s (%.2f M faces/s)\n", total, mesh.num_faces() / total / 1e6);
  if (with_baseline) {
    const double direct = direct_solve_seconds(mesh);
    std::printf("  baseline: one SimplicialLDLT solve %.3f s; topology stage / direct solve = %.2f (target <= 0.5)\n",
                direct, total / direct);
  }
  std::fflush(stdout);
  return {total};
}

}  // namespace

int main() {
  std::printf("genusmap topology bench\n");
  const Figures small = run("genus-8 plate 100k", make_genus_surface(8, 100000), true);
  const Figures large = run("genus-8 plate 1M", make_genus_surface(8, 1000000), true);
  std::printf("100k -> 1M faces: %.1fx (target <= 11x)\n", large.total / small.total);
  const std::filesystem::path shared = GENUSMAP_SHARED_MESHES;
  if (std::filesystem::is_directory(shared)) {
    for (const char* file : {"torus-25v.obj", "kitten-750v.obj", "skull-5k.obj", "3holes.off", "fertility.off",
                             "bunny-30k.obj", "armadillo-14k.obj"})
      run(file, io::read_mesh(shared / file).mesh, false);
  } else {
    std::printf("shared meshes: skipped (../shared/meshes is absent)\n");
  }
}
