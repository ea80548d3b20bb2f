// Open surfaces (meshes with holes): every boundary loop is closed by a hole disk before the
// pipeline, the map is built between the closed surfaces, and the morph never shows a mesh's hole
// disks while that mesh is on screen. At t = 0 the frame is SRC with its holes open (same genus,
// same number of boundary loops, within 1e-9 of its diagonal); at t = 1 it is DST with its holes;
// an unpaired hole closes or opens in between (its rim shrinks or grows over the keyframes).
#include <catch2/catch.hpp>

#include <string>

#include "closed_surface.h"
#include "genus_reduction.h"
#include "geometry.h"
#include "gltf_player.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "metamesh_quality.h"
#include "morph.h"
#include "procedural.h"
#include "spatial_index.h"
#include "test_helpers.h"
#include "weld.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

Mesh prepared(Mesh mesh) { return prepare_closed_surface(std::move(mesh), true); }

/// Total length of a frame's boundary edges.
double boundary_length(const FrameSurface& frame) {
  Mesh mesh(frame.positions, frame.triangles);
  mesh.build_corner_table();
  double length = 0;
  for (Index c = 0; c < mesh.num_corners(); ++c)
    if (mesh.opposite(c) == kInvalid)
      length +=
          (mesh.position(mesh.vertex(Mesh::next(c))) - mesh.position(mesh.vertex(Mesh::prev(c)))).norm();
  return length;
}

struct OpenMorph {
  CrossParameterization map;
  Morph morph;
  /// Total boundary length of each keyframe.
  std::vector<double> rims;
};

/// Maps and morphs an open or closed pair and checks what a user sees: both ends are the inputs
/// with their genus and holes, no keyframe has a non-manifold edge, the patch embeddings have no
/// flipped face.
OpenMorph require_open_morph(const Mesh& source, const Mesh& target, int frames = 7) {
  const TopologyReport rs = validate_mesh(source), rt = validate_mesh(target);
  OpenMorph out{cross_parameterize(source, target), {}, {}};
  const CrossParameterization& map = out.map;
  CHECK(map.source_holes == int(rs.boundary_loops));
  CHECK(map.target_holes == int(rt.boundary_loops));
  CHECK(map.source_genus == rs.genus.value_or(-1));
  CHECK(map.target_genus == rt.genus.value_or(-1));
  for (const auto* m : {&map.source, &map.target})
    for (const auto& patch : m->embedding.patches) CHECK(patch.flipped == 0);
  MorphOptions options;
  options.frames = frames;
  out.morph = build_morph(map, options);
  const MorphChecks checks = check_morph(out.morph, map.metamesh, source, target);
  CHECK(checks.nonmanifold_edges == 0);
  CHECK(checks.start.genus == map.source_genus);
  CHECK(checks.start.holes == map.source_holes);
  CHECK(checks.end.genus == map.target_genus);
  CHECK(checks.end.holes == map.target_holes);
  CHECK(checks.start_distance <= 1e-9);
  CHECK(checks.end_distance <= 0.01);
  CHECK(checks.start.folded_area == 0);
  for (std::size_t k = 0; k < out.morph.times.size(); ++k)
    out.rims.push_back(boundary_length(frame_surface(out.morph, map.metamesh, k)));
  return out;
}

}  // namespace

