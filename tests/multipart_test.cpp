// Files of several parts (issue 20, item 3): parts split by edges, paired by size and position or
// by the landmark file, each pair morphed, the parts without a partner shrinking or growing, all in
// one animation that plays SRC exactly at the start and DST at the end.
#include <catch2/catch.hpp>

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "closed_surface.h"
#include "geometry.h"
#include "gltf_morph_animation_reader.h"
#include "gltf_player.h"
#include "landmark_file.h"
#include "mesh_io.h"
#include "mesh_parts.h"
#include "mesh_validation.h"
#include "part_pairing.h"
#include "procedural.h"
#include "spatial_index.h"
#include "test_helpers.h"
#include "weld.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

// Two tetrahedra sharing vertex 3 (a handle welded to a body at one point), and a third apart.
const std::vector<double> kBowtie = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 2, 0, 1,
                                     2, 1, 0, 2, 5, 0, 0, 6, 0, 0, 5, 1, 0, 5, 0, 1};
const std::vector<Index> kBowtieFaces = {0, 2, 1, 0, 1, 3,  1, 2, 3,  2, 0, 3,    // tetrahedron A
                                         3, 5, 4, 3, 4, 6,  4, 5, 6,  5, 3, 6,    // B, at vertex 3 only
                                         7, 9, 8, 7, 8, 10, 8, 9, 10, 9, 7, 10};  // C, apart

/// Largest distance of a played surface from `mesh` and back, over the mesh's diagonal.
double two_way_distance(const io::PlayedSurface& played, const Mesh& mesh) {
  const Mesh frame(played.positions, played.triangles);
  const TriangleTree3 to_mesh(mesh), to_frame(frame);
  const double d =
      std::max(max_distance(surface_samples(frame), to_mesh), max_distance(surface_samples(mesh), to_frame));
  return d / bounding_box_diagonal(mesh);
}

TopologyReport welded_topology(io::PlayedSurface played) {
  weld_exact_duplicates(played.positions, played.triangles);
  return validate_mesh(Mesh(played.positions, played.triangles));
}

}  // namespace

TEST_CASE("split_into_parts: faces joined by edges; a vertex two parts share is copied into both",
          "[multipart]") {
  const Mesh mesh(kBowtie, kBowtieFaces);
  const TopologyReport whole = validate_mesh(mesh);
  REQUIRE(whole.components == 2);  // A and B touch at a vertex
  REQUIRE(whole.nonmanifold_vertices == 1);
  CHECK(count_parts(mesh) == 3);
  const std::vector<MeshPart> parts = split_into_parts(mesh);
  REQUIRE(parts.size() == 3);
  CHECK(parts[0].vertex == std::vector<Index>{0, 1, 2, 3});
  CHECK(parts[1].vertex == std::vector<Index>{3, 4, 5, 6});
  CHECK(parts[2].vertex == std::vector<Index>{7, 8, 9, 10});
  CHECK(parts[1].face == std::vector<Index>{4, 5, 6, 7});
  for (const MeshPart& part : parts) {
    const Mesh closed = prepare_closed_surface(part.mesh);  // each a closed manifold surface
    CHECK(*validate_mesh(closed).genus == 0);
    for (Index f = 0; f < part.mesh.num_faces(); ++f)
      for (int k = 0; k < 3; ++k)  // the same corners as the whole mesh's face
        CHECK(part.vertex[part.mesh.triangles()[3 * f + k]] == kBowtieFaces[3 * part.face[f] + k]);
  }
  // A fin on an edge (three faces there) and a wrongly wound neighbour stay in their part, where the
  // gate refuses or repairs them.
  std::vector<double> fin = kBowtie;
  fin.insert(fin.end(), {0.5, -1, 0.5});
  std::vector<Index> fin_faces = kBowtieFaces;
  fin_faces.insert(fin_faces.end(), {0, 1, 11});
  CHECK(count_parts(Mesh(fin, fin_faces)) == 3);
  std::vector<Index> flipped = kBowtieFaces;
  std::swap(flipped[1], flipped[2]);
  CHECK(count_parts(Mesh(kBowtie, flipped)) == 3);
}

