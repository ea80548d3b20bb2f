// Critical points from lower links, and the fair Morse function: exactly one minimum, one maximum
// and 2g saddles on procedural shapes of genus 0..32, coarse and moderate, on every closed mesh of the
// public suite (including cow.off and knight-502v.off, which break plain cotangent weights), in
// other orientations, and the same bits for any number of threads.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <numeric>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <tbb/task_arena.h>
#include <Eigen/SparseCholesky>

#include "errors.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morse_function.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh with_corners(Mesh mesh) {
  mesh.build_corner_table();
  return mesh;
}

int genus_of(const Mesh& mesh) {
  const TopologyReport r = validate_mesh(mesh);
  REQUIRE(r.genus);
  return *r.genus;
}

/// Ranks of the SoS order of `value`: by value, ties by vertex index.
std::vector<Index> sos_ranks(const std::vector<double>& value) {
  std::vector<Index> order(value.size());
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(),
            [&](Index a, Index b) { return value[a] < value[b] || (value[a] == value[b] && a < b); });
  std::vector<Index> rank(value.size());
  for (Index i = 0; i < order.size(); ++i) rank[order[i]] = i;
  return rank;
}

long long chi_of(const CriticalPoints& cp) { return (long long)cp.minima + cp.maxima - cp.saddles; }

void require_consistent(const CriticalPoints& cp, std::span<const Index> rank) {
  REQUIRE(cp.vertices.size() == cp.type.size());
  REQUIRE(cp.vertices.size() == cp.multiplicity.size());
  Index minima = 0, maxima = 0, saddles = 0;
  for (std::size_t i = 0; i < cp.vertices.size(); ++i) {
    if (i > 0) REQUIRE(rank[cp.vertices[i - 1]] < rank[cp.vertices[i]]);
    REQUIRE(cp.type[i] != CriticalType::kRegular);
    minima += cp.type[i] == CriticalType::kMinimum;
    maxima += cp.type[i] == CriticalType::kMaximum;
    if (cp.type[i] == CriticalType::kSaddle) {
      REQUIRE(cp.multiplicity[i] >= 1);
      saddles += cp.multiplicity[i];
    } else {
      REQUIRE(cp.multiplicity[i] == 1);
    }
  }
  REQUIRE(minima == cp.minima);
  REQUIRE(maxima == cp.maxima);
  REQUIRE(saddles == cp.saddles);
}

/// What fair_morse_function() promises, checked from scratch.
void require_fair(const Mesh& mesh, const MorseFunction& f,
                  const Orientation& orientation = Orientation::standard()) {
  const Index nv = mesh.num_vertices();
  const int genus = genus_of(mesh);
  REQUIRE(f.value.size() == nv);
  REQUIRE(f.order.size() == nv);
  REQUIRE(f.rank.size() == nv);

  // The fixed vertices: first and last in the SoS order of screen height.
  const std::vector<Index> height_rank = sos_ranks(screen_coordinates(mesh, orientation).y);
  REQUIRE(height_rank[f.minimum] == 0);
  REQUIRE(height_rank[f.maximum] == nv - 1);
  REQUIRE(f.value[f.minimum] == 0.0);
  REQUIRE(f.value[f.maximum] == 1.0);
  REQUIRE(*std::min_element(f.value.begin(), f.value.end()) >= 0.0);
  REQUIRE(*std::max_element(f.value.begin(), f.value.end()) <= 1.0);

  // order and rank: inverse permutations, sorted by (value, index).
  REQUIRE(f.rank == sos_ranks(f.value));
  for (Index i = 0; i < nv; ++i) REQUIRE(f.rank[f.order[i]] == i);
  REQUIRE(f.order.front() == f.minimum);
  REQUIRE(f.order.back() == f.maximum);

  const CriticalPoints cp = classify_critical_points(mesh, f.rank);
  require_consistent(cp, f.rank);
  CHECK(cp.minima == 1);
  CHECK(cp.maxima == 1);
  CHECK(cp.saddles == Index(2 * genus));
  REQUIRE(cp.vertices.front() == f.minimum);
  REQUIRE(cp.vertices.back() == f.maximum);
}

