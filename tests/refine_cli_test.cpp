// `genusmap refine` and `morph --subdiv` as a user runs them: static meshes refined with each scheme
// keep their topology and multiply their faces as documented; a morph GLB refined stays a morph
// that plays (genusmap's player, Assimp, the Khronos validator, three.js), shows at every keyframe
// the same surface with 4^N times the triangles, watertight where its parts meet, with the inputs'
// genus at both ends; the bytes do not depend on the thread count; bad input is refused.
#include <catch2/catch.hpp>

#include <map>
#include <numeric>

#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include "geometry.h"
#include "gltf_player.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "spatial_index.h"
#include "test_helpers.h"
#include "weld.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// Sampled Hausdorff distance between two meshes, both ways, relative to b's diagonal.
double distance(const Mesh& a, const Mesh& b) {
  const TriangleTree3 to_a(a), to_b(b);
  return std::max(max_distance(surface_samples(a), to_b), max_distance(surface_samples(b), to_a)) /
         bounding_box_diagonal(b);
}

/// What the GLB shows at `time`, with coincident vertices merged: parts meet at bit-identical
/// points. At the last keyframe (`at_end`) the two rims of a cut tunnel of DST meet too, but only up
/// to float rounding (the file stores a rim's start and its morph delta, not its end): there the
/// vertices on the boundary of the surface (the rims) closer than 1e-6 of the diagonal are merged
/// as well. Only rim vertices: a short edge inside the surface (refinement quarters the metamesh's
/// shortest edges at every level) is not a rim to close.
Mesh welded_surface(const std::filesystem::path& glb, double time, bool at_end) {
  io::PlayedSurface played = io::play_gltf_animation(glb, time);
  weld_exact_duplicates(played.positions, played.triangles, /*keep_pinches=*/false);
  if (!at_end) return Mesh(played.positions, played.triangles);
  std::vector<double>& p = played.positions;
  const std::size_t n = p.size() / 3;
  const double eps = 1e-6 * bounding_box_diagonal(Mesh(played.positions, played.triangles));
  std::map<std::pair<Index, Index>, int> edge_faces;
  for (std::size_t f = 0; f + 2 < played.triangles.size(); f += 3)
    for (int k = 0; k < 3; ++k) {
      const Index a = played.triangles[f + k], b = played.triangles[f + (k + 1) % 3];
      ++edge_faces[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<char> rim(n, 0);
  for (const auto& [edge, faces] : edge_faces)
    if (faces == 1) rim[edge.first] = rim[edge.second] = 1;
  // Each rim vertex goes with its nearest rim vertex within eps that is not its neighbour on the
  // rim, when that choice is mutual: a rim's own short edges (and the near vertices beside them)
  // stay, its twin on the other rim (float rounding away) is found.
  std::vector<Index> order;
  for (Index v = 0; v < Index(n); ++v)
    if (rim[v]) order.push_back(v);
  std::sort(order.begin(), order.end(), [&](Index a, Index b) { return p[3 * a] < p[3 * b]; });
  auto gap = [&](Index a, Index b) {
    return std::hypot(p[3 * a] - p[3 * b], p[3 * a + 1] - p[3 * b + 1], p[3 * a + 2] - p[3 * b + 2]);
  };
  std::vector<Index> nearest(n, kInvalid);
  std::size_t first = 0;  // the first rim vertex within eps along x of order[i]
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Index a = order[i];
    while (p[3 * a] - p[3 * order[first]] > eps) ++first;
    double best = eps;
    for (std::size_t j = first; j < order.size() && p[3 * order[j]] - p[3 * a] <= eps; ++j)
      if (const Index b = order[j];
          j != i && !edge_faces.count({std::min(a, b), std::max(a, b)}) && gap(a, b) <= best)
        best = gap(a, b), nearest[a] = b;
  }
  std::vector<Index> parent(n);
  std::iota(parent.begin(), parent.end(), Index(0));
  for (const Index a : order)
    if (const Index b = nearest[a]; b != kInvalid && nearest[b] == a) parent[std::max(a, b)] = std::min(a, b);
  for (Index& v : played.triangles) {
    const Index r = parent[v];
    for (int k = 0; k < 3; ++k) p[3 * v + k] = p[3 * r + k];
  }
  weld_exact_duplicates(played.positions, played.triangles, /*keep_pinches=*/false);
  return Mesh(played.positions, played.triangles);
}

std::string words(std::initializer_list<std::string> list) {
  // Appended piece by piece: `"literal" + std::string` trips a false -Wrestrict in GCC 12.
  std::string out;
  for (const std::string& w : list) {
    out += w;
    out += ' ';
  }
  return out;
}

bool has_clients() {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  return std::filesystem::exists(clients / "node_modules" / "gltf-validator") &&
         std::filesystem::exists(clients / "node_modules" / "three");
}

/// A genus-2 -> genus-1 morph of 6 keyframes over 2 s, written by genusmap morph.
struct MorphFixture {
  std::filesystem::path folder, src, dst, glb;
  static constexpr int frames = 6;
  explicit MorphFixture(const std::string& name) : folder(scratch_folder(name)) {
    src = folder / "g2.obj", dst = folder / "g1.obj", glb = folder / "morph.glb";
    REQUIRE(run_tool(words({"generate --genus 2 --faces 2500 -o", src.string()})).exit_code == 0);
    REQUIRE(run_tool(words({"generate --genus 1 --faces 2000 -o", dst.string()})).exit_code == 0);
    REQUIRE(wrote_outputs(run_tool(
        words({"morph", src.string(), dst.string(), "-o", glb.string(), "--frames 6 --duration 2"}))));
  }
  /// Keyframe k's time as the file stores it (float), where its part starts exactly.
  static double time(int k) { return double(float(2.0 * k / (frames - 1))); }
};

}  // namespace