TEST_CASE("parts are paired by position and size, least cost first, or as the landmark file says",
          "[multipart]") {
  // SRC: a plate with a small sphere above its left and a larger one above its right; DST: the
  // plate and one sphere above its right.
  const Mesh plate = make_genus_surface(1, 2000);
  const Mesh src = add_parts(plate, 3), dst = add_parts(plate, 2);
  const std::vector<MeshPart> a = split_into_parts(src), b = split_into_parts(dst);
  REQUIRE(a.size() == 3);
  REQUIRE(b.size() == 2);
  std::vector<const Mesh*> pa, pb;
  for (const auto& p : a) pa.push_back(&p.mesh);
  for (const auto& p : b) pb.push_back(&p.mesh);
  const std::vector<PartShape> sa = part_shapes(pa), sb = part_shapes(pb);
  double total = 0;
  for (const PartShape& s : sa) total += s.area_share;
  CHECK(total == Approx(1).epsilon(1e-12));
  CHECK(sa[0].area_share > 0.85);
  const PartPairing automatic = pair_parts(sa, sb, std::nullopt);
  REQUIRE(automatic.pairs.size() == 2);
  CHECK(automatic.pairs[0].source == 0);
  CHECK(automatic.pairs[0].target == 0);
  CHECK(automatic.pairs[0].automatic);
  CHECK(automatic.pairs[0].cost < 0.1);
  // DST's one sphere is as large as SRC's first (k = 0) and sits in the middle, SRC's first at the
  // left quarter, its second (larger) at the right quarter: size decides.
  CHECK(automatic.pairs[1].source == 1);
  CHECK(automatic.pairs[1].target == 1);
  CHECK(automatic.unpaired_source == std::vector<Index>{2});
  CHECK(automatic.unpaired_target.empty());
  CHECK(part_pairing_cost(sa[1], sb[1]) < part_pairing_cost(sa[2], sb[1]));
  const PartPairing given = pair_parts(sa, sb, std::vector<std::pair<Index, Index>>{{2, 0}});
  REQUIRE(given.pairs.size() == 1);
  CHECK(given.pairs[0].source == 2);
  CHECK(given.pairs[0].target == 0);
  CHECK_FALSE(given.pairs[0].automatic);
  CHECK(given.unpaired_source == std::vector<Index>{0, 1});
  CHECK(given.unpaired_target == std::vector<Index>{1});
  CHECK(pair_parts(sa, sb, std::vector<std::pair<Index, Index>>{}).pairs.empty());
}