// An independent assembly of the same Dirichlet problem (clamped cotangent weights, as documented in
// morse_function.cpp), solved directly: the reference the iterative solve is compared with.
std::vector<double> direct_reference(const Mesh& mesh, Index minimum, Index maximum) {
  const Index nv = mesh.num_vertices();
  auto cot = [&](Index c) {
    const Eigen::Vector3d p = mesh.position(mesh.vertex(c));
    const Eigen::Vector3d e1 = mesh.position(mesh.vertex(Mesh::next(c))) - p;
    const Eigen::Vector3d e2 = mesh.position(mesh.vertex(Mesh::prev(c))) - p;
    return e1.dot(e2) / e1.cross(e2).norm();
  };
  std::vector<Index> unknown(nv, kInvalid);
  Index n = 0;
  for (Index v = 0; v < nv; ++v)
    if (v != minimum && v != maximum) unknown[v] = n++;
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (Index c = 0; c < mesh.num_corners(); ++c) {
    // Each half-edge a -> d once: the edge opposite corner c, weighted from both its corners.
    const Index a = mesh.vertex(Mesh::next(c)), d = mesh.vertex(Mesh::prev(c));
    const double w = std::max(0.5 * (cot(c) + cot(mesh.opposite(c))), 1e-6);
    if (unknown[a] == kInvalid) continue;
    triplets.emplace_back(unknown[a], unknown[a], w);
    if (unknown[d] != kInvalid)
      triplets.emplace_back(unknown[a], unknown[d], -w);
    else if (d == maximum)
      b[unknown[a]] += w;
  }
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(matrix);
  REQUIRE(ldlt.info() == Eigen::Success);
  const Eigen::VectorXd x = ldlt.solve(b);
  std::vector<double> value(nv, 0.0);
  value[maximum] = 1.0;
  for (Index v = 0; v < nv; ++v)
    if (unknown[v] != kInvalid) value[v] = x[unknown[v]];
  return value;
}

MorseFunction single_threaded(const Mesh& mesh, const Orientation& orientation) {
  tbb::task_arena arena(1);
  return arena.execute([&] { return fair_morse_function(mesh, orientation); });
}

/// Two icospheres' worth of surface placed apart: closed, manifold, chi = 2 + 0 but not connected.
Mesh sphere_and_torus() {
  const Mesh s = make_sphere(1), t = make_torus(2, 0.7, 12, 6);
  std::vector<double> p;
  std::vector<Index> tri;
  for (Index v = 0; v < s.num_vertices(); ++v) p.insert(p.end(), {s.x()[v], s.y()[v], s.z()[v]});
  for (Index v = 0; v < t.num_vertices(); ++v) p.insert(p.end(), {t.x()[v] + 10, t.y()[v], t.z()[v]});
  tri.assign(s.triangles().begin(), s.triangles().end());
  for (Index i : t.triangles()) tri.push_back(i + s.num_vertices());
  return Mesh(p, tri);
}

/// A surface of revolution about x: a unit ball over x in [0, 2], then a tube of radius r and length
/// `length` with a round end. The harmonic function tends to a constant in the tube, exponentially
/// (like exp(-x / r)), until double precision cannot tell its vertices apart.
Mesh lollipop(double r, double length) {
  const Index around = 16;
  const double spacing = 0.8 * r, end = 2 + length;
  std::vector<double> xs, radius;
  for (double x = spacing; x < end; x += spacing) {
    const double ball = std::sqrt(std::max(0.0, 1 - (x - 1) * (x - 1)));
    const double cap = end - r;
    const double tube = x < cap ? r : std::sqrt(std::max(0.0, r * r - (x - cap) * (x - cap)));
    xs.push_back(x);
    radius.push_back(std::max(x < 2 ? ball : 0.0, tube));
  }
  const Index rings = Index(xs.size());
  std::vector<double> p;
  for (Index k = 0; k < rings; ++k)
    for (Index j = 0; j < around; ++j) {
      const double a = 2 * std::numbers::pi * j / around;
      p.insert(p.end(), {xs[k], radius[k] * std::cos(a), radius[k] * std::sin(a)});
    }
  const Index left = rings * around, right = left + 1;
  p.insert(p.end(), {0, 0, 0, end, 0, 0});
  auto id = [&](Index k, Index j) { return k * around + j % around; };
  std::vector<Index> t;
  for (Index j = 0; j < around; ++j)
    t.insert(t.end(), {left, id(0, j + 1), id(0, j), right, id(rings - 1, j), id(rings - 1, j + 1)});
  for (Index k = 0; k + 1 < rings; ++k)
    for (Index j = 0; j < around; ++j)
      t.insert(t.end(), {id(k, j), id(k, j + 1), id(k + 1, j + 1), id(k, j), id(k + 1, j + 1), id(k + 1, j)});
  return Mesh(p, t);
}

}  // namespace

// ---- classify_critical_points ------------------------------------------------------------------

