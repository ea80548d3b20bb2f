// The numeric layer's two sparse solvers on their own: conjugate gradients with the smoothed-
// aggregation multigrid on a closed mesh's Dirichlet Laplacian, the multifrontal Cholesky on a
// disk's Tutte system, each against Eigen's SimplicialLDLT of the same matrix, and the same bits
// on 1 and 2 threads.
#include <catch2/catch.hpp>

#include <tbb/task_arena.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "cotangent.h"
#include "csr.h"
#include "fixtures.h"
#include "laplacian.h"
#include "mesh.h"
#include "multigrid_cg.h"
#include "procedural.h"
#include "sparse_cholesky.h"

using namespace genusmap;
using namespace genusmap::numeric;

namespace {

/// A closed mesh's Dirichlet problem: clamped cotangent weights, u = 0 at vertex 0 and u = 1 at
/// the vertex farthest from it, unknowns in vertex order.
struct ClosedDirichlet {
  Csr matrix;
  ScratchArray<double> rhs;
};

ClosedDirichlet closed_dirichlet(const Mesh& mesh) {
  Index far = 0;
  for (Index v = 1; v < mesh.num_vertices(); ++v)
    if ((mesh.position(v) - mesh.position(0)).squaredNorm() >
        (mesh.position(far) - mesh.position(0)).squaredNorm())
      far = v;
  REQUIRE(far > 0);
  const TwoFixedVertices unknowns{0, far};
  const Index n = mesh.num_vertices() - 2;
  std::vector<double> cot(mesh.num_corners());
  corner_cotangents(mesh, DegenerateCorner::kFloorSine, cot);
  ClosedDirichlet s;
  s.rhs.resize(n);
  s.matrix = dirichlet_laplacian(
      mesh, n, unknowns, [&](Index c) { return std::max(cotangent_edge_weight(mesh, cot, c), 1e-6); },
      [&](Index v) { return v == far ? 1.0 : 0.0; }, s.rhs);
  return s;
}

Eigen::VectorXd ldlt_solve(const Eigen::SparseMatrix<double>& matrix, const Eigen::VectorXd& b) {
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
  REQUIRE(ldlt.info() == Eigen::Success);
  return ldlt.solve(b);
}

struct CgRun {
  std::vector<double> x;
  IterationResult it;
  std::size_t levels = 0;
};

CgRun solve_cg(const Csr& matrix, std::span<const double> rhs, double tol) {
  SmoothedAggregation mg(matrix);
  REQUIRE(mg.usable());
  CgRun run;
  run.levels = mg.levels();
  run.x.assign(rhs.size(), 0.0);
  run.it = conjugate_gradients(mg, rhs, run.x, tol, 500);
  return run;
}

/// A flat grid disk with every vertex moved in all three directions: varied angles, a few obtuse.
Mesh jittered_disk(Index n) {
  const Mesh grid = test::grid_disk(n);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  std::vector<double> p;
  for (Index v = 0; v < grid.num_vertices(); ++v) {
    const Eigen::Vector3d q = grid.position(v);
    p.insert(p.end(), {q.x() + jitter(random), q.y() + jitter(random), jitter(random)});
  }
  Mesh mesh(p, grid.triangles());
  mesh.build_corner_table();
  return mesh;
}

}  // namespace

TEST_CASE("multigrid CG solves a Dirichlet Laplacian to the asked residual and agrees with SimplicialLDLT",
          "[numeric]") {
  Mesh mesh = make_genus_surface(2, 40000);
  mesh.build_corner_table();
  const ClosedDirichlet system = closed_dirichlet(mesh);
  const std::size_t n = system.rhs.size();
  REQUIRE(n > 10000);

  for (const double tol : {1e-6, 1e-10}) {
    INFO("tolerance " << tol);
    const CgRun run = solve_cg(system.matrix, system.rhs, tol);
    CHECK(run.levels >= 2);  // a hierarchy, not only the coarsest factorisation
    REQUIRE(run.it.iterations > 0);
    REQUIRE(run.it.residual <= tol);
    // The residual again, from Eigen's product of the same matrix.
    const Eigen::SparseMatrix<double> a = system.matrix.eigen();
    const Eigen::Map<const Eigen::VectorXd> b(system.rhs.data(), Eigen::Index(n));
    const Eigen::Map<const Eigen::VectorXd> x(run.x.data(), Eigen::Index(n));
    CHECK((b - a * x).norm() / b.norm() == Approx(run.it.residual).epsilon(1e-6));

    const Eigen::VectorXd reference = ldlt_solve(a, b);
    const double largest = (x - reference).cwiseAbs().maxCoeff();
    // Values are in [0, 1]; measured 1.6e-7 at 1e-6 and below 1e-10 at 1e-10.
    CHECK(largest < (tol > 1e-8 ? 1e-6 : 1e-9));
  }
}