TEST_CASE("the landmark file's parts: read, and refused when malformed", "[multipart]") {
  const auto folder = scratch_folder("multipart-landmarks");
  auto parse = [&](const std::string& text) {
    write_text(folder / "l.json", text);
    return io::read_landmark_file(folder / "l.json");
  };
  const io::LandmarkFile file = parse(R"({"parts": [{"src": 2, "dst": 0}, {"src": 0, "dst": 1}]})");
  REQUIRE(file.parts);
  CHECK(*file.parts == std::vector<std::pair<Index, Index>>{{2, 0}, {0, 1}});
  CHECK_FALSE(parse(R"({"vertices": []})").parts);
  CHECK(parse(R"({"parts": []})").parts->empty());
  auto message = [&](const std::string& text) {
    try {
      parse(text);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK_THAT(message(R"({"parts": {"src": 0}})"), Catch::Contains("'parts' must be an array"));
  CHECK_THAT(message(R"({"parts": [{"src": 0}]})"), Catch::Contains("parts[0]: expected"));
  CHECK_THAT(message(R"({"parts": [{"src": -1, "dst": 0}]})"),
             Catch::Contains("parts[0].src: expected a part index"));
  CHECK_THAT(message(R"({"parts": [{"src": 0, "dst": [1, 2, 3]}]})"), Catch::Contains("parts[0].dst"));
  CHECK_THAT(message(R"({"parts": [{"src": 0, "dst": 1, "x": 2}]})"), Catch::Contains("parts[0]: expected"));
}

TEST_CASE("morph of files with several parts: pairs reported, SRC exactly at the start, DST at the end",
          "[multipart][cli]") {
  const auto folder = scratch_folder("multipart-cli");
  const auto src = folder / "src.obj", dst = folder / "dst.obj", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 2 --faces 10000 --parts 3 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 40000 --parts 2 -o " + dst.string()).exit_code == 0);
  const ToolRun run = run_tool("--threads 2 morph " + src.string() + " " + dst.string() + " -o " +
                               glb.string() + " --frames 9 --duration 2 --json -");
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  CHECK(report["source"]["parts"] == 3);
  CHECK(report["target"]["parts"] == 2);
  CHECK(report["source"]["genus"] == 2);
  CHECK(report["target"]["genus"] == 1);
  const auto& pairs = report["parts"]["pairs"];
  REQUIRE(pairs.size() == 2);
  CHECK(pairs[0]["src"] == 0);
  CHECK(pairs[0]["dst"] == 0);
  CHECK(pairs[1]["src"] == 1);
  CHECK(pairs[1]["dst"] == 1);
  CHECK(pairs[0]["automatic"] == true);
  CHECK(pairs[0]["report"]["source"]["genus"] == 2);
  CHECK(pairs[0]["report"]["target"]["genus"] == 1);
  REQUIRE(report["parts"]["unpaired_source"].size() == 1);
  CHECK(report["parts"]["unpaired_source"][0]["part"] == 2);
  CHECK(report["parts"]["unpaired_target"].empty());
  CHECK(report["checks"]["failed"].empty());
  CHECK(report["checks"]["start_genus"] == 2);
  CHECK(report["checks"]["end_genus"] == 1);
  CHECK(report["metamesh"]["flipped"] == 0);

  const Mesh a = io::read_mesh(src).mesh, b = io::read_mesh(dst).mesh;
  const io::PlayedSurface start = io::play_gltf_animation(glb, 0);
  const io::PlayedSurface middle = io::play_gltf_animation(glb, 1);
  const io::PlayedSurface end = io::play_gltf_animation(glb, 2);
  // The start is SRC (float32 in the file), every part of it; the end is DST within what the map
  // reaches for a closed pair, and the part without a partner is gone.
  CHECK(two_way_distance(start, a) < 1e-6);
  CHECK(two_way_distance(end, b) < 0.005);
  const TopologyReport at_start = welded_topology(start), at_middle = welded_topology(middle),
                       at_end = welded_topology(end);
  CHECK(at_start.components == 3);
  CHECK(at_start.genus == 2);
  CHECK(at_start.closed());
  CHECK(at_middle.components == 3);  // the vanishing sphere still shown, smaller
  CHECK(at_middle.nonmanifold_edges == 0);
  // (the end's genus and closedness are the report's end_genus, measured on the keyframe in double:
  // in float32 the seams of a genus-changing pair do not weld bit for bit)
  CHECK(at_end.components == 2);
  const ToolRun valid = validate_gltf({glb});
  INFO(valid.out << valid.err);
  CHECK(valid.exit_code == 0);

  // The same bytes on one thread.
  const auto one = folder / "one.glb";
  REQUIRE(wrote_outputs(run_tool("--threads 1 morph " + src.string() + " " + dst.string() + " -o " +
                                 one.string() + " --frames 9 --duration 2")));
  CHECK(read_text(one) == read_text(glb));

  // The text report names the pairs and the part without a partner.
  const ToolRun text = run_tool("morph " + src.string() + " " + dst.string() + " -o " +
                                (folder / "text.glb").string() + " --frames 3");
  CHECK_THAT(text.out, Catch::Contains("part      0 -> 0 (paired by size and position)"));
  CHECK_THAT(text.out,
             Catch::Contains("part      2 of the source shrinks to a point of the target (no partner)"));

  // Reversed: DST's part without a partner grows from a point, hidden at the start.
  const auto back = folder / "back.glb";
  const ToolRun reversed = run_tool("morph " + dst.string() + " " + src.string() + " -o " + back.string() +
                                    " --frames 5 --duration 2 --json -");
  REQUIRE(wrote_outputs(reversed));
  CHECK(nlohmann::json::parse(reversed.out)["parts"]["unpaired_target"].size() == 1);
  CHECK(welded_topology(io::play_gltf_animation(back, 0)).components == 2);
  CHECK(welded_topology(io::play_gltf_animation(back, 2)).components == 3);
  CHECK(two_way_distance(io::play_gltf_animation(back, 0), b) < 1e-6);
}

TEST_CASE("morph of several parts: the landmark file's parts, and what it refuses", "[multipart][cli]") {
  const auto folder = scratch_folder("multipart-landmarks-cli");
  const auto src = folder / "src.obj", dst = folder / "dst.obj", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 4000 --parts 3 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 6000 --parts 2 -o " + dst.string()).exit_code == 0);
  write_text(folder / "parts.json", R"({"parts": [{"src": 0, "dst": 0}]})");
  const ToolRun run = run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                               " --frames 4 --json - --landmarks " + (folder / "parts.json").string());
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  REQUIRE(report["parts"]["pairs"].size() == 1);
  CHECK(report["parts"]["pairs"][0]["automatic"] == false);
  CHECK(report["parts"]["unpaired_source"].size() == 2);
  CHECK(report["parts"]["unpaired_target"].size() == 1);
  // The start shows SRC's 3 parts, the end DST's 2.
  CHECK(welded_topology(io::play_gltf_animation(glb, 0)).components == 3);
  CHECK(welded_topology(io::play_gltf_animation(glb, report["animation"]["duration"].get<double>()))
            .components == 2);
  std::filesystem::remove(glb);
  // A landmark vertex pair pairs its parts: SRC's larger sphere (part 2) with DST's sphere, which
  // size and position would have given SRC's smaller one (part 1).
  const std::vector<MeshPart> a = split_into_parts(io::read_mesh(src).mesh),
                              b = split_into_parts(io::read_mesh(dst).mesh);
  REQUIRE(a.size() == 3);
  REQUIRE(b.size() == 2);
  auto pair_text = [](Index s, Index t) {
    return "{\"src\": " + std::to_string(s) + ", \"dst\": " + std::to_string(t) + "}";
  };
  write_text(folder / "vertices.json", "{\"vertices\": [" + pair_text(a[2].vertex[0], b[1].vertex[0]) + "]}");
  const ToolRun routed = run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                                  " --frames 4 --json - --landmarks " + (folder / "vertices.json").string());
  INFO(routed.err);
  REQUIRE((routed.exit_code == 0 || routed.exit_code == 1));
  const nlohmann::json with_vertices = nlohmann::json::parse(routed.out);
  const auto& pairs = with_vertices["parts"]["pairs"];
  REQUIRE(pairs.size() == 2);
  CHECK(pairs[0]["src"] == 0);
  CHECK(pairs[0]["dst"] == 0);
  CHECK(pairs[0]["automatic"] == true);
  CHECK(pairs[1]["src"] == 2);
  CHECK(pairs[1]["dst"] == 1);
  CHECK(pairs[1]["automatic"] == false);
  CHECK(with_vertices["parts"]["unpaired_source"][0]["part"] == 1);
  std::filesystem::remove(glb);
  const std::string joins_unpaired = "{\"parts\": [{\"src\": 0, \"dst\": 0}], \"vertices\": [" +
                                     pair_text(a[2].vertex[0], b[1].vertex[0]) + "]}";
  const std::string conflicting = "{\"vertices\": [" + pair_text(a[2].vertex[0], b[1].vertex[0]) + ", " +
                                  pair_text(a[2].vertex[1], b[0].vertex[0]) + "]}";
  for (const auto& [text, defect] : std::vector<std::pair<std::string, std::string>>{
           {R"({"parts": [{"src": 3, "dst": 0}]})",
            "parts[0].src: part 3 is out of range (the source has 3)"},
           {R"({"parts": [{"src": 0, "dst": 0}, {"src": 1, "dst": 0}]})", "parts[1]: a part is paired twice"},
           {joins_unpaired,
            "vertices[0]: joins the source's part 2 and the target's part 1, which \"parts\" does not pair"},
           {conflicting, "vertices[1]: pairs the source's part 2 with the target's part 0, where an earlier"},
           {R"({"tunnels": [{"src": 0, "dst": 0}]})", "tunnel and hole landmarks are not supported yet"}}) {
    INFO(text);
    write_text(folder / "bad.json", text);
    const ToolRun bad = run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                                 " --landmarks " + (folder / "bad.json").string());
    CHECK(bad.exit_code == 3);
    CHECK_THAT(bad.err, Catch::Contains("bad.json: " + defect));
    CHECK(std::count(bad.err.begin(), bad.err.end(), '\n') == 1);
    CHECK(!std::filesystem::exists(glb));
  }
}