TEST_CASE("lower links of an octahedron", "[morse]") {
  const Mesh mesh = with_corners(octahedron());  // 0..3 equator, 4 top, 5 bottom
  SECTION("height: one minimum, one maximum") {
    const std::vector<Index> rank = sos_ranks({0, 0, 0, 0, 1, -1});
    const CriticalPoints cp = classify_critical_points(mesh, rank);
    require_consistent(cp, rank);
    REQUIRE(cp.vertices == std::vector<Index>{5, 4});
    REQUIRE(cp.type == std::vector<CriticalType>{CriticalType::kMinimum, CriticalType::kMaximum});
    REQUIRE(cp.saddles == 0);
  }
  SECTION("a saddle between two maxima") {
    // Order 5, 0, 2, 4, 1, 3: the top's link alternates below (0, 2) and above (1, 3).
    std::vector<Index> rank(6);
    const Index order[] = {5, 0, 2, 4, 1, 3};
    for (Index i = 0; i < 6; ++i) rank[order[i]] = i;
    const CriticalPoints cp = classify_critical_points(mesh, rank);
    require_consistent(cp, rank);
    REQUIRE(cp.vertices == std::vector<Index>{5, 4, 1, 3});
    REQUIRE(cp.type == std::vector<CriticalType>{CriticalType::kMinimum, CriticalType::kSaddle,
                                                 CriticalType::kMaximum, CriticalType::kMaximum});
    REQUIRE(cp.multiplicity[1] == 1);
    REQUIRE(chi_of(cp) == 2);
  }
}

TEST_CASE("a monkey saddle counts twice", "[morse]") {
  // Hexagonal bipyramid: equator 0..5, apex 6 above, 7 below.
  std::vector<double> p;
  for (int i = 0; i < 6; ++i)
    p.insert(p.end(), {std::cos(i * std::numbers::pi / 3), std::sin(i * std::numbers::pi / 3), 0.0});
  p.insert(p.end(), {0, 0, 1, 0, 0, -1});
  std::vector<Index> t;
  for (Index i = 0; i < 6; ++i) t.insert(t.end(), {i, (i + 1) % 6, 6, (i + 1) % 6, i, 7});
  const Mesh mesh = with_corners(Mesh(p, t));
  // Apex between alternate equator vertices: 7, 0, 2, 4 below it, then 6, then 1, 3, 5.
  std::vector<Index> rank(8);
  const Index order[] = {7, 0, 2, 4, 6, 1, 3, 5};
  for (Index i = 0; i < 8; ++i) rank[order[i]] = i;
  const CriticalPoints cp = classify_critical_points(mesh, rank);
  require_consistent(cp, rank);
  REQUIRE(cp.vertices == std::vector<Index>{7, 6, 1, 3, 5});
  REQUIRE(cp.type[1] == CriticalType::kSaddle);
  REQUIRE(cp.multiplicity[1] == 2);
  REQUIRE(cp.saddles == 2);
  REQUIRE(cp.maxima == 3);
  REQUIRE(chi_of(cp) == 2);
}

TEST_CASE("height functions obey minima - saddles + maxima = 2 - 2g", "[morse]") {
  SECTION("an upright torus: 1 minimum, 1 maximum, 2 saddles") {
    const Mesh mesh = with_corners(make_torus(2.0, 0.7, 48, 24));
    // Slightly tilted, so that no two vertices share a height.
    const Orientation o = Orientation::from_up_view({0.01, 1, 0.02}, {0, 0, -1});
    const std::vector<Index> rank = sos_ranks(screen_coordinates(mesh, o).y);
    const CriticalPoints cp = classify_critical_points(mesh, rank);
    require_consistent(cp, rank);
    REQUIRE(cp.minima == 1);
    REQUIRE(cp.maxima == 1);
    REQUIRE(cp.saddles == 2);
  }
  SECTION("raw heights with ties, and random orders") {
    std::mt19937 random(7);
    for (const auto& [mesh, genus] : {std::pair{with_corners(make_torus(2.0, 0.7, 24, 12)), 1},
                                      std::pair{with_corners(make_torus(2.0, 0.7, 5, 3)), 1},
                                      std::pair{with_corners(make_genus_surface(5, 4000)), 5},
                                      std::pair{with_corners(make_sphere(2)), 0}}) {
      const long long expected_chi = 2 - 2 * genus;
      for (const Eigen::Vector3d& up :
           {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1)}) {
        const std::vector<Index> rank =
            sos_ranks(screen_coordinates(mesh, Orientation::from_up_view(up, {1, 1, 1})).y);
        const CriticalPoints cp = classify_critical_points(mesh, rank);
        require_consistent(cp, rank);
        REQUIRE(chi_of(cp) == expected_chi);
      }
      std::vector<Index> rank(mesh.num_vertices());
      std::iota(rank.begin(), rank.end(), Index{0});
      std::shuffle(rank.begin(), rank.end(), random);
      const CriticalPoints cp = classify_critical_points(mesh, rank);
      require_consistent(cp, rank);
      REQUIRE(chi_of(cp) == expected_chi);
      REQUIRE(cp.minima + cp.maxima > 2);  // a random order is anything but fair
    }
  }
}