TEST_CASE("close_holes closes every boundary loop with a disk and keeps the input", "[open_surface]") {
  for (const int holes : {1, 2, 4}) {
    INFO(holes << " holes");
    Mesh open = cut_holes(make_genus_surface(1, 3000), holes);
    const TopologyReport r = validate_mesh(open);
    REQUIRE(r.boundary_loops == Index(holes));
    REQUIRE(r.manifold());
    REQUIRE(r.genus == 1);
    open.build_corner_table();
    const ClosedHoles closed = close_holes(open);
    REQUIRE(closed.holes.size() == std::size_t(holes));
    const TopologyReport c = validate_mesh(closed.mesh);
    CHECK(c.closed());
    CHECK(c.manifold());
    CHECK(c.components == 1);
    CHECK(c.genus == 1);
    CHECK(c.inconsistent_edges == 0);
    // The input first, unchanged; each disk's faces after it, counted in hole_face.
    for (Index v = 0; v < open.num_vertices(); ++v) REQUIRE(closed.mesh.position(v) == open.position(v));
    for (Index c3 = 0; c3 < open.num_corners(); ++c3) REQUIRE(closed.mesh.vertex(c3) == open.vertex(c3));
    Index disk_faces = 0;
    for (const HoleDisk& disk : closed.holes) {
      CHECK(disk.first_face == open.num_faces() + disk_faces);
      disk_faces += disk.face_count;
      CHECK(disk.centre >= open.num_vertices());
      CHECK(disk.length > 0);
      for (std::size_t j = 0; j < disk.boundary.size(); ++j)  // the input's faces hold rim j -> j + 1
        CHECK(open.find_half_edge(disk.boundary[j], disk.boundary[(j + 1) % disk.boundary.size()]) !=
              kInvalid);
    }
    CHECK(std::count(closed.hole_face.begin(), closed.hole_face.end(), 1) == disk_faces);
    // Numbered as `info` numbers the holes.
    for (std::size_t h = 0; h < closed.holes.size(); ++h) {
      CHECK(closed.holes[h].length == Approx(r.loops[h].length).epsilon(1e-12));
      CHECK(closed.holes[h].boundary.size() == r.loops[h].vertices);
      const Eigen::Vector3d point(r.loops[h].point[0], r.loops[h].point[1], r.loops[h].point[2]);
      CHECK(std::any_of(closed.holes[h].boundary.begin(), closed.holes[h].boundary.end(),
                        [&](Index v) { return open.position(v) == point; }));
    }
    CHECK(closed.mesh.num_faces() == open.num_faces() + disk_faces);
  }
  // A closed mesh has no hole.
  Mesh sphere = make_sphere(2);
  sphere.build_corner_table();
  CHECK(close_holes(sphere).holes.empty());
}

TEST_CASE("cut_holes makes round holes with simple rims and keeps the genus", "[open_surface]") {
  for (const int genus : {0, 2})
    for (const int holes : {1, 3, 4}) {
      INFO("genus " << genus << ", " << holes << " holes");
      const Mesh open = cut_holes(make_genus_surface(genus, 4000), holes);
      const TopologyReport r = validate_mesh(open);
      CHECK(r.boundary_loops == Index(holes));
      CHECK(r.nonmanifold_vertices == 0);
      CHECK(r.nonmanifold_edges == 0);
      CHECK(r.unreferenced_vertices == 0);
      CHECK(r.components == 1);
      CHECK(r.genus == genus);
    }
  CHECK_THROWS_AS(cut_holes(make_sphere(1), 7), InvalidInput);
}

TEST_CASE("the closed-surface gate lets open surfaces through only when asked, oriented", "[open_surface]") {
  Mesh open = cut_holes(make_genus_surface(0, 2000), 2);
  CHECK_THROWS_AS(prepare_closed_surface(open), SurfaceDefect);
  Mesh flipped = open;
  flipped.flip_face(0);
  flipped.flip_face(7);
  const Mesh ready = prepare_closed_surface(flipped, true);
  const TopologyReport r = validate_mesh(ready);
  CHECK(r.inconsistent_edges == 0);
  CHECK(r.boundary_loops == 2);
  CHECK(r.genus == 0);
  // What stays refused with holes allowed: several parts, non-manifold edges.
  Mesh two = make_sphere(1);
  std::vector<double> p;
  std::vector<Index> t;
  for (int copy = 0; copy < 2; ++copy) {
    const Index base = Index(p.size() / 3);
    for (Index v = 0; v < two.num_vertices(); ++v)
      p.insert(p.end(), {two.x()[v] + 3 * copy, two.y()[v], two.z()[v]});
    for (Index c = 0; c < two.num_corners(); ++c) t.push_back(base + two.vertex(c));
  }
  REQUIRE_THROWS_WITH(prepare_closed_surface(Mesh(p, t), true), Catch::Contains("2 components"));
}

