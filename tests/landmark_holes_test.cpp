// Landmark holes (engine/param/landmarks.h: `resolve_landmark_holes`, `pair_holes_by_position`,
// the holes of `add_landmark_tunnels`; the `holes` key of a landmark file): a hole of each open
// mesh that the map takes rim onto rim and the morph keeps open at every keyframe. Its disk (the
// hole disk of close_holes) becomes a base patch of its own on both meshes, the same patch of the
// shared layout, so the rims are the same sides; without a landmark file, rims that are close in
// the two unit boxes are paired when that is unambiguous, and the report says which.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "closed_surface.h"
#include "cross_parameterization.h"
#include "genus_reduction.h"
#include "geometry.h"
#include "gltf_player.h"
#include "landmark_file.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morph.h"
#include "procedural.h"
#include "test_helpers.h"
#include "weld.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh open_surface(int genus, Index faces, int holes) {
  return prepare_closed_surface(cut_holes(make_genus_surface(genus, faces), holes), true);
}

/// The scaffold patch of hole disk `hole` on a prepared mesh.
const ScaffoldPatch& hole_disk(const ParameterizedMesh& m, Index hole) {
  for (const ScaffoldPatch& p : m.reduction.patches)
    if (p.hole == hole) return p;
  FAIL("no hole disk " << hole);
  return m.reduction.patches.front();
}

/// Distance from p to the rim (the sides round the disk) of hole `hole` on `m`.
double distance_to_rim(const ParameterizedMesh& m, Index hole, const Eigen::Vector3d& p) {
  const Index patch = m.partition.face_patch[hole_disk(m, hole).first_face];
  double best = std::numeric_limits<double>::infinity();
  for (Index s : m.partition.patches[patch].sides) {
    const auto& v = m.partition.sides[s].vertices;
    for (std::size_t i = 0; i + 1 < v.size(); ++i) {
      const Eigen::Vector3d a = m.mesh().position(v[i]), d = m.mesh().position(v[i + 1]) - a;
      const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-300), 0.0, 1.0);
      best = std::min(best, (a + t * d - p).norm());
    }
  }
  return best;
}

/// Each pair of holes: one tunnel patch of the shared layout on both meshes, every point of the
/// source's rim mapped onto the target's rim, and both ways round (the target's rim onto the
/// source's); no patch embedding with a flipped face.
void require_rims_mapped(const CrossParameterization& map) {
  REQUIRE(layout_mismatch(map.source.partition, map.target.partition).empty());
  for (const auto* m : {&map.source, &map.target})
    for (const auto& patch : m->embedding.patches) CHECK(patch.flipped == 0);
  const double ds = bounding_box_diagonal(map.source.mesh()), dt = bounding_box_diagonal(map.target.mesh());
  for (const HolePair& pair : map.holes) {
    INFO("source hole " << pair.source << " onto target hole " << pair.target);
    const Index ps = map.source.partition.face_patch[hole_disk(map.source, pair.source).first_face];
    const Index pt = map.target.partition.face_patch[hole_disk(map.target, pair.target).first_face];
    CHECK(ps == pt);
    CHECK(map.source.partition.is_tunnel_patch(ps));
    double forward = 0, backward = 0;
    for (Index s : map.source.partition.patches[ps].sides) {
      for (Index v : map.source.partition.sides[s].vertices)
        forward =
            std::max(forward, distance_to_rim(map.target, pair.target,
                                              surface_position(map.target.mesh(), map.source_to_target[v])));
      for (Index v : map.target.partition.sides[s].vertices)
        backward =
            std::max(backward, distance_to_rim(map.source, pair.source,
                                               surface_position(map.source.mesh(), map.target_to_source[v])));
    }
    CHECK(forward <= 1e-9 * dt);
    CHECK(backward <= 1e-9 * ds);
  }
}

