// Landmark vertices (engine/param/landmarks.h, landmark_vertices.cpp, io/landmark_file.h,
// `--landmarks` on map, morph and batch): each pair becomes a base corner of both partitions, every
// patch stays a disk with the same layout on both meshes, the embeddings stay bijective, and each
// landmark maps exactly onto its partner in both directions. Bad landmark files and configurations
// are refused in one line.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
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
#include "metamesh_quality.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// `front` landmark pairs in the front region and `back` in the back region of both shared meshes,
/// spread over each region. The landmark-free map that tells the regions is made once per pair.
std::vector<LandmarkPair> pairs_of(const std::string& from, const std::string& to, int front, int back) {
  const CrossParameterization& plain = plain_map(from, to);
  const std::vector<Eigen::Vector3d> spread = {{0.5, 0.5, 0},   {-0.5, 0.5, 0}, {0.5, -0.5, 0},
                                               {-0.5, -0.5, 0}, {0, 0, 0.1},    {0.8, 0, 0}};
  std::vector<LandmarkPair> out;
  for (const auto& [patch, count] : {std::pair{Index(0), front}, std::pair{Index(1), back}}) {
    const std::vector<Eigen::Vector3d> directions(spread.begin(), spread.begin() + count);
    const auto s = extreme_vertices(plain.source, directions, patch);
    const auto t = extreme_vertices(plain.target, directions, patch);
    for (std::size_t k = 0; k < s.size(); ++k) out.push_back({s[k], t[k]});
  }
  return out;
}

std::string landmark_json(const std::vector<LandmarkPair>& pairs) {
  nlohmann::json j;
  j["vertices"] = nlohmann::json::array();
  for (const LandmarkPair& p : pairs) j["vertices"].push_back({{"src", p.source}, {"dst", p.target}});
  return j.dump();
}

void require_landmark_map(const Mesh& source, const Mesh& target, const std::vector<LandmarkPair>& pairs) {
  CrossParameterizationOptions options;
  options.landmarks = pairs;
  const CrossParameterization map = cross_parameterize(source, target, options);
  const std::size_t n = pairs.size();
  REQUIRE(layout_mismatch(map.source.partition, map.target.partition).empty());
  for (const ParameterizedMesh* m : {&map.source, &map.target}) {
    INFO((m == &map.source ? "source" : "target"));
    CHECK(base_partition_defect(m->mesh(), m->partition).empty());
    // Each landmark adds a corner, two sides and one patch; each merge takes a side and a patch.
    REQUIRE(m->partition.corner_vertex.size() == 4 + n);
    CHECK(m->partition.sides.size() == 4 + 2 * n - map.merged_sides);
    REQUIRE(m->embedding.patches.size() == 2 + n - map.merged_sides);
    require_merged_layout(*m, 4);
    for (std::size_t k = 0; k < n; ++k)
      CHECK(m->partition.corner_vertex[4 + k] == (m == &map.source ? pairs[k].source : pairs[k].target));
    for (const PatchEmbedding& e : m->embedding.patches) {
      CHECK(e.flipped == 0);
      CHECK(e.min_area > 0);
    }
  }
  // Exactly onto the partner, both ways: a base corner goes to the same corner of the domain.
  const double tolerance = 1e-12 * bounding_box_diagonal(target);
  for (std::size_t k = 0; k < n; ++k) {
    INFO("landmark " << k);
    const Eigen::Vector3d image = surface_position(map.target.mesh(), map.source_to_target[pairs[k].source]);
    CHECK((image - target.position(pairs[k].target)).norm() <= tolerance);
    const Eigen::Vector3d back = surface_position(map.source.mesh(), map.target_to_source[pairs[k].target]);
    CHECK((back - source.position(pairs[k].source)).norm() <= 1e-12 * bounding_box_diagonal(source));
  }
  // The metamesh at t = 1 follows the target (spot -> cow stops refining short of the default
  // tolerance with or without landmarks: 1.3% of the diagonal).
  const MetameshQuality quality = measure_metamesh(map.metamesh, map.source, map.target);
  CHECK(quality.metamesh_to_target <= 0.02 * bounding_box_diagonal(target));
}

}  // namespace