TEST_CASE(
    "a part too small to map (a loose triangle) is left unpaired and shrinks; the landmark file may not pair "
    "it",
    "[multipart][cli]") {
  const auto folder = scratch_folder("multipart-small");
  const auto plate = folder / "plate.obj", src = folder / "decal.obj", dst = folder / "dst.obj",
             glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 3000 -o " + plate.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 3000 -o " + dst.string()).exit_code == 0);
  // The plate and one loose triangle in front of it, as a decal on a modelled asset.
  Mesh with_decal = io::read_mesh(plate).mesh;
  const Index v = with_decal.add_vertex({0, 0, 0.5});
  with_decal.add_vertex({0.1, 0, 0.5});
  with_decal.add_vertex({0, 0.1, 0.5});
  with_decal.add_face(v, v + 1, v + 2);
  io::write_mesh(with_decal, src);
  const ToolRun run =
      run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() + " --frames 4 --json -");
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  REQUIRE(report["parts"]["pairs"].size() == 1);
  REQUIRE(report["parts"]["unpaired_source"].size() == 1);
  CHECK(report["parts"]["unpaired_source"][0]["part"] == 1);
  CHECK_THAT(report["parts"]["unpaired_source"][0]["reason"].get<std::string>(),
             Catch::StartsWith("too small to map: it is open with 0 vertices off its boundary"));
  CHECK(two_way_distance(io::play_gltf_animation(glb, 0), with_decal) < 1e-6);
  write_text(folder / "parts.json", R"({"parts": [{"src": 1, "dst": 0}]})");
  std::filesystem::remove(glb);
  const ToolRun named = run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                                 " --landmarks " + (folder / "parts.json").string());
  CHECK(named.exit_code == 3);
  CHECK_THAT(named.err, Catch::Contains("parts.json: parts: the source's part 1 is too small to map"));
  CHECK(!std::filesystem::exists(glb));
}