TEST_CASE("refine multiplies a static mesh's faces as documented and keeps its topology", "[refine_cli]") {
  const auto folder = scratch_folder("refine-static");
  const auto in = folder / "g3.obj";
  REQUIRE(run_tool(words({"generate --genus 3 --faces 1500 -o", in.string()})).exit_code == 0);
  const Mesh input = io::read_mesh(in).mesh;
  struct Case {
    const char* scheme;
    int level;
    Index faces;
  };
  const Index f = input.num_faces();
  double longest_edge = 0;
  for (Index c = 0; c < input.num_corners(); ++c)
    longest_edge = std::max(
        longest_edge, (input.position(input.vertex(c)) - input.position(input.vertex(Mesh::next(c)))).norm());
  for (const Case c : {Case{"loop", 1, 4 * f}, Case{"loop", 2, 16 * f}, Case{"catmark", 1, 6 * f},
                       Case{"catmark", 2, 24 * f}, Case{"bilinear", 2, 24 * f}}) {
    INFO(c.scheme << " level " << c.level);
    const auto out = folder / (std::string(c.scheme) + std::to_string(c.level) + ".ply");
    const ToolRun run = run_tool(words({"refine", in.string(), "-o", out.string(), "--level",
                                        std::to_string(c.level), "--scheme", c.scheme, "--json -"}));
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const auto report = nlohmann::json::parse(run.out);
    CHECK(report["input"]["faces"] == f);
    CHECK(report["output"]["faces"] == c.faces);
    CHECK(report["refined_faces_per_second"].get<double>() > 0);
    const Mesh refined = io::read_mesh(out).mesh;
    CHECK(refined.num_faces() == c.faces);
    const TopologyReport r = validate_mesh(refined);
    CHECK(r.closed());
    CHECK(r.manifold());
    CHECK(r.inconsistent_edges == 0);
    REQUIRE(r.genus);
    CHECK(*r.genus == 3);
    // A refined point is a convex combination of input points at most two edges away: the surface
    // moves by less than the longest input edge.
    CHECK(distance(refined, input) < longest_edge / bounding_box_diagonal(input));
    if (std::string(c.scheme) == "bilinear") CHECK(distance(refined, input) < 1e-6);  // on the input faces
  }
  // GLB output of a static mesh validates.
  const auto glb = folder / "refined.glb";
  REQUIRE(run_tool(words({"refine", in.string(), "-o", glb.string()})).exit_code == 0);
  if (has_clients()) CHECK(run_client("validate_gltf.js", glb.string()).exit_code == 0);
}