TEST_CASE("landmark vertex pairs on spot -> cow map exactly onto their partners", "[landmarks][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const Mesh spot = load("spot.obj"), cow = load("cow.off");
  SECTION("six in front") { require_landmark_map(spot, cow, pairs_of("spot.obj", "cow.off", 6, 0)); }
  SECTION("ten, front and back") { require_landmark_map(spot, cow, pairs_of("spot.obj", "cow.off", 5, 5)); }
}

TEST_CASE("merging patches: fewer patches, the same exact landmarks, no flips", "[landmarks][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const Mesh spot = load("spot.obj"), cow = load("cow.off");
  CrossParameterizationOptions options;
  options.landmarks = pairs_of("spot.obj", "cow.off", 5, 5);
  const std::size_t n = options.landmarks.size();
  options.merge_patches = false;
  const CrossParameterization unmerged = cross_parameterize(spot, cow, options);
  options.merge_patches = true;
  const CrossParameterization merged = cross_parameterize(spot, cow, options);
  CHECK(unmerged.merged_sides == 0);
  REQUIRE(unmerged.source.partition.patches.size() == 2 + n);
  // Without merging, sides that could go are left; with it, none (one removal can rule out
  // another, never allow a new one), and each one removed took a patch.
  const std::size_t removable = removable_sides(unmerged.source.partition, 4);
  CHECK(merged.merged_sides > 0);
  CHECK(merged.merged_sides <= removable);
  CHECK(merged.source.partition.patches.size() == 2 + n - merged.merged_sides);
  REQUIRE(layout_mismatch(merged.source.partition, merged.target.partition).empty());
  for (const ParameterizedMesh* m : {&merged.source, &merged.target}) {
    INFO((m == &merged.source ? "source" : "target"));
    CHECK(base_partition_defect(m->mesh(), m->partition).empty());
    require_merged_layout(*m, 4);
    REQUIRE(m->partition.corner_vertex.size() == 4 + n);  // every landmark is still a corner
    for (const PatchEmbedding& e : m->embedding.patches) {
      CHECK(e.flipped == 0);
      CHECK(e.min_area > 0);
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    INFO("landmark " << k);
    const LandmarkPair& pair = options.landmarks[k];
    const Eigen::Vector3d image =
        surface_position(merged.target.mesh(), merged.source_to_target[pair.source]);
    CHECK((image - cow.position(pair.target)).norm() <= 1e-12 * bounding_box_diagonal(cow));
  }
}

TEST_CASE("silhouette corners as landmarks: kept when their labels agree, refused otherwise",
          "[landmarks][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const Mesh cube = load("cube-26v.obj"), sphere = load("sphere-382v.obj");
  const CrossParameterization& plain = plain_map("cube-26v.obj", "sphere-382v.obj");
  const auto& sc = plain.source.partition.corner_vertex;
  const auto& tc = plain.target.partition.corner_vertex;
  CrossParameterizationOptions options;
  // Corner y_max of both, and one pair inside the front region.
  options.landmarks = {{sc[1], tc[1]}, pairs_of("cube-26v.obj", "sphere-382v.obj", 1, 0)[0]};
  const CrossParameterization map = cross_parameterize(cube, sphere, options);
  CHECK(map.source.partition.corner_vertex.size() == 5);
  CHECK(map.source.partition.corner_vertex[1] == sc[1]);
  CHECK(map.source.partition.corner_vertex[4] == options.landmarks[1].source);
  CHECK(map.target.partition.corner_vertex[4] == options.landmarks[1].target);
  for (const LandmarkPair& pair : options.landmarks)
    CHECK((surface_position(map.target.mesh(), map.source_to_target[pair.source]) -
           sphere.position(pair.target))
              .norm() <= 1e-12 * bounding_box_diagonal(sphere));
  for (const ParameterizedMesh* m : {&map.source, &map.target})
    for (const PatchEmbedding& e : m->embedding.patches) CHECK(e.flipped == 0);

  options.landmarks = {{sc[0], tc[1]}};
  CHECK_THROWS_WITH(cross_parameterize(cube, sphere, options),
                    Catch::Contains("landmark 0: the source vertex " + std::to_string(sc[0]) +
                                    " is silhouette corner x_min but the target vertex " +
                                    std::to_string(tc[1]) + " is silhouette corner y_max"));
  options.landmarks = {{sc[2], pairs_of("cube-26v.obj", "sphere-382v.obj", 1, 0)[0].target}};
  CHECK_THROWS_WITH(cross_parameterize(cube, sphere, options), Catch::Contains("is not a silhouette corner"));
}

TEST_CASE("landmark vertices on pairs with tunnels stay off the cut loops", "[landmarks][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  // Genus 1 -> 1 and 4 -> 3: the landmark paths enter no scaffold, so every loop stays whole in
  // one patch.
  for (const auto& [from, to] :
       {std::pair{"kitten-750v.obj", "torus-1600v.obj"}, std::pair{"fertility.off", "3holes.off"}}) {
    INFO(from << " -> " << to);
    const Mesh source = load(from), target = load(to);
    require_landmark_map(source, target, pairs_of(from, to, 3, 2));
  }
}

TEST_CASE("a landmark file names vertices by index or by a point snapped to the nearest vertex",
          "[landmarks]") {
  const auto folder = scratch_folder("landmark-file");
  const std::vector<double> p = {1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1};
  const Mesh tet(p, std::vector<Index>{0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
  const auto path = folder / "landmarks.json";
  write_text(path, R"({"vertices": [{"src": 2, "dst": [0.9, -1.1, -0.8]}, {"src": [-1, -1, 1], "dst": 0}],
                       "tunnels": [], "silhouette": true})");
  const io::LandmarkFile file = io::read_landmark_file(path);
  const std::vector<LandmarkPair> pairs = io::resolve_landmarks(file, tet, tet);
  REQUIRE(pairs.size() == 2);
  CHECK(pairs[0].source == 2);
  CHECK(pairs[0].target == 3);
  CHECK(pairs[1].source == 1);
  CHECK(pairs[1].target == 0);
  write_text(path, R"({"vertices": [{"src": 4, "dst": 0}]})");
  CHECK_THROWS_WITH(io::resolve_landmarks(io::read_landmark_file(path), tet, tet),
                    Catch::StartsWith(path.string() + ": vertices[0].src: vertex 4 is out of range"));
}

TEST_CASE("map and morph take --landmarks, and the report gives each landmark's error",
          "[landmarks][cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("landmarks-cli");
  const std::string spot = (shared_meshes() / "spot.obj").string(),
                    cow = (shared_meshes() / "cow.off").string();
  const auto pairs = pairs_of("spot.obj", "cow.off", 4, 3);
  const auto landmarks = folder / "spot-cow.json";
  write_text(landmarks, landmark_json(pairs));

  const ToolRun map =
      run_tool("map " + spot + " " + cow + kAlignNone + " --landmarks " + landmarks.string() + " --json");
  INFO(map.err);
  REQUIRE(wrote_outputs(map));
  const auto report = nlohmann::json::parse(map.out);
  CHECK(report["flipped"] == 0);
  REQUIRE(report["landmarks"].size() == pairs.size());
  CHECK(report["landmark_max_error"].get<double>() <= 1e-12);
  CHECK(report["embeddings"].size() == 2 * (2 + pairs.size() - report["merged_sides"].get<std::size_t>()));

  // The morph's bytes do not depend on the number of threads, landmarks or not (a genus-1 pair).
  const std::string kitten = (shared_meshes() / "kitten-750v.obj").string(),
                    torus = (shared_meshes() / "torus-1600v.obj").string();
  write_text(folder / "kitten-torus.json",
             landmark_json(pairs_of("kitten-750v.obj", "torus-1600v.obj", 3, 2)));
  const std::string first = require_same_landmark_morph(
      folder, kitten, torus, 4, folder / "kitten-torus.json", [](const std::string&) {});

  // A morph of different genus with landmarks: its ends are closed with each input's genus.
  {
    const std::string fertility = (shared_meshes() / "fertility.off").string(),
                      holes = (shared_meshes() / "3holes.off").string();
    const auto lm = folder / "fertility-3holes.json";
    write_text(lm, landmark_json(pairs_of("fertility.off", "3holes.off", 3, 2)));
    const ToolRun morph =
        run_tool("morph " + fertility + " " + holes + kAlignNone + " --frames 5 --landmarks " + lm.string() +
                 " -o " + (folder / "fertility.glb").string() + " --json -");
    INFO(morph.err);
    REQUIRE(wrote_outputs(morph));
    const auto checks = nlohmann::json::parse(morph.out)["checks"];
    CHECK(checks["start_genus"] == 4);
    CHECK(checks["end_genus"] == 3);
    CHECK(checks["start_ok"] == true);
    CHECK(checks["end_ok"] == (morph.exit_code == 0));
    CHECK(checks["nonmanifold_edges"] == 0);
  }

  // A batch job's `landmarks` key, relative to the manifest, gives the same bytes.
  require_batch_bytes(folder, kitten, torus, 4, "kitten-torus.json", first);
}

TEST_CASE("bad landmark files and configurations are refused in one line, no output",
          "[landmarks][cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("landmarks-bad");
  const std::string spot = (shared_meshes() / "spot.obj").string(),
                    cow = (shared_meshes() / "cow.off").string();
  const auto front = pairs_of("spot.obj", "cow.off", 2, 0);
  const auto back = pairs_of("spot.obj", "cow.off", 0, 1);
  struct Bad {
    const char* name;
    std::string text;
    std::string keyword;
  };
  const std::vector<Bad> bad = {
      {"out-of-range.json", R"({"vertices": [{"src": 999999, "dst": 0}]})", "vertex 999999 is out of range"},
      {"negative.json", R"({"vertices": [{"src": -1, "dst": 0}]})", "out of range"},
      {"twice.json", landmark_json({front[0], {front[0].source, front[1].target}}), "the same source vertex"},
      {"regions.json", landmark_json({{front[0].source, back[0].target}}),
       "in the front region on the source but the back"},
      {"tunnels.json", R"({"tunnels": [{"src": 0, "dst": 0}]})", "the source has 0 tunnel loops"},
      {"no-silhouette.json", R"({"silhouette": false})", "'silhouette'"},
      {"unknown-key.json", R"({"vertex": []})", "unknown key 'vertex'"},
      {"not-json.json", "{vertices: [", "not valid JSON"},
      {"wrong-entry.json", R"({"vertices": [{"src": "head", "dst": 0}]})",
       "expected a vertex index or a point"},
      {"vertex-key.json", R"({"vertices": [{"src": 1, "dst": 2, "silhouette": true}]})",
       "unknown key 'silhouette'"},
      {"on-silhouette.json", R"({"vertices": [{"src": 1, "dst": 2, "on_silhouette": 1}]})",
       "expected true or false"},
      {"silhouette-range.json", R"({"vertices": [{"src": 99999, "dst": 2, "on_silhouette": true}]})",
       "out of range"},
  };
  for (const Bad& b : bad) require_landmarks_refused(folder, b.name, b.text, spot, cow, b.keyword);
  const ToolRun missing =
      run_tool("map " + spot + " " + cow + " --landmarks " + (folder / "absent.json").string());
  CHECK(missing.exit_code == 3);
  CHECK_THAT(missing.err, Catch::Contains("absent.json: cannot read the landmark file"));
}

TEST_CASE("landmarks that cannot be connected consistently are refused, naming the pair",
          "[landmarks][cli]") {
  // A sphere onto itself with the target's landmarks turned half round the view axis: for every
  // landmark and every two corners of its patch, the paths leave another landmark in different
  // halves on the two meshes, so the greedy insertion finds no choice it can keep.
  const auto folder = scratch_folder("landmarks-inconsistent");
  const std::string sphere = (folder / "sphere.obj").string();
  io::write_mesh(make_sphere(3), sphere);
  const std::vector<std::array<double, 3>> points = {
      {-0.526, -0.851, 0}, {0.809, -0.5, -0.309}, {-0.213, -0.571, 0.793}, {0.132, -0.358, -0.924}};
  nlohmann::json file;
  for (const auto& p : points)
    file["vertices"].push_back({{"src", {p[0], p[1], p[2]}}, {"dst", {-p[0], -p[1], p[2]}}});
  require_landmarks_refused(folder, "inconsistent.json", file.dump(), sphere, sphere,
                            "landmark 0 could not be connected consistently");
  // Less its last landmark, the configuration is mapped, each pair exactly.
  file["vertices"].erase(3);
  write_text(folder / "three.json", file.dump());
  const ToolRun map = run_tool("map " + sphere + " " + sphere + " --landmarks " +
                               (folder / "three.json").string() + " --json");
  INFO(map.err);
  REQUIRE(wrote_outputs(map));
  const auto report = nlohmann::json::parse(map.out);
  CHECK(report["flipped"] == 0);
  REQUIRE(report["landmarks"].size() == 3);
  CHECK(report["landmark_max_error"].get<double>() <= 1e-12);
}
