// `genusmap morph` as a user runs it: the animated GLB plays (in genusmap's own glTF player, in
// three.js under headless Chromium, and through Assimp) the same surfaces it writes as OBJ
// keyframes; those keyframes start at SRC (its genus, within 1e-6) and end at DST (its genus,
// within 1%), with no non-manifold edge in between; the Khronos validator passes the file; bad input
// is refused with one line and no output.
#include <catch2/catch.hpp>

#include <cstdio>

#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include "geometry.h"
#include "gltf_player.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "spatial_index.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

std::string frame_name(std::size_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04zu.obj", k);
  return name;
}

/// Sampled Hausdorff distance between two meshes, both ways, relative to b's diagonal.
double distance(const Mesh& a, const Mesh& b) {
  const TriangleTree3 to_a(a), to_b(b);
  return std::max(max_distance(surface_samples(a), to_b), max_distance(surface_samples(b), to_a)) /
         bounding_box_diagonal(b);
}

struct Morphed {
  std::filesystem::path glb, frames;
  nlohmann::json report;
};

/// Runs `genusmap morph SRC DST` with a keyframe folder and a JSON report.
Morphed morph(const std::filesystem::path& folder, const std::filesystem::path& src,
              const std::filesystem::path& dst, const std::string& options) {
  Morphed m{folder / "morph.glb", folder / "frames", {}};
  // Appended piece by piece: `"literal" + std::string` trips a false -Wrestrict in GCC 12.
  std::string arguments = "morph ";
  for (const std::string& word :
       {src.string(), dst.string(), std::string("-o"), m.glb.string(), std::string("--frames-dir"),
        m.frames.string(), std::string("--json"), (folder / "report.json").string(), options}) {
    arguments += word;
    arguments += ' ';
  }
  const ToolRun run = run_tool(arguments);
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  m.report = nlohmann::json::parse(read_text(folder / "report.json"));
  // Exit 1 exactly when a check failed.
  CHECK(m.report["checks"]["failed"].empty() == (run.exit_code == 0));
  return m;
}

/// Keyframes from the folder: t = 0 welded is SRC, t = 1 is DST, none has a non-manifold edge;
/// and the GLB played at keyframe k's time shows frame k.
void require_keyframes(const Morphed& m, const Mesh& src, const Mesh& dst, int src_genus, int dst_genus,
                       std::size_t frames, double duration) {
  for (std::size_t k = 0; k < frames; ++k) {
    INFO("keyframe " << k);
    const Mesh frame = io::read_mesh(m.frames / frame_name(k)).mesh;
    const TopologyReport r = validate_mesh(frame);
    CHECK(r.nonmanifold_edges == 0);
    if (k == 0 || k + 1 == frames) {
      CHECK(r.closed());
      CHECK(r.manifold());
      CHECK(r.components == 1);
      REQUIRE(r.genus.has_value());
      CHECK(*r.genus == (k == 0 ? src_genus : dst_genus));
      CHECK(distance(frame, k == 0 ? src : dst) <= (k == 0 ? 1e-6 : 0.01));
    }
    // The file's own animation at keyframe k's time: the same triangles (float precision).
    // As the file stores it (float): keyframe k's part starts exactly there.
    const double time = double(float(duration * double(k) / double(frames - 1)));
    const io::PlayedSurface played = io::play_gltf_animation(m.glb, time);
    const Mesh shown(played.positions, played.triangles);
    CHECK(shown.num_faces() == frame.num_faces());
    CHECK(distance(shown, frame) <= 1e-5);
  }
  CHECK(!std::filesystem::exists(m.frames / frame_name(frames)));
}

bool has_clients() {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  return std::filesystem::exists(clients / "node_modules" / "gltf-validator") &&
         std::filesystem::exists(clients / "node_modules" / "three");
}

}  // namespace