TEST_CASE("info lists the parts morph pairs, and which part each hole is in", "[multipart][cli]") {
  const auto folder = scratch_folder("multipart-info");
  io::write_mesh(Mesh(kBowtie, kBowtieFaces), folder / "bowtie.obj");
  const ToolRun run = run_tool("info --json " + (folder / "bowtie.obj").string());
  REQUIRE(run.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(run.out);
  CHECK(j["components"] == 2);
  REQUIRE(j["parts"].size() == 3);
  for (const auto& part : j["parts"]) {
    CHECK(part["vertices"] == 4);
    CHECK(part["genus"] == 0);
  }
}

TEST_CASE("the shared teapot of four open parts morphs onto closed shared meshes and the open hand",
          "[multipart][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("multipart-teapot");
  const auto teapot = shared_meshes() / "bad/teapot-open-multicomponent.obj";
  const Mesh pot = io::read_mesh(teapot).mesh;
  REQUIRE(count_parts(pot) == 4);
  for (const char* other : {"spot.obj", "bad/hand-open-boundary.obj"}) {
    INFO(other);
    const auto glb = folder / (std::string(other).substr(std::string(other).rfind('/') + 1) + ".glb");
    const Mesh dst = io::read_mesh(shared_meshes() / other).mesh;
    const ToolRun run = run_tool("morph " + teapot.string() + " " + (shared_meshes() / other).string() +
                                 " -o " + glb.string() + " --frames 5 --duration 1 --json -");
    INFO(run.err);
    REQUIRE(wrote_outputs(run));
    const nlohmann::json report = nlohmann::json::parse(run.out);
    REQUIRE(report["parts"]["pairs"].size() == 1);
    CHECK(report["parts"]["pairs"][0]["src"] == 0);  // the body
    CHECK(report["parts"]["unpaired_source"].size() == 3);
    const io::PlayedSurface start = io::play_gltf_animation(glb, 0), end = io::play_gltf_animation(glb, 1);
    CHECK(two_way_distance(start, pot) < 1e-6);
    CHECK(two_way_distance(end, dst) < 0.005);
    const TopologyReport at_start = welded_topology(start), at_end = welded_topology(end),
                         original = validate_mesh(pot), target = validate_mesh(dst);
    // Welded by position the start is the teapot as its file has it: its holes, its parts.
    CHECK(at_start.boundary_loops == original.boundary_loops);
    // (the test's weld keeps every vertex manifold, so the vertex two parts share stays two)
    CHECK(at_start.components == 4);
    CHECK(at_end.boundary_loops == target.boundary_loops);
    CHECK(at_end.components == 1);
    CHECK(at_end.genus == target.genus);
    const ToolRun valid = validate_gltf({glb});
    INFO(valid.out << valid.err);
    CHECK(valid.exit_code == 0);
  }
}

TEST_CASE("three.js plays a morph of several parts: SRC's parts at the start, DST's at the end",
          "[multipart][threejs]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "three"))
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("multipart-threejs");
  const auto src = folder / "src.glb", dst = folder / "dst.glb", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 4000 --parts 3 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 20000 --parts 2 -o " + dst.string()).exit_code == 0);
  REQUIRE(wrote_outputs(run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                                 " --frames 8 --duration 2")));
  const TopologyReport a = validate_mesh(io::read_mesh(src).mesh), b = validate_mesh(io::read_mesh(dst).mesh);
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
  CHECK(at_start["silhouetteFraction"].get<double>() <= 0.002);
  CHECK(at_start["fraction"].get<double>() <= 0.02);
  CHECK(at_end["silhouetteFraction"].get<double>() <= 0.01);
  CHECK(at_end["fraction"].get<double>() <= 0.05);
  // And the comparison sees the parts: the start differs from DST, whose spheres are fewer.
  CHECK(compare(png[std::to_string(0.0)], png["dst.glb"])["silhouetteFraction"].get<double>() >
        10 * at_start["silhouetteFraction"].get<double>() + 0.002);
}