/// Every keyframe, welded: `holes` boundary loops, the genus `genus`, no non-manifold edge.
void require_open_throughout(const CrossParameterization& map, Index holes, int genus) {
  MorphOptions options;
  options.frames = 7;
  const Morph morph = build_morph(map, options);
  for (std::size_t k = 0; k < morph.times.size(); ++k) {
    INFO("keyframe " << k);
    FrameSurface frame = frame_surface(morph, map.metamesh, k);
    weld_exact_duplicates(frame.positions, frame.triangles);
    const TopologyReport r = validate_mesh(Mesh(frame.positions, frame.triangles));
    CHECK(r.nonmanifold_edges == 0);
    CHECK(r.boundary_loops == holes);
    CHECK(r.genus == genus);
  }
}

}  // namespace

TEST_CASE("holes whose rims are close in the unit boxes are paired by position and stay open",
          "[landmark_holes]") {
  // The same shape at two resolutions: holes at the same places, numbered independently. The
  // tunnel is a landmark tunnel, so that nothing opens or closes: every keyframe has both holes.
  const Mesh coarse = open_surface(1, 4000, 2), fine = open_surface(1, 9000, 2);
  CrossParameterizationOptions options;
  options.tunnels.push_back({});
  options.tunnels[0].source.loop = options.tunnels[0].target.loop = 0;
  const CrossParameterization map = cross_parameterize(coarse, fine, options);
  CHECK(map.tunnels.size() == 1);
  REQUIRE(map.holes.size() == 2);
  CHECK(map.unpaired_holes.empty());
  for (const HolePair& pair : map.holes) {
    CHECK(pair.automatic);
    CHECK(pair.distance < 0.02);
    CHECK(pair.distance ==
          rim_distance(map.source.reduction, pair.source, map.target.reduction, pair.target));
  }
  CHECK(map.holes[0].target != map.holes[1].target);
  require_rims_mapped(map);
  require_open_throughout(map, 2, 1);
}

TEST_CASE("a landmark file's holes map the named rims onto each other, their corners exactly",
          "[landmark_holes]") {
  const Mesh source = open_surface(0, 4000, 2), target = open_surface(0, 6000, 2);
  // Hole 0 of the source by index, its partner by a point near its rim; corners chosen on both
  // rims, the target's nearest the source's, so both run the same way round.
  const CrossParameterization probe = cross_parameterize(source, target);
  REQUIRE(probe.holes.size() == 2);
  const HolePair& auto_pair = probe.holes[0].source == 0 ? probe.holes[0] : probe.holes[1];
  const std::vector<Index>& rim = hole_disk(probe.source, 0).boundary;
  const std::vector<Index>& target_rim = hole_disk(probe.target, auto_pair.target).boundary;
  auto nearest_on_target_rim = [&](const Eigen::Vector3d& p) {
    Index best = target_rim.front();
    for (Index v : target_rim)
      if ((target.position(v) - p).norm() < (target.position(best) - p).norm()) best = v;
    return target.position(best);
  };
  const std::vector<Eigen::Vector3d> src_corners{source.position(rim[0]),
                                                 source.position(rim[rim.size() / 3]),
                                                 source.position(rim[2 * rim.size() / 3])};
  std::vector<Eigen::Vector3d> dst_corners;
  for (const Eigen::Vector3d& p : src_corners) dst_corners.push_back(nearest_on_target_rim(p));

  CrossParameterizationOptions options;
  LandmarkHole hole;
  hole.source.loop = 0;
  hole.source.corners = src_corners;
  hole.target.point = target.position(target_rim[target_rim.size() / 2]);
  hole.target.corners = dst_corners;
  options.holes = std::vector<LandmarkHole>{hole};
  const CrossParameterization map = cross_parameterize(source, target, options);
  REQUIRE(map.holes.size() == 1);
  CHECK_FALSE(map.holes[0].automatic);
  CHECK(map.holes[0].source == 0);
  CHECK(map.holes[0].target == auto_pair.target);
  require_rims_mapped(map);
  // The three corners: base corners 4, 5, 6 on both meshes, mapped exactly.
  const double diagonal = bounding_box_diagonal(map.target.mesh());
  for (Index c = 4; c < 7; ++c) {
    INFO("corner " << c);
    CHECK(map.source.mesh().position(map.source.partition.corner_vertex[c]) == src_corners[c - 4]);
    CHECK(map.target.mesh().position(map.target.partition.corner_vertex[c]) == dst_corners[c - 4]);
    const Eigen::Vector3d image =
        surface_position(map.target.mesh(), map.source_to_target[map.source.partition.corner_vertex[c]]);
    CHECK((image - dst_corners[c - 4]).norm() <= 1e-12 * diagonal);
  }
  // The other holes are not paired: with a landmark file, the file alone decides.
  CHECK(map.unpaired_holes.empty());
}