TEST_CASE("open surfaces map and morph: ends exact with their holes, unpaired holes close and open",
          "[open_surface]") {
  const Mesh open2 = prepared(cut_holes(make_genus_surface(2, 5000), 2));
  const Mesh open0 = prepared(cut_holes(make_genus_surface(0, 4000), 3));
  const Mesh closed1 = prepared(make_genus_surface(1, 4000));
  const Mesh closed0 = prepared(make_genus_surface(0, 4000));
  auto input_rim = [](const Mesh& mesh) {
    FrameSurface s;
    for (Index v = 0; v < mesh.num_vertices(); ++v)
      s.positions.insert(s.positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
    s.triangles.assign(mesh.triangles().begin(), mesh.triangles().end());
    return boundary_length(s);
  };
  // Genus 0 on both sides: no tunnel opens or closes, so every rim in between is a hole's.
  SECTION("open genus 0 onto closed genus 0: SRC's holes close, their rims shrinking") {
    const OpenMorph m = require_open_morph(open0, closed0);
    CHECK(m.rims.front() == Approx(input_rim(open0)).epsilon(1e-9));
    CHECK(m.rims.back() == 0);
    CHECK(m.rims[1] > 0);  // closing over the morph, not in one step
    for (std::size_t k = 1; k < m.rims.size(); ++k) CHECK(m.rims[k] <= m.rims[k - 1] * 1.05);
  }
  SECTION("closed genus 0 onto open genus 0: DST's holes open, their rims growing") {
    const OpenMorph m = require_open_morph(closed0, open0);
    CHECK(m.rims.front() == 0);
    CHECK(m.rims.back() == Approx(input_rim(open0)).epsilon(0.02));
    CHECK(m.rims[m.rims.size() - 2] > 0);
    for (std::size_t k = 1; k < m.rims.size(); ++k) CHECK(m.rims[k] >= m.rims[k - 1] * 0.95);
  }
  SECTION("open genus 2 onto closed genus 1, and closed genus 1 onto open genus 2") {
    require_open_morph(open2, closed1);
    require_open_morph(closed1, open2);
  }
  SECTION("open onto open, different genus and holes") {
    const OpenMorph m = require_open_morph(open2, open0);
    CHECK(m.rims.front() == Approx(input_rim(open2)).epsilon(1e-9));
    CHECK(m.rims.back() == Approx(input_rim(open0)).epsilon(0.02));
  }
}

TEST_CASE("the shared open hand maps and morphs onto closed shared meshes and back",
          "[open_surface][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  auto load = [](const char* name) { return prepared(io::read_mesh(shared_meshes() / name).mesh); };
  const Mesh hand = load("bad/hand-open-boundary.obj"), spot = load("spot.obj"),
             torus = load("torus-2304v.obj");
  REQUIRE(validate_mesh(hand).boundary_loops == 1);
  for (const auto& [a, b] : {std::pair{&hand, &spot}, {&spot, &hand}, {&torus, &hand}, {&hand, &hand}}) {
    const OpenMorph m = require_open_morph(*a, *b);
    CHECK((m.rims.front() > 0) == (a == &hand));
    CHECK((m.rims.back() > 0) == (b == &hand));
    // Onto itself the map takes the hole disk onto itself, and psi keeps the hole open throughout.
    if (a == b)
      for (const double rim : m.rims) CHECK(rim == Approx(m.rims.front()).epsilon(0.05));
  }
}

TEST_CASE("morph and map take open files: reports name the holes, the GLB is valid and plays both ends",
          "[open_surface][cli]") {
  const auto folder = scratch_folder("open-cli");
  const auto src = folder / "open.obj", dst = folder / "plate.obj", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 4000 --holes 2 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 4000 -o " + dst.string()).exit_code == 0);
  const ToolRun run = run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                               " --frames 8 --json - --frames-dir " + (folder / "frames").string());
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  CHECK(report["source"]["holes"] == 2);
  CHECK(report["target"]["holes"] == 0);
  CHECK(report["checks"]["start_holes"] == 2);
  CHECK(report["checks"]["end_holes"] == 0);
  CHECK(report["checks"]["start_genus"] == 1);
  CHECK(report["checks"]["start_hausdorff"].get<double>() <= 1e-9);
  // The first keyframe as written and as the GLB plays it: SRC with its two holes open.
  const TopologyReport first = validate_mesh(io::read_mesh(folder / "frames" / "frame_0000.obj").mesh);
  CHECK(first.boundary_loops == 2);
  CHECK(first.genus == 1);
  io::PlayedSurface played = io::play_gltf_animation(glb, 0.0);
  weld_exact_duplicates(played.positions, played.triangles);
  const TopologyReport shown = validate_mesh(Mesh(played.positions, played.triangles));
  CHECK(shown.boundary_loops == 2);
  const ToolRun valid = validate_gltf({glb});
  INFO(valid.out << valid.err);
  CHECK(valid.exit_code == 0);
  // The same bytes on one thread.
  const auto one = folder / "one.glb";
  REQUIRE(wrote_outputs(run_tool("--threads 1 morph " + src.string() + " " + dst.string() + " -o " +
                                 one.string() + " --frames 8")));
  CHECK(read_text(one) == read_text(glb));

  const auto map_glb = folder / "map.glb";
  const ToolRun map =
      run_tool("map " + dst.string() + " " + src.string() + " -o " + map_glb.string() + " --json");
  INFO(map.err);
  REQUIRE(wrote_outputs(map));
  const nlohmann::json map_report = nlohmann::json::parse(map.out);
  CHECK(map_report["target"]["holes"] == 2);
  CHECK(map_report["checks"]["end_holes"] == 2);
  CHECK(validate_gltf({map_glb}).exit_code == 0);
}

