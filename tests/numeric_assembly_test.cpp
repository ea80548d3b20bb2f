// The numeric layer's building blocks: deterministic reductions (the documented association order,
// whatever the number of threads), the cotangent's two degenerate-corner policies, and Laplacian
// rows and systems.
#include <catch2/catch.hpp>

#include <tbb/task_arena.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <tuple>
#include <utility>
#include <vector>

#include "cotangent.h"
#include "csr.h"
#include "fixtures.h"
#include "laplacian.h"
#include "mesh.h"
#include "procedural.h"
#include "reductions.h"

using namespace genusmap;
using namespace genusmap::numeric;

namespace {

/// Terms of widely different magnitudes and signs: any other association order changes the sum.
std::vector<double> awkward_terms(std::size_t n) {
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> mantissa(-1, 1);
  std::uniform_int_distribution<int> exponent(-30, 30);
  std::vector<double> t(n);
  for (double& x : t) x = std::ldexp(mantissa(random), exponent(random));
  return t;
}

/// The sum in blocks of kBlock, each summed from its start, then the block sums in block order.
double blocked_reference(std::span<const double> t) {
  double total = 0;
  for (std::size_t begin = 0; begin < t.size(); begin += kBlock) {
    double s = 0;
    for (std::size_t i = begin; i < std::min(t.size(), begin + kBlock); ++i) s += t[i];
    total += s;
  }
  return total;
}

}  // namespace

TEST_CASE("deterministic reductions follow their block order on 1 and 2 threads", "[numeric]") {
  const std::vector<double> t = awkward_terms(100 * kBlock + 17), u = awkward_terms(100 * kBlock + 17);
  const double reference = blocked_reference(t);
  double plain = 0;
  for (double x : t) plain += x;
  REQUIRE(plain != reference);  // the order matters for these terms, so the test can see another one
  std::vector<double> products(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) products[i] = t[i] * u[i];
  const double dot_reference = blocked_reference(products);
  double largest = 0;
  for (double x : t) largest = std::max(largest, x);

  for (const int threads : {1, 2}) {
    INFO(threads << " threads");
    tbb::task_arena arena(threads);
    arena.execute([&] {
      REQUIRE(deterministic_sum(t.size(), [&](std::size_t i) { return t[i]; }) == reference);
      REQUIRE(dot(t, u) == dot_reference);
      double first = 0, second = 0;
      deterministic_sums(
          t.size(),
          [&](std::size_t i) {
            return std::pair{t[i], products[i]};
          },
          first, second);
      REQUIRE(first == reference);
      REQUIRE(second == dot_reference);
      REQUIRE(parallel_max(t.size(), [&](std::size_t i) { return t[i]; }) == largest);
    });
  }
  REQUIRE(deterministic_sum(0, [](std::size_t) { return 1.0; }) == 0.0);
  REQUIRE(parallel_max(0, [](std::size_t) { return 1.0; }) == 0.0);
}

TEST_CASE("cotangent policies on a zero-area triangle", "[numeric]") {
  // Vertex 1 lies on the segment from 0 to 2; vertex 4 coincides with vertex 3.
  const std::vector<double> p = {0, 0, 0, 1, 0, 0, 3, 0, 0, 0, 1, 0, 0, 1, 0};
  const Mesh mesh(p, std::vector<Index>{0, 1, 2, 2, 3, 4});
  // kFloorSine: the sine floored at 1e-10 |e1| |e2|, so a needle corner gets a large finite
  // cotangent of its cosine's sign.
  CHECK(corner_cotangent(mesh, 0, DegenerateCorner::kFloorSine) == Approx(1e10));   // angle 0
  CHECK(corner_cotangent(mesh, 1, DegenerateCorner::kFloorSine) == Approx(-1e10));  // angle pi
  CHECK(corner_cotangent(mesh, 2, DegenerateCorner::kFloorSine) == Approx(1e10));
  // A zero-length edge: no angle at all; the floor stays positive, the cotangent 0.
  CHECK(corner_cotangent(mesh, 4, DegenerateCorner::kFloorSine) == 0.0);
  CHECK(std::isfinite(corner_cotangent(mesh, 3, DegenerateCorner::kFloorSine)));
  // kZero: every corner of a triangle without area gives 0.
  for (Index c = 0; c < 6; ++c) CHECK(corner_cotangent(mesh, c, DegenerateCorner::kZero) == 0.0);

  // On a proper triangle both policies are the cotangent: a right isosceles triangle.
  const std::vector<double> q = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Mesh right(q, std::vector<Index>{0, 1, 2});
  for (const DegenerateCorner policy : {DegenerateCorner::kFloorSine, DegenerateCorner::kZero}) {
    CHECK(corner_cotangent(right, 0, policy) == Approx(0.0).margin(1e-15));
    CHECK(corner_cotangent(right, 1, policy) == Approx(1.0));
    CHECK(corner_cotangent(right, 2, policy) == Approx(1.0));
  }
  CHECK(planar_cotangent({0, 0}, {1, 0}, {1, 1}) == Approx(1.0));
  CHECK(planar_cotangent({0, 0}, {1, 1}, {1, 0}) == Approx(1.0));  // either orientation
}