TEST_CASE("without pairing, holes open and close; far or ambiguous rims are not paired", "[landmark_holes]") {
  const Mesh source = open_surface(0, 4000, 1);
  SECTION("\"holes\": [] turns the automatic pairing off") {
    CrossParameterizationOptions options;
    options.holes = std::vector<LandmarkHole>{};
    const CrossParameterization map = cross_parameterize(source, open_surface(0, 6000, 1), options);
    CHECK(map.holes.empty());
    CHECK(map.unpaired_holes.empty());
    for (const auto* m : {&map.source, &map.target})
      for (const ScaffoldPatch& p : m->reduction.patches) CHECK_FALSE(p.landmark);
  }
  SECTION("a rim on the far side of the other mesh is left unpaired, with the distance") {
    Mesh turned = open_surface(0, 6000, 1);  // its hole at +x, turned to -x
    std::vector<double> positions;
    for (Index v = 0; v < turned.num_vertices(); ++v)
      positions.insert(positions.end(), {-turned.x()[v], turned.y()[v], -turned.z()[v]});
    turned = prepare_closed_surface(
        Mesh(positions, std::vector<Index>(turned.triangles().begin(), turned.triangles().end())), true);
    const CrossParameterization map = cross_parameterize(source, turned);
    CHECK(map.holes.empty());
    REQUIRE(map.unpaired_holes.size() == 2);
    CHECK_THAT(map.unpaired_holes[0], Catch::Contains("source hole 0: nearest target hole 0 at") &&
                                          Catch::Contains("farther than 0.1"));
    CHECK_THAT(map.unpaired_holes[1], Catch::Contains("target hole 0: no source hole paired with it"));
  }
}

namespace {

/// Rims alone (what pair_holes_by_position reads): a box of corners at +-1 and per centre a rim of
/// 8 vertices, radius 0.1, in the plane x = centre.x.
GenusReduction rims_at(const std::vector<Eigen::Vector3d>& centres) {
  std::vector<double> positions;
  for (int i = 0; i < 8; ++i)
    positions.insert(positions.end(), {i & 1 ? 1.0 : -1.0, i & 2 ? 1.0 : -1.0, i & 4 ? 1.0 : -1.0});
  GenusReduction r;
  for (std::size_t k = 0; k < centres.size(); ++k) {
    ScaffoldPatch patch;
    patch.hole = Index(k);
    for (int j = 0; j < 8; ++j) {
      patch.boundary.push_back(Index(positions.size() / 3));
      const double a = 2 * 3.141592653589793 * j / 8;
      positions.insert(positions.end(), {centres[k].x(), centres[k].y() + 0.1 * std::cos(a),
                                         centres[k].z() + 0.1 * std::sin(a)});
    }
    r.patches.push_back(patch);
  }
  r.mesh = Mesh(positions, {});
  return r;
}

}  // namespace