// ---- fair_morse_function -----------------------------------------------------------------------

TEST_CASE("fair Morse functions of procedural shapes", "[morse]") {
  SECTION("spheres and tori") {
    for (const Mesh& mesh :
         {with_corners(make_sphere(0)), with_corners(make_sphere(3)), with_corners(make_sphere(5)),
          with_corners(make_torus(2.0, 0.7, 5, 3)), with_corners(make_torus(2.0, 0.7, 3, 3)),
          with_corners(make_torus(2.0, 0.7, 120, 60)), with_corners(grid_torus(10, 6)),
          with_corners(tetrahedron())}) {
      INFO(mesh.num_vertices() << " vertices");
      require_fair(mesh, fair_morse_function(mesh));
    }
  }
  SECTION("genus g plates, coarse and moderate") {
    for (int genus : {0, 1, 2, 3, 5, 8, 13, 32}) {
      for (Index faces :
           {Index(250 * (genus + 1)), Index(500 * (genus + 1)), std::max<Index>(20000, 1000 * (genus + 1))}) {
        INFO("genus " << genus << ", " << faces << " faces");
        const Mesh mesh = with_corners(make_genus_surface(genus, faces));
        require_fair(mesh, fair_morse_function(mesh));
      }
    }
  }
}

TEST_CASE("the iterative solve agrees with a direct one", "[morse]") {
  for (const Mesh& mesh : {with_corners(make_genus_surface(3, 30000)), with_corners(make_sphere(5))}) {
    const MorseFunction f = fair_morse_function(mesh);
    const MorseSolveStats& stats = f.stats;
    REQUIRE(!stats.direct);
    REQUIRE(stats.iterations > 0);
    REQUIRE(stats.attempts >= 1);
    REQUIRE(stats.residual <= 1e-6);
    REQUIRE(stats.solve_seconds > 0);
    REQUIRE(stats.setup_seconds <= stats.solve_seconds);
    const std::vector<double> reference = direct_reference(mesh, f.minimum, f.maximum);
    double largest = 0;
    for (Index v = 0; v < mesh.num_vertices(); ++v)
      largest = std::max(largest, std::abs(f.value[v] - reference[v]));
    CHECK(largest < 1e-6);  // measured: 7.6e-8 and 7.3e-8
  }
  // Small meshes are solved directly.
  const Mesh coarse = with_corners(make_genus_surface(1, 500));
  const MorseFunction f = fair_morse_function(coarse);
  REQUIRE(f.stats.direct);
  REQUIRE(f.stats.iterations == 0);
  const std::vector<double> reference = direct_reference(coarse, f.minimum, f.maximum);
  for (Index v = 0; v < coarse.num_vertices(); ++v) REQUIRE(f.value[v] == Approx(reference[v]).margin(1e-12));
}

TEST_CASE("fair Morse functions in other orientations", "[morse]") {
  const Mesh mesh = with_corners(make_genus_surface(3, 12000));
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  for (const Orientation& o :
       {Orientation::from_up_view({1, 0, 0}, {0, 0, -1}), Orientation::from_up_view({0, 0, 1}, {0, 1, 0}),
        Orientation::from_up_view({1, 1, 0}, {0, 0, -1}), Orientation::from_rotation(turn)}) {
    INFO("up " << o.rotation.row(1));
    require_fair(mesh, fair_morse_function(mesh, o), o);
  }
}

TEST_CASE("fair Morse functions are deterministic", "[morse]") {
  const Mesh mesh = with_corners(make_genus_surface(5, 40000));
  const Orientation o = Orientation::from_up_view({0.2, 1, 0}, {0, 0, -1});
  const MorseFunction a = fair_morse_function(mesh, o);
  const MorseFunction b = fair_morse_function(mesh, o);
  const MorseFunction c = single_threaded(mesh, o);
  REQUIRE(a.value == b.value);
  REQUIRE(a.value == c.value);  // bit for bit, whatever the number of threads
  REQUIRE(a.order == c.order);
  REQUIRE(a.rank == c.rank);
  const std::vector<Index> rank(a.rank.begin(), a.rank.end());
  tbb::task_arena arena(1);
  const CriticalPoints one = arena.execute([&] { return classify_critical_points(mesh, rank); });
  const CriticalPoints all = classify_critical_points(mesh, rank);
  REQUIRE(one.vertices == all.vertices);
  REQUIRE(one.type == all.type);
}