TEST_CASE("refine of a morph GLB plays the same morph with 4^N the triangles, watertight between parts",
          "[refine_cli]") {
  const MorphFixture m("refine-morph");
  const Mesh source = io::read_mesh(m.src).mesh, target = io::read_mesh(m.dst).mesh;
  for (int level : {1, 2}) {
    INFO("level " << level);
    const auto refined = m.folder / ("level" + std::to_string(level) + ".glb");
    const ToolRun run = run_tool(words(
        {"refine", m.glb.string(), "-o", refined.string(), "--level", std::to_string(level), "--json -"}));
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const auto report = nlohmann::json::parse(run.out);
    CHECK(report["input"]["animated"] == true);
    CHECK(report["input"]["keyframes"] == MorphFixture::frames);
    const Index growth = Index(1) << (2 * level);
    CHECK(report["output"]["faces"] == report["input"]["faces"].get<Index>() * growth);

    for (int k = 0; k < MorphFixture::frames; ++k) {
      INFO("keyframe " << k);
      const bool end = k == 0 || k + 1 == MorphFixture::frames;
      const bool last = k + 1 == MorphFixture::frames;
      const Mesh before = welded_surface(m.glb, MorphFixture::time(k), last);
      const Mesh after = welded_surface(refined, MorphFixture::time(k), last);
      CHECK(after.num_faces() == before.num_faces() * growth);
      const TopologyReport b = validate_mesh(before), a = validate_mesh(after);
      // Parts meet without cracks: every boundary edge of the refined surface lies on one of the
      // unrefined surface's, split into 2^N.
      CHECK(a.boundary_edges == b.boundary_edges * (Index(1) << level));
      CHECK(a.nonmanifold_edges == 0);
      CHECK(a.components == b.components);
      CHECK(a.euler_characteristic == b.euler_characteristic);
      if (level == 1) CHECK(distance(after, before) < 0.01);  // sampled distances are slow on 16x the faces
      if (end) {
        CHECK(a.closed());
        REQUIRE(a.genus);
        CHECK(*a.genus == (k == 0 ? 2 : 1));
        CHECK(distance(after, k == 0 ? source : target) < 0.01);
      }
    }
    // Assimp reads it as the morph it was: as many meshes, each with its morph target, animated.
    Assimp::Importer original, smooth;
    const aiScene* a = original.ReadFile(m.glb.string(), 0);
    const aiScene* b = smooth.ReadFile(refined.string(), 0);
    INFO(smooth.GetErrorString());
    REQUIRE(a != nullptr);
    REQUIRE(b != nullptr);
    CHECK(b->mNumMeshes == a->mNumMeshes);
    for (unsigned i = 0; i < b->mNumMeshes; ++i) {
      CHECK(b->mMeshes[i]->mNumAnimMeshes == 1);
      CHECK(b->mMeshes[i]->mNumFaces == a->mMeshes[i]->mNumFaces * growth);
    }
    REQUIRE(b->mNumAnimations == 1);
    CHECK(b->mAnimations[0]->mNumMorphMeshChannels == b->mNumMeshes);
    if (has_clients()) {
      const ToolRun validator = run_client("validate_gltf.js", refined.string());
      INFO(validator.out);
      CHECK(validator.exit_code == 0);
      CHECK_THAT(validator.out, Catch::Contains(": 0 errors, 0 warnings"));
    }
  }
  // The same bytes on one thread as on all of them.
  const auto one = m.folder / "one.glb", all = m.folder / "all.glb";
  REQUIRE(
      run_tool(words({"--threads 1 refine", m.glb.string(), "-o", one.string(), "--level 2"})).exit_code ==
      0);
  REQUIRE(run_tool(words({"refine", m.glb.string(), "-o", all.string(), "--level 2"})).exit_code == 0);
  CHECK(read_text(one) == read_text(all));
}

TEST_CASE("morph --subdiv writes the refined morph directly", "[refine_cli]") {
  const MorphFixture m("refine-subdiv");
  const auto smooth = m.folder / "smooth.glb";
  const ToolRun run = run_tool(words({"morph", m.src.string(), m.dst.string(), "-o", smooth.string(),
                                      "--frames 6 --duration 2 --subdiv 1 --json -"}));
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const auto report = nlohmann::json::parse(run.out);
  CHECK(report["animation"]["subdivision"]["level"] == 1);
  CHECK(report["animation"]["subdivision"]["scheme"] == "loop");
  CHECK(report["seconds"]["subdivision"].get<double>() > 0);
  CHECK(report["checks"]["start_ok"] == true);
  CHECK(report["checks"]["end_ok"] == (run.exit_code == 0));
  for (int k = 0; k < MorphFixture::frames; ++k) {
    INFO("keyframe " << k);
    const bool end = k == 0 || k + 1 == MorphFixture::frames;
    const Mesh plain = welded_surface(m.glb, MorphFixture::time(k), end);
    const Mesh refined = welded_surface(smooth, MorphFixture::time(k), end);
    CHECK(refined.num_faces() == 4 * plain.num_faces());
    CHECK(validate_mesh(refined).boundary_edges == 2 * validate_mesh(plain).boundary_edges);
    CHECK(distance(refined, plain) < 0.01);
  }
  if (has_clients()) CHECK(run_client("validate_gltf.js", smooth.string()).exit_code == 0);
  // A batch job takes the same key.
  const auto manifest = m.folder / "farm.json";
  write_text(manifest, R"({"jobs":[{"src":"g2.obj","dst":"g1.obj","out":"batch.glb","frames":6,"subdiv":1},
                          {"src":"g2.obj","dst":"g1.obj","out":"bad.glb","subdiv":99}]})");
  const ToolRun batch = run_tool(words({"batch", manifest.string()}));
  CHECK(batch.exit_code == 1);  // the second job fails
  // The first is written; ok unless its checks fail, as the command's did.
  CHECK_THAT(batch.out,
             Catch::Contains(run.exit_code == 0 ? "\"status\":\"ok\"" : "\"error\":\"check failed: "));
  CHECK_THAT(batch.out, Catch::Contains("subdiv: a level from 0 to"));
  CHECK(read_text(m.folder / "batch.glb") == read_text(smooth));
  CHECK(!std::filesystem::exists(m.folder / "bad.glb"));
}