TEST_CASE("what open surfaces do not lift: non-manifold input, several parts in map, the loops command",
          "[open_surface][cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("open-refusals");
  const std::string spot = (shared_meshes() / "spot.obj").string();
  const auto out = folder / "out.glb";
  // `morph` pairs the parts of two files; `map` takes one part per file.
  const ToolRun teapot = run_tool("map " + (shared_meshes() / "bad/teapot-open-multicomponent.obj").string() +
                                  " " + spot + " -o " + out.string());
  CHECK(teapot.exit_code == 3);
  CHECK_THAT(teapot.err,
             Catch::Contains("teapot-open-multicomponent.obj: has 4 parts: map takes files of one part"));
  const ToolRun beetle =
      run_tool("map " + spot + " " + (shared_meshes() / "bad/beetle-nonmanifold.obj").string() + " -o " +
               out.string());
  CHECK(beetle.exit_code == 3);
  CHECK_THAT(beetle.err, Catch::Contains("beetle-nonmanifold.obj: part 0 of 2 is not manifold"));
  CHECK(!std::filesystem::exists(out));
  const ToolRun loops = run_tool("loops " + (shared_meshes() / "bad/hand-open-boundary.obj").string());
  CHECK(loops.exit_code == 3);
  CHECK_THAT(loops.err, Catch::Contains("not closed"));
}

TEST_CASE("three.js plays an open surface's morph: SRC with its holes at the start, DST at the end",
          "[open_surface][threejs]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "three"))
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("open-threejs");
  const auto src = folder / "src.glb", dst = folder / "dst.glb", glb = folder / "morph.glb";
  // Holes on the plate's faces (+z, -z: seen by the camera on +z) and at its +x end.
  REQUIRE(run_tool("generate --genus 0 --faces 4000 --holes 5 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 4000 -o " + dst.string()).exit_code == 0);
  REQUIRE(wrote_outputs(run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                                 " --frames 8 --duration 2")));
  const TopologyReport a = validate_mesh(io::read_mesh(src).mesh), b = validate_mesh(io::read_mesh(dst).mesh);
  REQUIRE(a.boundary_loops >= 4);
  std::string box;
  for (int k = 0; k < 3; ++k) box += std::to_string(std::min(a.bbox_min[k], b.bbox_min[k])) + ",";
  for (int k = 0; k < 3; ++k)
    box += std::to_string(std::max(a.bbox_max[k], b.bbox_max[k])) + (k < 2 ? "," : "");
  const ToolRun render =
      run_client("render_gltf.js", "--out " + (folder / "shots").string() + " --box " + box + " " +
                                       src.string() + " " + dst.string() + " " + glb.string() + ":0,end");
  INFO(render.out << render.err);
  REQUIRE(render.exit_code == 0);
  std::map<std::string, std::string> png;
  for (const auto& f : nlohmann::json::parse(render.out)) {
    const std::string file = std::filesystem::path(f["file"].get<std::string>()).filename().string();
    png[file == "morph.glb" ? std::to_string(f["appliedTime"].get<double>()) : file] =
        f["png"].get<std::string>();
  }
  REQUIRE(png.size() == 4);
  auto compare = [&](const std::string& x, const std::string& y) {
    const ToolRun run = run_client("compare_png.js", "--tolerance 16 " + x + " " + y);
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    return nlohmann::json::parse(run.out);
  };
  const auto at_start = compare(png[std::to_string(0.0)], png["src.glb"]);
  const auto at_end = compare(png[std::to_string(2.0)], png["dst.glb"]);
  INFO("start vs SRC " << at_start.dump() << "\nend vs DST " << at_end.dump());
  // The holes show at the start as they do in SRC alone: a hole disk drawn there would differ.
  CHECK(at_start["silhouetteFraction"].get<double>() <= 0.002);
  CHECK(at_start["fraction"].get<double>() <= 0.02);
  CHECK(at_end["silhouetteFraction"].get<double>() <= 0.01);
  CHECK(at_end["fraction"].get<double>() <= 0.05);
  // And the comparison sees a hole: SRC differs from the same plate closed.
  const auto closed = folder / "closed.glb";
  REQUIRE(run_tool("generate --genus 0 --faces 4000 -o " + closed.string()).exit_code == 0);
  const ToolRun again = run_client(
      "render_gltf.js", "--out " + (folder / "shots2").string() + " --box " + box + " " + closed.string());
  REQUIRE(again.exit_code == 0);
  const auto closed_png = nlohmann::json::parse(again.out)[0]["png"].get<std::string>();
  CHECK(compare(closed_png, png["src.glb"])["fraction"].get<double>() > at_start["fraction"].get<double>());
}