TEST_CASE("solver statistics come with each result", "[morse]") {
  const Mesh big = with_corners(make_genus_surface(2, 20000));
  const Mesh small = with_corners(make_torus(2.0, 0.7, 8, 4));
  // Two solves at once: each result carries the statistics of its own solve.
  MorseFunction other;
  std::thread thread([&] { other = fair_morse_function(small); });
  const MorseFunction mine = fair_morse_function(big);
  thread.join();
  REQUIRE(mine.stats.iterations > 0);
  REQUIRE(!mine.stats.direct);
  REQUIRE(other.stats.direct);
  REQUIRE(other.stats.iterations == 0);
  REQUIRE(fair_morse_function(big).stats.iterations == mine.stats.iterations);
}

TEST_CASE("fair Morse functions refuse what is not one closed surface", "[morse]") {
  REQUIRE_THROWS_WITH(fair_morse_function(with_corners(grid_disk(4))), Catch::Contains("boundary"));
  // Two tetrahedra: Euler characteristic 4.
  const Mesh a = tetrahedron();
  std::vector<double> p;
  std::vector<Index> t;
  for (int copy = 0; copy < 2; ++copy) {
    for (Index v = 0; v < 4; ++v) p.insert(p.end(), {a.x()[v] + 5 * copy, a.y()[v], a.z()[v]});
    for (Index i : a.triangles()) t.push_back(i + 4 * copy);
  }
  REQUIRE_THROWS_AS(fair_morse_function(with_corners(Mesh(p, t))), InvalidInput);
  // A sphere and a torus: Euler characteristic 2, but two components.
  REQUIRE_THROWS_AS(fair_morse_function(with_corners(sphere_and_torus())), TopologyError);
  REQUIRE_THROWS_WITH(fair_morse_function(with_corners(sphere_and_torus())), Catch::Contains("2 components"));
}

TEST_CASE("a dead end beyond double precision is refused, never accepted wrong", "[morse]") {
  // In a tube the harmonic function flattens like exp(-x / r): 10 and 20 radii still verify; at 240
  // radii (5.6k vertices: iterative attempts first) the far end's values are equal to the last bit,
  // and even the direct solve fails.
  for (const auto& [r, length] : {std::pair{0.1, 1.0}, std::pair{0.05, 1.0}, std::pair{0.05, 12.0}}) {
    INFO("tube of " << length / r << " radii");
    const Mesh mesh = with_corners(lollipop(r, length));
    REQUIRE(genus_of(mesh) == 0);
    if (length / r < 25) {
      require_fair(mesh, fair_morse_function(mesh));
      continue;
    }
    REQUIRE(mesh.num_vertices() > 5000);
    // The refusal comes after the iterative attempts and the direct solve.
    MorseSolveStats stats;
    try {
      fair_morse_function(mesh);
      FAIL("a dead end of " << length / r << " radii was accepted");
    } catch (const MorseSolveError& e) {
      REQUIRE_THAT(e.what(), Catch::Contains("are expected") && Catch::Contains("double precision"));
      stats = e.stats();
    }
    REQUIRE(stats.direct);
    REQUIRE(stats.attempts > 2);
    REQUIRE(stats.iterations > 0);
  }
}

TEST_CASE("fair Morse functions of the public mesh suite", "[morse][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().extension() != ".md") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() >= 20);
  bool cow = false, knight = false;
  for (const auto& file : files) {
    INFO(file.filename().string());
    Mesh mesh = io::read_mesh(file).mesh;
    const TopologyReport report = validate_mesh(mesh);
    if (!closed_surface_defect(report).empty()) continue;
    mesh.build_corner_table();
    require_fair(mesh, fair_morse_function(mesh));
    cow |= file.filename() == "cow.off";
    knight |= file.filename() == "knight-502v.off";
    if (file.filename() == "cow.off" || file.filename() == "fertility.off") {
      const Orientation side = Orientation::from_up_view({1, 0, 0}, {0, 0, -1});
      require_fair(mesh, fair_morse_function(mesh, side), side);
    }
  }
  CHECK(cow);
  CHECK(knight);
}