TEST_CASE("pairing by position takes mutual nearest rims only when no other is about as near",
          "[landmark_holes]") {
  const GenusReduction one = rims_at({{1, 0, 0}});
  SECTION("the same place: paired, distance 0") {
    const HolePairing p = pair_holes_by_position(one, rims_at({{1, 0, 0}}));
    REQUIRE(p.pairs.size() == 1);
    CHECK(p.pairs[0].distance == 0);
    CHECK(p.unpaired.empty());
  }
  SECTION("two target rims either side of the source's, equally near: ambiguous") {
    const HolePairing p = pair_holes_by_position(one, rims_at({{1, 0, 0.1}, {1, 0, -0.1}}));
    CHECK(p.pairs.empty());
    REQUIRE(p.unpaired.size() == 3);
    CHECK_THAT(p.unpaired[0], Catch::Contains("another is about as near"));
  }
  SECTION("one near, one far: the near one") {
    const HolePairing p = pair_holes_by_position(one, rims_at({{-1, 0, 0}, {1, 0.02, 0}}));
    REQUIRE(p.pairs.size() == 1);
    CHECK(p.pairs[0].target == 1);
    CHECK_THAT(p.unpaired[0], Catch::Equals("target hole 0: no source hole paired with it"));
  }
  SECTION("a scaled and moved copy: the unit boxes align them") {
    GenusReduction moved = rims_at({{1, 0, 0}});
    std::vector<double> positions;
    for (Index v = 0; v < moved.mesh.num_vertices(); ++v) {
      const Eigen::Vector3d p = 3 * moved.mesh.position(v) + Eigen::Vector3d(5, -2, 7);
      positions.insert(positions.end(), {p.x(), p.y(), p.z()});
    }
    moved.mesh = Mesh(positions, {});
    const HolePairing p = pair_holes_by_position(one, moved);
    REQUIRE(p.pairs.size() == 1);
    CHECK(p.pairs[0].distance <= 1e-12);
  }
}