TEST_CASE("multigrid CG gives the same bits on 1 and 2 threads", "[numeric]") {
  Mesh mesh = make_genus_surface(3, 30000);
  mesh.build_corner_table();
  tbb::task_arena one(1), two(2);
  const ClosedDirichlet a = one.execute([&] { return closed_dirichlet(mesh); });
  const ClosedDirichlet b = two.execute([&] { return closed_dirichlet(mesh); });
  REQUIRE(std::equal(a.matrix.offset.begin(), a.matrix.offset.end(), b.matrix.offset.begin()));
  REQUIRE(std::equal(a.matrix.column.begin(), a.matrix.column.end(), b.matrix.column.begin()));
  REQUIRE(std::equal(a.matrix.value.begin(), a.matrix.value.end(), b.matrix.value.begin()));
  REQUIRE(std::equal(a.rhs.begin(), a.rhs.end(), b.rhs.begin()));
  const CgRun x1 = one.execute([&] { return solve_cg(a.matrix, a.rhs, 1e-10); });
  const CgRun x2 = two.execute([&] { return solve_cg(a.matrix, a.rhs, 1e-10); });
  REQUIRE(x1.it.iterations == x2.it.iterations);
  REQUIRE(x1.it.residual == x2.it.residual);
  REQUIRE(x1.x == x2.x);
}

TEST_CASE("the multifrontal Cholesky agrees with SimplicialLDLT on a Tutte system", "[numeric]") {
  const Mesh mesh = jittered_disk(60);
  // Interior vertices are free, the boundary goes onto the unit circle by its angle about the centre.
  std::vector<Index> interior;
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    if (!mesh.is_boundary_vertex(v)) interior.push_back(v);
  std::vector<Index> column(mesh.num_vertices(), kInvalid);
  for (Index i = 0; i < interior.size(); ++i) column[interior[i]] = i;
  std::vector<int> start{0}, neighbour;
  for (const Index v : interior) {
    const Index first = mesh.vertex_corner(v);
    Index c = first;
    do {
      if (const Index j = mesh.vertex(Mesh::next(c)); column[j] != kInvalid)
        neighbour.push_back(int(column[j]));
      c = mesh.swing_next(c);
    } while (c != first);
    start.push_back(int(neighbour.size()));
  }
  const DissectionTree tree = nested_dissection(start, neighbour);
  REQUIRE(tree.order.size() == interior.size());
  REQUIRE(tree.nodes.size() > 10);
  std::vector<Index> free(interior.size());
  for (std::size_t k = 0; k < free.size(); ++k) {
    free[k] = interior[tree.order[k]];
    column[free[k]] = Index(k);
  }
  const auto fixed = [&](Index v) {
    const Eigen::Vector3d p = mesh.position(v) - Eigen::Vector3d(30, 30, 0);
    const double angle = std::atan2(p.y(), p.x());
    return Eigen::Vector2d(std::cos(angle), std::sin(angle));
  };
  std::vector<Index> faces(mesh.num_faces());
  for (Index f = 0; f < mesh.num_faces(); ++f) faces[f] = f;
  Index boundary_edges = 0;
  for (Index c = 0; c < mesh.num_corners(); ++c) boundary_edges += mesh.opposite(c) == kInvalid;
  std::vector<double> cot(mesh.num_corners());
  SparseRows a;
  Eigen::MatrixX2d rhs = Eigen::MatrixX2d::Zero(Eigen::Index(free.size()), 2);
  floored_cotangent_rows(mesh, faces, (3 * faces.size() + boundary_edges) / 2, DegenerateCorner::kZero, 0.05,
                         VertexTable{free, column}, fixed, cot, a, rhs);
  REQUIRE(a.rows() == int(free.size()));

  MultifrontalCholesky cholesky;
  REQUIRE(cholesky.factorize(a, tree));
  Eigen::MatrixX2d x = rhs;
  cholesky.solve(x);

  std::vector<Eigen::Triplet<double>> entries;
  for (int i = 0; i < a.rows(); ++i)
    for (int e = a.row_start[i]; e < a.row_start[i + 1]; ++e)
      entries.emplace_back(i, a.column[e], a.value[e]);
  Eigen::SparseMatrix<double> matrix(a.rows(), a.rows());
  matrix.setFromTriplets(entries.begin(), entries.end());
  REQUIRE((matrix - Eigen::SparseMatrix<double>(matrix.transpose())).norm() == 0.0);
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
  REQUIRE(ldlt.info() == Eigen::Success);
  const Eigen::MatrixX2d reference = ldlt.solve(rhs);
  CHECK((x - reference).cwiseAbs().maxCoeff() < 1e-10);
  // Tutte: every interior point inside the unit disk (maximum principle).
  CHECK(x.rowwise().norm().maxCoeff() < 1.0);

  // A matrix that is not positive definite is refused, not factorised.
  SparseRows indefinite = a;
  for (int e = indefinite.row_start[a.rows() / 2]; e < indefinite.row_start[a.rows() / 2 + 1]; ++e)
    if (indefinite.column[e] == a.rows() / 2) indefinite.value[e] = -indefinite.value[e];
  MultifrontalCholesky refused;
  CHECK(!refused.factorize(indefinite, tree));
}
