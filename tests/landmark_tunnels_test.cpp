// Landmark tunnels (engine/param/landmarks.h `add_landmark_tunnels`, landmark_tunnels.cpp, the
// `tunnels` key of a landmark file): a tunnel loop of each mesh that the map takes loop onto loop
// and the morph keeps open at every keyframe. Each copy of the cut loop bounds a base patch of its
// own with two corners; the two copies' sides are twins (same points, same parameters); both
// layouts stay identical and every patch a disk embedded without a flipped triangle.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "cross_parameterization.h"
#include "geometry.h"
#include "landmark_file.h"
#include "landmark_helpers.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morph.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// Distance from p to the nearest edge of a landmark tunnel's sides on `m` (the cut loop).
double distance_to_tunnel_loops(const ParameterizedMesh& m, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (Index s = 0; s < m.partition.sides.size(); ++s) {
    if (m.partition.twin_of_side(s) == kInvalid) continue;
    const auto& v = m.partition.sides[s].vertices;
    for (std::size_t i = 0; i + 1 < v.size(); ++i) {
      const Eigen::Vector3d a = m.mesh().position(v[i]), d = m.mesh().position(v[i + 1]) - a;
      const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-300), 0.0, 1.0);
      best = std::min(best, (a + t * d - p).norm());
    }
  }
  return best;
}

/// Checks the partitions, the embeddings, the twin sides and the map of the tunnels and vertices.
void require_tunnel_map(const CrossParameterization& map, std::size_t tunnels,
                        const std::vector<LandmarkPair>& pairs,
                        const std::vector<LandmarkPair>& on_silhouette = {}, std::size_t loop_corners = 2) {
  const std::size_t waypoints = on_silhouette.size();
  REQUIRE(map.tunnels.size() == tunnels);
  REQUIRE(layout_mismatch(map.source.partition, map.target.partition).empty());
  for (const ParameterizedMesh* m : {&map.source, &map.target}) {
    INFO((m == &map.source ? "source" : "target"));
    const BasePartition& p = m->partition;
    CHECK(base_partition_defect(m->mesh(), p).empty());
    // Per tunnel with m corners: 2 m corners, 2 m loop sides and 4 joining sides, 2 disks and 2
    // patches from the joins. A silhouette landmark adds a corner and a side (it cuts a path). Each
    // merge of two patches takes a side and a patch.
    CHECK(p.corner_vertex.size() == 4 + waypoints + 2 * loop_corners * tunnels + pairs.size());
    CHECK(p.sides.size() ==
          4 + waypoints + (2 * loop_corners + 4) * tunnels + 2 * pairs.size() - map.merged_sides);
    REQUIRE(p.patches.size() == 2 + 4 * tunnels + pairs.size() - map.merged_sides);
    require_merged_layout(*m, 4 + waypoints);
    CHECK(std::size_t(std::count(p.tunnel_patch.begin(), p.tunnel_patch.end(), 1)) == 2 * tunnels);
    for (Index q = 0; q < p.patches.size(); ++q) {
      if (!p.is_tunnel_patch(q)) continue;
      CHECK(p.patches[q].corners.size() == loop_corners);
      for (Index f : p.patches[q].faces) CHECK(m->reduction.scaffold_face[f]);
    }
    for (const PatchEmbedding& e : m->embedding.patches) {
      CHECK(e.flipped == 0);
      CHECK(e.min_area > 0);
    }
    // Twin sides: the same points with the same parameters, so the map agrees on both copies.
    std::size_t twins = 0;
    for (Index s = 0; s < p.sides.size(); ++s)
      if (const Index t = p.twin_of_side(s); t != kInvalid) {
        ++twins;
        CHECK(p.twin_of_side(t) == s);
        CHECK(p.sides[s].param == p.sides[t].param);
        REQUIRE(p.sides[s].vertices.size() == p.sides[t].vertices.size());
        for (std::size_t i = 0; i < p.sides[s].vertices.size(); ++i)
          CHECK(m->mesh().position(p.sides[s].vertices[i]) == m->mesh().position(p.sides[t].vertices[i]));
      }
    CHECK(twins == 2 * loop_corners * tunnels);
  }
  // Tunnel onto tunnel: every vertex of a source landmark loop lands on the target's landmark loops.
  const double diagonal = bounding_box_diagonal(map.target.mesh());
  double worst = 0;
  for (Index s = 0; s < map.source.partition.sides.size(); ++s)
    if (map.source.partition.twin_of_side(s) != kInvalid)
      for (Index v : map.source.partition.sides[s].vertices)
        worst =
            std::max(worst, distance_to_tunnel_loops(
                                map.target, surface_position(map.target.mesh(), map.source_to_target[v])));
  CHECK(worst <= 1e-9 * diagonal);
  // The tunnels' corners (their landmark vertices) map exactly onto each other.
  for (Index c = 4 + Index(waypoints); c < 4 + waypoints + 2 * loop_corners * tunnels; ++c) {
    INFO("corner " << c);
    const Eigen::Vector3d image =
        surface_position(map.target.mesh(), map.source_to_target[map.source.partition.corner_vertex[c]]);
    CHECK((image - map.target.mesh().position(map.target.partition.corner_vertex[c])).norm() <=
          1e-12 * diagonal);
  }
  // Silhouette landmarks: corners 4 + i on both meshes, on the front's boundary, exact.
  for (std::size_t i = 0; i < waypoints; ++i) {
    INFO("silhouette landmark " << i);
    CHECK(map.source.partition.corner_vertex[4 + i] == on_silhouette[i].source);
    CHECK(map.target.partition.corner_vertex[4 + i] == on_silhouette[i].target);
    const auto around = faces_at(map.source.mesh(), on_silhouette[i].source);
    CHECK(std::count_if(around.begin(), around.end(),
                        [&](Index f) { return map.source.silhouette.front_face[f] != 0; }) > 0);
    CHECK(std::count_if(around.begin(), around.end(),
                        [&](Index f) { return map.source.silhouette.front_face[f] == 0; }) > 0);
    const Eigen::Vector3d image =
        surface_position(map.target.mesh(), map.source_to_target[on_silhouette[i].source]);
    CHECK((image - map.target.mesh().position(on_silhouette[i].target)).norm() <= 1e-12 * diagonal);
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    INFO("landmark " << k);
    const Eigen::Vector3d image = surface_position(map.target.mesh(), map.source_to_target[pairs[k].source]);
    CHECK((image - map.target.mesh().position(pairs[k].target)).norm() <= 1e-12 * diagonal);
  }
}