TEST_CASE("landmark holes that cannot be honoured are refused, naming the landmark", "[landmark_holes]") {
  const Mesh open = open_surface(0, 4000, 2),
             closed = prepare_closed_surface(make_genus_surface(0, 4000), true);
  auto refusal = [](const Mesh& a, const Mesh& b, LandmarkHole hole, std::size_t copies = 1) {
    CrossParameterizationOptions options;
    options.holes = std::vector<LandmarkHole>(copies, hole);
    try {
      cross_parameterize(a, b, options);
    } catch (const LandmarkError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  LandmarkHole out_of_range;
  out_of_range.source.loop = 0;
  out_of_range.target.loop = 5;
  CHECK_THAT(refusal(open, open, out_of_range),
             Catch::StartsWith("landmark hole 0: target hole 5 is out of range (the target has 2 holes"));
  LandmarkHole on_closed;
  on_closed.source.loop = 0;
  on_closed.target.point = Eigen::Vector3d(0, 0, 0);
  CHECK_THAT(refusal(open, closed, on_closed),
             Catch::Equals("landmark hole 0: the target has no hole (it is a closed surface)"));
  LandmarkHole twice;
  twice.source.loop = 1;
  twice.target.loop = 1;
  CHECK_THAT(refusal(open, open, twice, 2),
             Catch::Contains("landmark holes 0 and 1: the same source hole 1 twice"));
  LandmarkHole one_corner = twice;
  one_corner.source.corners = std::vector<Eigen::Vector3d>{open.position(0)};
  CHECK_THAT(refusal(open, open, one_corner),
             Catch::Contains("landmark hole 0: at least two source corners"));
}

TEST_CASE("a landmark file's holes: parsed, checked, and absent means automatic", "[landmark_holes][cli]") {
  const auto folder = scratch_folder("landmark-holes");
  auto parse = [&](const std::string& text) {
    write_text(folder / "l.json", text);
    try {
      const io::LandmarkFile file = io::read_landmark_file(folder / "l.json");
      return file.holes ? "holes " + std::to_string(file.holes->size()) : std::string("automatic");
    } catch (const IoError& e) {
      return std::string(e.what());
    }
  };
  CHECK(parse(R"({"vertices": []})") == "automatic");
  CHECK(parse(R"({"holes": []})") == "holes 0");
  CHECK(parse(R"({"holes": [{"src": 0, "dst": [0.1, 0.2, 0.3], "src_corners": [[0, 0, 0], [1, 0, 0]]}]})") ==
        "holes 1");
  CHECK_THAT(parse(R"({"holes": [{"src": "rim", "dst": 0}]})"),
             Catch::Contains("holes[0].src: expected a hole index or a point [x, y, z]"));
  CHECK_THAT(parse(R"({"holes": [{"src": 0, "dst": 1, "rim": 2}]})"),
             Catch::Contains("holes[0]: unknown key 'rim'"));
  CHECK_THAT(parse(R"({"holes": {"src": 0}})"), Catch::Contains("'holes' must be an array"));
}

TEST_CASE("morph pairs the holes of two open files, says so, and keeps them open in the GLB",
          "[landmark_holes][cli]") {
  const auto folder = scratch_folder("landmark-holes-cli");
  const auto src = folder / "a.obj", dst = folder / "b.obj", glb = folder / "morph.glb";
  // Genus 0: no seam in the played surface, so welding it by position counts the holes.
  REQUIRE(run_tool("generate --genus 0 --faces 4000 --holes 2 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 9000 --holes 2 -o " + dst.string()).exit_code == 0);
  const ToolRun run =
      run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() + " --frames 8 --json -");
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  REQUIRE(report["hole_pairs"].size() == 2);
  for (const auto& pair : report["hole_pairs"]) {
    CHECK(pair["automatic"] == true);
    CHECK(pair["distance"].get<double>() < 0.02);
  }
  CHECK(report["unpaired_holes"].empty());
  CHECK(report["checks"]["end_holes"] == 2);
  for (const double t : {0.0, 0.5, 1.0}) {
    INFO("t = " << t);
    io::PlayedSurface played =
        io::play_gltf_animation(glb, t * report["animation"]["duration"].get<double>());
    weld_exact_duplicates(played.positions, played.triangles);
    CHECK(validate_mesh(Mesh(played.positions, played.triangles)).boundary_loops == 2);
  }
  const ToolRun valid = validate_gltf({glb});
  INFO(valid.out << valid.err);
  CHECK(valid.exit_code == 0);
  // The text report names the pairs; a landmark file with "holes": [] leaves them to open and close.
  const ToolRun text = run_tool("morph " + src.string() + " " + dst.string() + " -o " +
                                (folder / "text.glb").string() + " --frames 4");
  CHECK_THAT(text.out, Catch::Contains("paired by position"));
  write_text(folder / "none.json", R"({"holes": []})");
  const ToolRun none =
      run_tool("morph " + src.string() + " " + dst.string() + " -o " + (folder / "none.glb").string() +
               " --frames 4 --json - --landmarks " + (folder / "none.json").string());
  REQUIRE(wrote_outputs(none));
  CHECK(nlohmann::json::parse(none.out)["hole_pairs"].empty());
}

TEST_CASE("the shared open hand onto itself: its hole paired by position, open at every keyframe",
          "[landmark_holes][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const Mesh hand =
      prepare_closed_surface(io::read_mesh(shared_meshes() / "bad/hand-open-boundary.obj").mesh, true);
  const CrossParameterization map = cross_parameterize(hand, hand);
  REQUIRE(map.holes.size() == 1);
  CHECK(map.holes[0].automatic);
  CHECK(map.holes[0].distance == 0);
  require_rims_mapped(map);
  require_open_throughout(map, 1, *validate_mesh(hand).genus);
}

TEST_CASE("100k-face open plates of different genus: three holes each, two paired, joined on both",
          "[landmark_holes]") {
  // Joining the second hole here once split the first hole's single-edge joining side (a crash in
  // rebuild_patch_boundaries); such a choice is now discarded and the next one taken.
  const Mesh source = open_surface(2, 100000, 3), target = open_surface(1, 100000, 3);
  const CrossParameterization map = cross_parameterize(source, target);
  CHECK(map.holes.size() == 2);
  CHECK(map.unpaired_holes.size() == 2);
  require_rims_mapped(map);
}