TEST_CASE("batch morphs files of several parts as morph does, with their figures in the summary",
          "[multipart][cli]") {
  const auto folder = scratch_folder("multipart-batch");
  std::filesystem::create_directories(folder / "in");
  REQUIRE(run_tool("generate --genus 1 --faces 4000 --parts 3 -o " + (folder / "in" / "a.obj").string())
              .exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 20000 --parts 2 -o " + (folder / "in" / "b.obj").string())
              .exit_code == 0);
  write_text(folder / "farm.json", R"({"jobs": [
    {"src": "in/a.obj", "dst": "in/b.obj", "out": "out/ab.glb", "frames": 4}
  ]})");
  std::filesystem::create_directories(folder / "out");
  const auto summary = folder / "summary.jsonl";
  const ToolRun run = run_tool("batch " + (folder / "farm.json").string() + " --summary " + summary.string());
  INFO(run.err);
  CHECK(run.exit_code == 0);
  const auto lines = summary_lines(read_text(summary));
  REQUIRE(lines.size() == 1);
  CHECK(lines[0]["status"] == "ok");
  CHECK(lines[0]["source_genus"] == 1);
  CHECK(lines[0]["target_genus"] == 0);
  CHECK(lines[0]["checks_ok"] == true);
  CHECK(lines[0]["quality"]["end_folded_area"].get<double>() <= 0.001);
  // The same bytes as `morph` writes for the same job.
  const auto glb = folder / "morph.glb";
  REQUIRE(
      wrote_outputs(run_tool("morph " + (folder / "in" / "a.obj").string() + " " +
                             (folder / "in" / "b.obj").string() + " -o " + glb.string() + " --frames 4")));
  CHECK(read_text(glb) == read_text(folder / "out" / "ab.glb"));
}

TEST_CASE("textured files of several parts: every part carries both files' UVs, colours and materials",
          "[multipart][cli]") {
  const auto folder = scratch_folder("multipart-textured");
  const auto src = folder / "src.obj", dst = folder / "dst.obj", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 4000 --parts 3 --textured -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 0 --faces 20000 --parts 2 --textured --colors -o " + dst.string())
              .exit_code == 0);
  const ToolRun run =
      run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
               " --frames 5 --embed-textures --json - --preview " + (folder / "sheet.png").string());
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const nlohmann::json report = nlohmann::json::parse(run.out);
  CHECK(report["attributes"]["source"]["uv_sets"] == 1);
  CHECK(report["attributes"]["target"]["vertex_colors"] == true);
  CHECK(report["parts"]["unpaired_source"].size() == 1);
  const std::optional<io::MorphAnimation> animation = io::read_morph_animation_gltf(glb);
  REQUIRE(animation);
  CHECK(animation->materials.has_source);
  CHECK(animation->materials.has_target);
  std::size_t parts = 0;
  auto check_part = [&](const io::MorphPart& part) {
    if (part.triangles.empty()) return;
    ++parts;
    const std::size_t n = part.base.size() / 3;
    CHECK(part.uv_source.size() == 2 * n);
    CHECK(part.uv_target.size() == 2 * n);
    CHECK(part.color_target.size() == 4 * n);
    CHECK(part.color_base.size() == 4 * n);
    for (const double uv : part.uv_source) CHECK((uv >= 0 && uv <= 1));
  };
  check_part(animation->fixed);
  for (const io::MorphPart& part : animation->parts) check_part(part);
  CHECK(parts >= 2);
  const ToolRun valid = validate_gltf({glb});
  INFO(valid.out << valid.err);
  CHECK(valid.exit_code == 0);
  CHECK(std::filesystem::file_size(folder / "sheet.png") > 0);
}