/// Every keyframe, welded: genus at least `open` (the landmark tunnels), no non-manifold edge;
/// the ends closed with each input's genus.
void require_open_tunnels(const CrossParameterization& map, int open, int frames) {
  MorphOptions options;
  options.frames = frames;
  const Morph morph = build_morph(map, options);
  CHECK(morph.sign_mismatches == 0);
  for (std::size_t k = 0; k < morph.times.size(); ++k) {
    INFO("keyframe " << k << " s = " << morph.times[k]);
    const FrameSurface frame = frame_surface(morph, map.metamesh, k);
    const TopologyReport r = validate_mesh(Mesh(frame.positions, frame.triangles));
    CAPTURE(r.boundary_edges, r.boundary_loops, r.components);
    CHECK(r.nonmanifold_edges == 0);
    REQUIRE(r.genus.has_value());
    CHECK(*r.genus >= open);
    if (k == 0 || k + 1 == morph.times.size()) {
      CHECK(r.boundary_edges == 0);
      CHECK(r.components == 1);
      CHECK(*r.genus == (k == 0 ? map.source_genus : map.target_genus));
    }
  }
}

}  // namespace

TEST_CASE("a generated genus-3 -> genus-1 pair keeps its landmark tunnel open (the demo's set-up)",
          "[landmarks][tunnels]") {
  Mesh source = make_genus_surface(3, 6000), target = make_genus_surface(1, 4000);
  source.build_corner_table();
  target.build_corner_table();
  CrossParameterizationOptions options;
  options.tunnels = {{{0, std::nullopt, std::nullopt}, {0, std::nullopt, std::nullopt}}};
  const CrossParameterization map = cross_parameterize(source, target, options);
  require_tunnel_map(map, 1, {});
  require_open_tunnels(map, 1, 12);
}