TEST_CASE(
    "Dirichlet rows: the diagonal and fixed shares in fan order, columns sorted, double edges kept or merged",
    "[numeric]") {
  // The octahedron's top vertex 4: its fan is 0, 1, 2, 3 (faces 0 1 4, 1 2 4, 2 3 4, 3 0 4).
  Mesh mesh = test::octahedron();
  mesh.build_corner_table();
  std::vector<Index> fan;
  for_each_fan_corner(mesh, 4, [&](Index c) { fan.push_back(mesh.vertex(Mesh::next(c))); });
  std::sort(fan.begin(), fan.end());
  REQUIRE(fan == std::vector<Index>{0, 1, 2, 3});
  // Weights by neighbour; 1 and 3 fixed; vertex 4 is row 2, 0 is column 7, 2 is column 5.
  const auto weight = [&](Index c) { return double(1 + mesh.vertex(Mesh::next(c))); };
  struct Unknowns {
    Index vertex_of(Index i) const { return i == 2 ? 4 : kInvalid; }
    bool is_free(Index v) const { return v == 0 || v == 2 || v == 4; }
    Index column(Index v) const { return v == 0 ? 7 : v == 2 ? 5 : 2; }
  };
  std::vector<std::pair<Index, double>> shares;
  std::vector<std::pair<int, double>> entries;
  dirichlet_row(
      mesh, Unknowns{}, 2, weight, [&](Index j, double w) { shares.emplace_back(j, w); },
      ParallelEdges::kSeparate, entries);
  REQUIRE(entries == std::vector<std::pair<int, double>>{{2, 10.0}, {5, -3.0}, {7, -1.0}});
  std::sort(shares.begin(), shares.end());
  REQUIRE(shares == std::vector<std::pair<Index, double>>{{1, 2.0}, {3, 4.0}});

  // A double edge (column 3 twice): kept as two entries, or merged left to right.
  const std::vector<std::pair<int, double>> row = {{3, -0.5}, {0, -1.0}, {3, -0.125}};
  entries = row;
  finish_dirichlet_row(1, 1.625, ParallelEdges::kSeparate, entries);
  REQUIRE(entries == std::vector<std::pair<int, double>>{{0, -1.0}, {1, 1.625}, {3, -0.5}, {3, -0.125}});
  entries = row;
  finish_dirichlet_row(1, 1.625, ParallelEdges::kMerged, entries);
  REQUIRE(entries == std::vector<std::pair<int, double>>{{0, -1.0}, {1, 1.625}, {3, -0.625}});
}

TEST_CASE("a cotangent Dirichlet Laplacian is symmetric bit for bit, its rows summing to their fixed shares",
          "[numeric]") {
  Mesh mesh = make_torus(2.0, 0.7, 40, 17);
  mesh.build_corner_table();
  const Index nv = mesh.num_vertices(), fixed_vertex = 5;
  std::vector<Index> column(nv), vertex;
  for (Index v = 0; v < nv; ++v) {
    column[v] = v == fixed_vertex ? kInvalid : Index(vertex.size());
    if (v != fixed_vertex) vertex.push_back(v);
  }
  std::vector<double> cot(mesh.num_corners());
  corner_cotangents(mesh, DegenerateCorner::kFloorSine, cot);
  ScratchArray<double> rhs(nv - 1);
  const Csr a = dirichlet_laplacian(
      mesh, nv - 1, VertexTable{vertex, column}, [&](Index c) { return cotangent_edge_weight(mesh, cot, c); },
      [](Index) { return 2.0; }, rhs);
  const Eigen::SparseMatrix<double> matrix = a.eigen();
  REQUIRE((matrix - Eigen::SparseMatrix<double>(matrix.transpose())).norm() == 0.0);
  // Each row sums to minus the weights to the fixed vertex: b / 2.
  for (int i = 0; i < a.rows; ++i) {
    double sum = 0;
    for (int k = a.offset[i]; k < a.offset[i + 1]; ++k) sum += a.value[k];
    CHECK(sum == Approx(rhs[i] / 2).margin(1e-12));
  }
  double shares = 0;
  for (double b : rhs) shares += b;
  CHECK(shares > 0);  // the fixed vertex's neighbours have their share

  // The same system from the edge list: graph_dirichlet_laplacian with vertex 0 fixed.
  const std::vector<std::tuple<Index, Index, double>> edges = {
      {0, 1, 1.0}, {1, 2, 0.5}, {0, 2, 0.25}, {2, 3, 2.0}};
  std::vector<std::tuple<Index, Index, double>> fixed;
  const Eigen::SparseMatrix<double> g = graph_dirichlet_laplacian(
      3, 1, edges, [&](Index row, Index v, double w) { fixed.emplace_back(row, v, w); });
  Eigen::Matrix3d expected;
  expected << 1.5, -0.5, 0, -0.5, 2.75, -2, 0, -2, 2;
  CHECK(Eigen::Matrix3d(g.toDense()) == expected);
  REQUIRE(fixed == std::vector<std::tuple<Index, Index, double>>{{0, 0, 1.0}, {1, 0, 0.25}});
}