TEST_CASE("morph writes an animated GLB that plays the keyframes it writes", "[morph_cli]") {
  const auto folder = scratch_folder("morph-cli");
  const auto src = folder / "g3.obj", dst = folder / "g1.obj";
  REQUIRE(run_tool("generate --genus 3 --faces 4000 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 3000 -o " + dst.string()).exit_code == 0);
  const Morphed m = morph(folder, src, dst, "--frames 8 --duration 1.5");
  const auto& r = m.report;
  CHECK(r["source"]["genus"] == 3);
  CHECK(r["target"]["genus"] == 1);
  CHECK(r["source"]["loops"] == 3);
  CHECK(r["target"]["loops"] == 1);
  CHECK(r["metamesh"]["flipped"] == 0);
  CHECK(r["implicit"]["sign_mismatches"] == 0);
  CHECK(r["animation"]["keyframes"] == 8);
  CHECK(r["checks"]["start_genus"] == 3);
  CHECK(r["checks"]["end_genus"] == 1);
  CHECK(r["checks"]["start_ok"] == true);
  CHECK(r["checks"]["nonmanifold_edges"] == 0);
  CHECK(r["output"]["bytes"].get<std::uintmax_t>() == std::filesystem::file_size(m.glb));
  for (const char* stage : {"map", "implicit_fit", "keyframes", "export", "total"})
    CHECK(r["seconds"][stage].get<double>() >= 0);

  const Mesh source = io::read_mesh(src).mesh, target = io::read_mesh(dst).mesh;
  require_keyframes(m, source, target, 3, 1, 8, 1.5);

  // Assimp: one mesh per node (the fixed part and every part shown part of the time), each with
  // the one morph target, and an animation driving them.
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(m.glb.string(), 0);
  INFO(importer.GetErrorString());
  REQUIRE(scene != nullptr);
  CHECK(scene->mNumMeshes == 1 + r["animation"]["parts"].get<unsigned>());
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) CHECK(scene->mMeshes[i]->mNumAnimMeshes == 1);
  REQUIRE(scene->mNumAnimations == 1);
  CHECK(scene->mAnimations[0]->mNumMorphMeshChannels == scene->mNumMeshes);
  CHECK(scene->mAnimations[0]->mNumChannels == scene->mNumMeshes - 1);  // the scale (visibility) channels

  if (!has_clients())
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const ToolRun validator = run_client("validate_gltf.js", m.glb.string());
  INFO(validator.out);
  CHECK(validator.exit_code == 0);
  CHECK_THAT(validator.out, Catch::Contains(": 0 errors, 0 warnings"));

  // The same bytes on one thread as on all of them.
  REQUIRE(wrote_outputs(run_tool("--threads 1 morph " + src.string() + " " + dst.string() +
                                 " --frames 8 --duration 1.5 -o " + (folder / "one-thread.glb").string())));
  CHECK(read_text(folder / "one-thread.glb") == read_text(m.glb));

  // The same morph as .gltf (embedded buffer) validates too.
  const ToolRun gltf = run_tool("morph " + src.string() + " " + dst.string() + " --frames 4 -o " +
                                (folder / "morph.gltf").string());
  REQUIRE(wrote_outputs(gltf));
  CHECK(run_client("validate_gltf.js", (folder / "morph.gltf").string()).exit_code == 0);
}

TEST_CASE("morph keyframes written for generated pairs of genus 0 to 8", "[morph_cli]") {
  for (int g = 0; g <= 8; ++g) {
    const int h = (g + 3) % 9;
    INFO("genus " << g << " -> genus " << h);
    const auto folder = scratch_folder("morph-cli-genus-" + std::to_string(g));
    const auto src = folder / "src.obj", dst = folder / "dst.obj";
    REQUIRE(run_tool("generate --genus " + std::to_string(g) + " --faces " + std::to_string(400 * (g + 1)) +
                     " -o " + src.string())
                .exit_code == 0);
    REQUIRE(run_tool("generate --genus " + std::to_string(h) + " --faces " + std::to_string(300 * (h + 1)) +
                     " -o " + dst.string())
                .exit_code == 0);
    const Morphed m = morph(folder, src, dst, "--frames 4");
    CHECK(m.report["source"]["loops"] == g);
    CHECK(m.report["target"]["loops"] == h);
    require_keyframes(m, io::read_mesh(src).mesh, io::read_mesh(dst).mesh, g, h, 4, 2.0);
  }
}