TEST_CASE("kitten -> torus with its tunnel as a landmark: genus 1 at every keyframe",
          "[landmarks][tunnels][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  CrossParameterizationOptions options;
  options.tunnels = {{{0, std::nullopt, std::nullopt}, {0, std::nullopt, std::nullopt}}};
  const CrossParameterization map =
      cross_parameterize(load("kitten-750v.obj"), load("torus-1600v.obj"), options);
  require_tunnel_map(map, 1, {});
  require_open_tunnels(map, 1, 9);

  // The tunnel's two landmark vertices chosen by points (a quarter and three quarters round each
  // loop, moved a little off it): the corners are the loop vertices nearest to them.
  const CrossParameterization& plain = plain_map("kitten-750v.obj", "torus-1600v.obj");
  std::array<std::array<Index, 2>, 2> chosen;
  for (int side = 0; side < 2; ++side) {
    const ParameterizedMesh& m = side == 0 ? plain.source : plain.target;
    const std::vector<Index>& loop = m.reduction.patches[0].boundary;
    std::vector<Eigen::Vector3d> points(2);
    for (int i = 0; i < 2; ++i) {
      chosen[side][i] = loop[(1 + 2 * i) * loop.size() / 4];
      points[i] =
          m.mesh().position(chosen[side][i]) + Eigen::Vector3d(1e-4, 0, 0) * bounding_box_diagonal(m.mesh());
    }
    (side == 0 ? options.tunnels[0].source : options.tunnels[0].target).corners = points;
  }
  const CrossParameterization picked =
      cross_parameterize(load("kitten-750v.obj"), load("torus-1600v.obj"), options);
  for (int side = 0; side < 2; ++side) {
    const ParameterizedMesh& m = side == 0 ? picked.source : picked.target;
    const ParameterizedMesh& p = side == 0 ? plain.source : plain.target;
    for (int i = 0; i < 2; ++i)
      CHECK(m.mesh().position(m.partition.corner_vertex[4 + i]) == p.mesh().position(chosen[side][i]));
  }
  require_tunnel_map(picked, 1, {});
  // Three corners a third of the way round each loop: corner i onto corner i, so the two lists must
  // run the same way round the tunnel; of the two orders on the target exactly one is accepted.
  {
    auto thirds = [&](const ParameterizedMesh& m, bool reversed) {
      const std::vector<Index>& loop = m.reduction.patches[0].boundary;
      std::vector<Eigen::Vector3d> points;
      for (int i = 0; i < 3; ++i)
        points.push_back(m.mesh().position(loop[(reversed ? (3 - i) % 3 : i) * loop.size() / 3]));
      return points;
    };
    CrossParameterizationOptions three;
    three.tunnels = {
        {{0, std::nullopt, thirds(plain.source, false)}, {0, std::nullopt, thirds(plain.target, false)}}};
    int accepted = 0;
    for (const bool reversed : {false, true}) {
      three.tunnels[0].target.corners = thirds(plain.target, reversed);
      try {
        const CrossParameterization map3 =
            cross_parameterize(load("kitten-750v.obj"), load("torus-1600v.obj"), three);
        ++accepted;
        require_tunnel_map(map3, 1, {}, {}, 3);
        require_open_tunnels(map3, 1, 4);
      } catch (const LandmarkError& e) {
        CHECK_THAT(e.what(), Catch::Contains(
                                 "landmark tunnel 0: its corners run round the tunnel in a different order"));
      }
    }
    CHECK(accepted == 1);
  }
  options.tunnels[0].source.corners = std::vector<Eigen::Vector3d>{
      plain.source.mesh().position(chosen[0][0]), plain.source.mesh().position(chosen[0][0])};
  CHECK_THROWS_WITH(
      cross_parameterize(load("kitten-750v.obj"), load("torus-1600v.obj"), options),
      Catch::Contains("landmark tunnel 0: two source corners snap to the same vertex of the loop"));
}

TEST_CASE("fertility -> 3holes with three landmark tunnels keeps genus >= 3 throughout",
          "[landmarks][tunnels][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  // Source tunnels named by a point near their loop (a loop vertex moved off it), target by index.
  const CrossParameterization& plain = plain_map("fertility.off", "3holes.off");
  CrossParameterizationOptions options;
  const double diagonal = bounding_box_diagonal(plain.source.mesh());
  for (Index k = 0; k < 3; ++k) {
    const Index on_loop = plain.source.reduction.patches[2 * k].boundary.front();
    const Eigen::Vector3d near =
        plain.source.mesh().position(on_loop) + Eigen::Vector3d(0.01, 0, 0) * diagonal;
    options.tunnels.push_back({{kInvalid, near, std::nullopt}, {k, std::nullopt, std::nullopt}});
  }
  const CrossParameterization map = cross_parameterize(load("fertility.off"), load("3holes.off"), options);
  for (Index k = 0; k < 3; ++k) CHECK(map.tunnels[k].source == k);
  require_tunnel_map(map, 3, {});
  require_open_tunnels(map, 3, 9);
}