TEST_CASE("three.js plays a refined morph like the unrefined one", "[refine_cli][threejs]") {
  if (!has_clients())
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const MorphFixture m("refine-threejs");
  const auto refined = m.folder / "refined.glb";
  REQUIRE(run_tool(words({"refine", m.glb.string(), "-o", refined.string(), "--level 1"})).exit_code == 0);
  const TopologyReport a = validate_mesh(io::read_mesh(m.src).mesh),
                       b = validate_mesh(io::read_mesh(m.dst).mesh);
  std::string box;
  for (int k = 0; k < 3; ++k) box += std::to_string(std::min(a.bbox_min[k], b.bbox_min[k])) + ",";
  for (int k = 0; k < 3; ++k)
    box += std::to_string(std::max(a.bbox_max[k], b.bbox_max[k])) + (k < 2 ? "," : "");
  const ToolRun render =
      run_client("render_gltf.js", words({"--out", (m.folder / "shots").string(), "--box", box,
                                          m.glb.string() + ":0,1,end", refined.string() + ":0,1,end"}));
  INFO(render.out << render.err);
  REQUIRE(render.exit_code == 0);
  const auto shots = nlohmann::json::parse(render.out);
  REQUIRE(shots.size() == 6);
  for (int i = 0; i < 3; ++i) {
    INFO("time " << shots[i]["appliedTime"]);
    CHECK(shots[i]["nonWhitePixels"].get<int>() > 1000);
    CHECK(shots[i + 3]["visibleMeshes"].get<int>() == shots[i]["visibleMeshes"].get<int>());
    const ToolRun compare =
        run_client("compare_png.js", words({"--tolerance 16", shots[i]["png"].get<std::string>(),
                                            shots[i + 3]["png"].get<std::string>()}));
    REQUIRE(compare.exit_code == 0);
    const auto diff = nlohmann::json::parse(compare.out);
    INFO(diff.dump());
    // Smoothing changes shading a little and the outline hardly at all.
    CHECK(diff["silhouetteFraction"].get<double>() <= 0.01);
    CHECK(diff["fraction"].get<double>() <= 0.05);
  }
}

TEST_CASE("refine refuses bad input and options with one line and writes nothing", "[refine_cli]") {
  const auto folder = scratch_folder("refine-bad");
  const auto out = folder / "out.glb";
  auto refused = [&](const std::string& in, const std::string& options, int code, const std::string& says) {
    INFO(in << " " << options);
    const ToolRun run = run_tool(words({"refine", in, "-o", out.string(), options}));
    CHECK(run.exit_code == code);
    CHECK_THAT(run.err, Catch::Contains(says));
    if (code == 3)
      CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);  // usage errors add CLI11's hint
    CHECK(!std::filesystem::exists(out));
  };
  const auto good = folder / "good.obj";
  REQUIRE(run_tool(words({"generate --genus 1 --faces 600 -o", good.string()})).exit_code == 0);
  refused((folder / "missing.obj").string(), "", 3, "missing.obj");
  write_text(folder / "fan.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 0 -1 0\nf 1 2 3\nf 1 2 4\nf 1 2 5\n");
  refused((folder / "fan.obj").string(), "", 3, "more than two faces");
  write_text(folder / "nan.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
  refused((folder / "nan.obj").string(), "", 3, "nan.obj");
  refused(good.string(), "--level 0", 2, "level");
  refused(good.string(), "--scheme sqrt3", 2, "unknown subdivision scheme");
  // The metamesh GLB of `genusmap map` has a morph target but no animation: not a morph animation.
  const auto map_glb = folder / "map.glb";
  REQUIRE(run_tool(words({"map", good.string(), good.string(), "-o", map_glb.string()})).exit_code == 0);
  refused(map_glb.string(), "", 3, "not a genusmap morph animation");
  // A morph is written as glTF only.
  const MorphFixture m("refine-bad-morph");
  const ToolRun run = run_tool(words({"refine", m.glb.string(), "-o", (folder / "morph.obj").string()}));
  CHECK(run.exit_code == 2);
  CHECK(!std::filesystem::exists(folder / "morph.obj"));
}