TEST_CASE("morph keyframes written for shared mesh pairs of different genus", "[morph_cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const std::pair<const char*, const char*> pairs[] = {{"fertility.off", "3holes.off"},
                                                       {"skull-5k.obj", "bunny-3k.off"},
                                                       {"cube-26v.obj", "torus-1600v.obj"},
                                                       {"kitten-750v.obj", "spot.obj"}};
  for (const auto& [from, to] : pairs) {
    INFO(from << " -> " << to);
    const auto folder = scratch_folder(std::string("morph-cli-") + from);
    const Morphed m = morph(folder, shared_meshes() / from, shared_meshes() / to, "--frames 6");
    const Mesh source = io::read_mesh(shared_meshes() / from).mesh,
               target = io::read_mesh(shared_meshes() / to).mesh;
    require_keyframes(m, source, target, m.report["source"]["genus"], m.report["target"]["genus"], 6, 2.0);
    if (has_clients()) CHECK(run_client("validate_gltf.js", m.glb.string()).exit_code == 0);
  }
}

TEST_CASE("three.js plays the morph: SRC at the start, DST at the end", "[morph_cli][threejs]") {
  if (!has_clients())
    FAIL("the test clients are not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("morph-threejs");
  const auto src = folder / "src.glb", dst = folder / "dst.glb", glb = folder / "morph.glb";
  REQUIRE(run_tool("generate --genus 2 --faces 4000 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 4000 -o " + dst.string()).exit_code == 0);
  REQUIRE(wrote_outputs(run_tool("morph " + src.string() + " " + dst.string() + " -o " + glb.string() +
                                 " --frames 10 --duration 2")));
  // One camera for every picture: the union of both inputs' boxes.
  const TopologyReport a = validate_mesh(io::read_mesh(src).mesh), b = validate_mesh(io::read_mesh(dst).mesh);
  std::string box;
  for (int k = 0; k < 3; ++k) box += std::to_string(std::min(a.bbox_min[k], b.bbox_min[k])) + ",";
  for (int k = 0; k < 3; ++k)
    box += std::to_string(std::max(a.bbox_max[k], b.bbox_max[k])) + (k < 2 ? "," : "");
  const auto shots = folder / "shots";
  const ToolRun render =
      run_client("render_gltf.js", "--out " + shots.string() + " --box " + box + " " + src.string() + " " +
                                       dst.string() + " " + glb.string() + ":0,1,end");
  INFO(render.out << render.err);
  REQUIRE(render.exit_code == 0);
  const auto frames = nlohmann::json::parse(render.out);
  REQUIRE(frames.size() == 5);
  std::map<std::string, std::string> png;  // "src", "dst", "0", "1", "end" -> file
  for (const auto& f : frames) {
    CHECK(f["nonWhitePixels"].get<int>() > 1000);  // something is drawn
    const std::string file = std::filesystem::path(f["file"].get<std::string>()).filename().string();
    const std::string key = file == "morph.glb" ? std::to_string(f["appliedTime"].get<double>()) : file;
    png[key] = f["png"].get<std::string>();
    if (file == "morph.glb") {
      CHECK(f["duration"].get<double>() == Approx(2.0));
      CHECK(f["visibleMeshes"].get<int>() >= 1);
    }
  }
  REQUIRE(png.size() == 5);
  auto compare = [&](const std::string& x, const std::string& y) {
    const ToolRun run = run_client("compare_png.js", "--tolerance 16 " + x + " " + y);
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    return nlohmann::json::parse(run.out);
  };
  const std::string start = png[std::to_string(0.0)], middle = png[std::to_string(1.0)],
                    end = png[std::to_string(2.0)];
  // Threshold: pixels differing by more than 16 of 255 in some channel, and silhouette pixels
  // (background in one picture only), as fractions of the picture.
  const auto at_start = compare(start, png["src.glb"]), at_end = compare(end, png["dst.glb"]);
  INFO("start vs SRC " << at_start.dump() << "\nend vs DST " << at_end.dump());
  CHECK(at_start["silhouetteFraction"].get<double>() <= 0.002);
  CHECK(at_start["fraction"].get<double>() <= 0.02);
  CHECK(at_end["silhouetteFraction"].get<double>() <= 0.01);
  CHECK(at_end["fraction"].get<double>() <= 0.05);
  // The comparison can fail: SRC and DST differ by far more, and the middle of the morph is neither.
  const auto inputs = compare(png["src.glb"], png["dst.glb"]);
  CHECK(inputs["silhouetteFraction"].get<double>() >= 0.02);
  CHECK(compare(middle, png["src.glb"])["fraction"].get<double>() > at_start["fraction"].get<double>());
}

TEST_CASE("morph of a genus-0 pair has no loops and one morph target", "[morph_cli]") {
  const auto folder = scratch_folder("morph-cli-genus0");
  const auto src = folder / "a.obj", dst = folder / "b.obj";
  REQUIRE(run_tool("generate --genus 0 --faces 2000 -o " + src.string()).exit_code == 0);
  if (shared_meshes().empty())
    REQUIRE(run_tool("generate --genus 0 --faces 3000 -o " + dst.string()).exit_code == 0);
  else
    std::filesystem::copy_file(shared_meshes() / "sphere-382v.obj", dst);
  const Morphed m = morph(folder, src, dst, "--frames 5");
  CHECK(m.report["source"]["loops"] == 0);
  CHECK(m.report["target"]["loops"] == 0);
  CHECK(m.report["animation"]["parts"] == 0);
  CHECK(m.report["checks"]["start_ok"] == true);
  CHECK(m.report["checks"]["end_ok"] == true);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(m.glb.string(), 0);
  REQUIRE(scene != nullptr);
  REQUIRE(scene->mNumMeshes == 1);
  CHECK(scene->mMeshes[0]->mNumAnimMeshes == 1);
  require_keyframes(m, io::read_mesh(src).mesh, io::read_mesh(dst).mesh, 0, 0, 5, 2.0);

  // For build farms: --quiet prints nothing, and progress never goes to a stderr that is no terminal.
  const ToolRun quiet = run_tool("morph " + src.string() + " " + dst.string() + " --frames 3 --quiet -o " +
                                 (folder / "quiet.glb").string());
  CHECK(quiet.exit_code == 0);
  CHECK(quiet.out.empty());
  CHECK(quiet.err.empty());
  CHECK(std::filesystem::file_size(folder / "quiet.glb") > 0);
  const ToolRun text = run_tool("morph " + src.string() + " " + dst.string() + " --frames 3 -o " +
                                (folder / "text.glb").string());
  CHECK_THAT(text.out, Catch::Contains("wrote"));
  CHECK(text.err.empty());
}

TEST_CASE("morph refuses bad input with one line and writes nothing", "[morph_cli]") {
  const auto folder = scratch_folder("morph-cli-bad");
  const auto good = folder / "good.obj", out = folder / "out.glb";
  REQUIRE(run_tool("generate --genus 1 --faces 1000 -o " + good.string()).exit_code == 0);
  write_text(folder / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\n");
  // Three triangles on one edge.
  write_text(folder / "nonmanifold.obj",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  // Two parts (morph takes several), the second with three triangles on one edge.
  write_text(folder / "two.obj",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 5 0 0\nv 6 0 0\nv 5 1 0\nv 5 -1 0\nv 5 0 1\n"
             "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\nf 5 6 7\nf 6 5 8\nf 5 6 9\n");
  write_text(folder / "nan.obj",
             "v 0 0 0\nv 1 0 0\nv 0 nan 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
  write_text(folder / "garbage.obj", "this is not a mesh\n");
  for (const char* bad :
       {"open.obj", "nonmanifold.obj", "two.obj", "nan.obj", "garbage.obj", "missing.obj"}) {
    for (const bool as_source : {true, false}) {
      INFO(bad << (as_source ? " as SRC" : " as DST"));
      const auto path = folder / bad;
      const std::string pair =
          as_source ? path.string() + " " + good.string() : good.string() + " " + path.string();
      const ToolRun run =
          run_tool("morph " + pair + " -o " + out.string() + " --frames-dir " + (folder / "f").string());
      CHECK(run.exit_code == 3);
      CHECK_THAT(run.err, Catch::Contains(bad));
      if (std::string(bad) == "two.obj") CHECK_THAT(run.err, Catch::Contains("part 1 of 2 is not manifold"));
      CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
      CHECK(!std::filesystem::exists(out));
      CHECK(!std::filesystem::exists(folder / "f"));
    }
  }
  const ToolRun wrong =
      run_tool("morph " + good.string() + " " + good.string() + " -o " + (folder / "x.obj").string());
  CHECK(wrong.exit_code == 2);
  CHECK(!std::filesystem::exists(folder / "x.obj"));
  const ToolRun one_frame =
      run_tool("morph " + good.string() + " " + good.string() + " -o " + out.string() + " --frames 1");
  CHECK(one_frame.exit_code == 2);
  CHECK(!std::filesystem::exists(out));
}