TEST_CASE("skull -> fertility: two landmark tunnels, their loop corners, five silhouette landmarks",
          "[landmarks][tunnels][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  // The seed's botijo -> amphora set-up: two tunnels with two landmark vertices on each (the loop's
  // corners) and five landmarks on the silhouette (the outline's diagonal extremes); three more
  // vertex landmarks inside the regions.
  const CrossParameterization& plain = plain_map("skull-5k.obj", "fertility.off");
  const std::vector<Eigen::Vector2d> outline = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}, {-0.3, 1}};
  const auto ss = screen_extremes(plain.source, outline), st = screen_extremes(plain.target, outline);
  std::vector<LandmarkPair> on_silhouette;
  for (std::size_t i = 0; i < ss.size(); ++i) on_silhouette.push_back({ss[i], st[i]});
  std::vector<LandmarkPair> pairs;
  const std::vector<Eigen::Vector3d> front = {{0, 0.5, 0.2}, {0.4, 0, 0.2}}, back = {{0, -0.5, -0.2}};
  for (const auto& [patch, directions] : {std::pair{Index(0), front}, std::pair{Index(1), back}}) {
    const auto s = extreme_vertices(plain.source, directions, patch);
    const auto t = extreme_vertices(plain.target, directions, patch);
    for (std::size_t k = 0; k < s.size(); ++k) pairs.push_back({s[k], t[k]});
  }
  CrossParameterizationOptions options;
  options.landmarks = pairs;
  options.silhouette_landmarks = on_silhouette;
  options.tunnels = {{{0, std::nullopt, std::nullopt}, {0, std::nullopt, std::nullopt}},
                     {{1, std::nullopt, std::nullopt}, {1, std::nullopt, std::nullopt}}};
  const CrossParameterization map = cross_parameterize(load("skull-5k.obj"), load("fertility.off"), options);
  require_tunnel_map(map, 2, pairs, on_silhouette);
  require_open_tunnels(map, 2, 6);

  // A silhouette landmark whose vertices lie between different corners on the two meshes.
  options.silhouette_landmarks = {{ss[0], st[2]}};
  options.landmarks.clear();
  CHECK_THROWS_WITH(
      cross_parameterize(load("skull-5k.obj"), load("fertility.off"), options),
      Catch::Contains("silhouette landmark 0: between x_min and y_max on the source but between x_max "
                      "and y_min on the target"));
}

TEST_CASE("landmark tunnels from a file: map report, same bytes on any thread count and in batch",
          "[landmarks][tunnels][cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("landmark-tunnels-cli");
  const std::string fertility = (shared_meshes() / "fertility.off").string(),
                    holes = (shared_meshes() / "3holes.off").string();
  const auto file = folder / "tunnels.json";
  // Two tunnels and two silhouette landmarks (the outline's upper corners on screen).
  const CrossParameterization& plain = plain_map("fertility.off", "3holes.off");
  // Loop k of `genusmap loops --json` is loop k of the map (same search, same orientation).
  const ToolRun loops = run_tool("loops " + fertility + " --json");
  REQUIRE(loops.exit_code == 0);
  const auto listed = nlohmann::json::parse(loops.out)["loops"];
  REQUIRE(listed.size() == plain.source_loops.size());
  for (std::size_t k = 0; k < listed.size(); ++k)
    CHECK(listed[k]["vertices"] == plain.source_loops[k].vertices.size());
  const auto ss = screen_extremes(plain.source, {{-1, 1}, {1, 1}}),
             st = screen_extremes(plain.target, {{-1, 1}, {1, 1}});
  write_text(file,
             R"({"tunnels": [{"src": 0, "dst": 1}, {"src": 2, "dst": 0}], "silhouette": true, "vertices": [)"
             R"({"src": )" +
                 std::to_string(ss[0]) + R"(, "dst": )" + std::to_string(st[0]) +
                 R"(, "on_silhouette": true},)"
                 R"({"src": )" +
                 std::to_string(ss[1]) + R"(, "dst": )" + std::to_string(st[1]) +
                 R"(, "on_silhouette": true}]})");
  const ToolRun map =
      run_tool("map " + fertility + " " + holes + kAlignNone + " --landmarks " + file.string() + " --json");
  INFO(map.err);
  REQUIRE(wrote_outputs(map));
  const auto report = nlohmann::json::parse(map.out);
  CHECK(report["flipped"] == 0);
  REQUIRE(report["tunnels"].size() == 2);
  CHECK(report["tunnels"][0]["src"] == 0);
  CHECK(report["tunnels"][0]["dst"] == 1);
  CHECK(report["tunnels"][1]["src"] == 2);
  CHECK(report["tunnels"][1]["dst"] == 0);
  REQUIRE(report["landmarks"].size() == 2);
  for (const auto& landmark : report["landmarks"]) {
    CHECK(landmark["on_silhouette"] == true);
    CHECK(landmark["forward_error"].get<double>() <= 1e-12);
  }
  CHECK(report["landmarks"][1]["src"] == ss[1]);

  const std::string first =
      require_same_landmark_morph(folder, fertility, holes, 5, file, [](const std::string& out) {
        const auto checks = nlohmann::json::parse(out)["checks"];
        CHECK(checks["start_genus"] == 4);
        CHECK(checks["end_genus"] == 3);
        CHECK(checks["nonmanifold_edges"] == 0);
      });
  require_batch_bytes(folder, fertility, holes, 5, "tunnels.json", first);
}

TEST_CASE("bad landmark tunnels are refused in one line, no output", "[landmarks][tunnels][cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("landmark-tunnels-bad");
  const std::string kitten = (shared_meshes() / "kitten-750v.obj").string(),
                    torus = (shared_meshes() / "torus-1600v.obj").string(),
                    sphere = (shared_meshes() / "sphere-382v.obj").string();
  struct Bad {
    const char* name;
    std::string source, text, keyword;
  };
  const std::vector<Bad> bad = {
      {"two-for-one.json", kitten, R"({"tunnels": [{"src": 0, "dst": 0}, {"src": 1, "dst": 1}]})",
       "2 landmark tunnels but the source has 1 tunnel loop (genus 1)"},
      {"genus-0.json", sphere, R"({"tunnels": [{"src": 0, "dst": 0}]})", "the source has 0 tunnel loops"},
      {"far.json", kitten, R"({"tunnels": [{"src": [1000, 1000, 1000], "dst": 0}]})",
       "landmark tunnel 0: the source point is"},
      {"negative.json", kitten, R"({"tunnels": [{"src": -1, "dst": 0}]})",
       "tunnels[0].src: loop index -1 is out of range"},
      {"not-array.json", kitten, R"({"tunnels": {"src": 0, "dst": 0}})", "'tunnels' must be an array"},
      {"no-dst.json", kitten, R"({"tunnels": [{"src": 0}]})", "tunnels[0]: expected"},
      {"wrong-value.json", kitten, R"({"tunnels": [{"src": "handle", "dst": 0}]})",
       "expected a loop index or a point"},
      {"one-corner.json", kitten, R"({"tunnels": [{"src": 0, "dst": 0, "src_corners": [[0, 0, 0]]}]})",
       "tunnels[0].src_corners: expected two or more finite points"},
      {"tunnel-key.json", kitten, R"({"tunnels": [{"src": 0, "dst": 0, "corners": []}]})",
       "unknown key 'corners'"},
      // Seen along (1, 1, 1) both copies of the kitten's cut loop lie behind its silhouette; the
      // torus seen from the front has one in each region: no consistent layout.
      {"regions.json", kitten + " --src-view 1,1,1", R"({"tunnels": [{"src": 0, "dst": 0}]})",
       "landmark tunnel 0: the two sides of the cut loop lie both in the back region on the source but one "
       "in "
       "each region on the target"},
  };
  for (const Bad& b : bad) require_landmarks_refused(folder, b.name, b.text, b.source, torus, b.keyword);
  // The same loop twice (the resolution itself, on meshes of genus 2 and more).
  CrossParameterizationOptions options;
  options.tunnels = {{{0, std::nullopt, std::nullopt}, {0, std::nullopt, std::nullopt}},
                     {{1, std::nullopt, std::nullopt}, {0, std::nullopt, std::nullopt}}};
  CHECK_THROWS_WITH(cross_parameterize(load("fertility.off"), load("3holes.off"), options),
                    Catch::Contains("landmark tunnels 0 and 1: the same target loop 0 twice"));
  options.tunnels = {{{0, std::nullopt, std::nullopt}, {7, std::nullopt, std::nullopt}}};
  CHECK_THROWS_WITH(
      cross_parameterize(load("fertility.off"), load("3holes.off"), options),
      Catch::Contains("landmark tunnel 0: target loop 7 is out of range (the target has 3 tunnel loops"));
}
