// `genusmap map` as a user runs it: the report, the metamesh GLB re-imported by Assimp (base shape
// on the source, one morph target onto the target), and refusals of bad input.
#include <catch2/catch.hpp>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

TEST_CASE("map writes a metamesh GLB with the target as a morph target and reports its quality",
          "[map_cli]") {
  const auto folder = scratch_folder("map-cli");
  REQUIRE(run_tool("generate --genus 2 --faces 3000 -o " + (folder / "g2.obj").string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 2000 -o " + (folder / "g1.obj").string()).exit_code == 0);
  const auto glb = folder / "map.glb";
  const ToolRun run = run_tool("map " + (folder / "g2.obj").string() + " " + (folder / "g1.obj").string() +
                               " -o " + glb.string() + " --json");
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const auto report = nlohmann::json::parse(run.out);
  CHECK(report["checks"]["end_ok"] == (run.exit_code == 0));
  CHECK(report["source"]["genus"] == 2);
  CHECK(report["target"]["genus"] == 1);
  CHECK(report["source"]["loops"] == 2);
  CHECK(report["target"]["loops"] == 1);
  CHECK(report["flipped"] == 0);
  REQUIRE(report["embeddings"].size() == 4);
  for (const auto& e : report["embeddings"]) CHECK(e["flipped"] == 0);
  CHECK(report["hausdorff"]["max"].get<double>() <= 0.01);
  CHECK(report["hausdorff"]["source_distance"].get<double>() <= 1e-6);
  REQUIRE(report["distortion"].size() == 2);
  for (const auto& d : report["distortion"]) CHECK(d["symmetric_dirichlet_mean"].get<double>() >= 4.0 - 1e-9);

  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(glb.string(), 0);
  INFO(importer.GetErrorString());
  REQUIRE(scene != nullptr);
  REQUIRE(scene->mNumMeshes == 1);
  const aiMesh* mesh = scene->mMeshes[0];
  CHECK(mesh->mNumVertices == report["metamesh"]["vertices"].get<unsigned>());
  CHECK(mesh->mNumFaces == report["metamesh"]["faces"].get<unsigned>());
  REQUIRE(mesh->mNumAnimMeshes == 1);
  CHECK(mesh->mAnimMeshes[0]->mNumVertices == mesh->mNumVertices);
  // The target shape is not the base shape.
  double moved = 0;
  for (unsigned i = 0; i < mesh->mNumVertices; ++i)
    moved = std::max(moved, double((mesh->mAnimMeshes[0]->mVertices[i] - mesh->mVertices[i]).Length()));
  CHECK(moved > 0.01);

  const ToolRun text = run_tool("map " + (folder / "g2.obj").string() + " " + (folder / "g1.obj").string());
  REQUIRE(text.exit_code == run.exit_code);
  CHECK_THAT(text.out, Catch::Contains("0 flipped"));
  CHECK_THAT(text.out, Catch::Contains("hausdorff at t=1"));
}

TEST_CASE("map refuses bad input with one line and writes nothing", "[map_cli]") {
  const auto folder = scratch_folder("map-cli-bad");
  REQUIRE(run_tool("generate --genus 1 --faces 1000 -o " + (folder / "good.obj").string()).exit_code == 0);
  write_text(folder / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const auto out = folder / "out.glb";
  const ToolRun open = run_tool("map " + (folder / "open.obj").string() + " " +
                                (folder / "good.obj").string() + " -o " + out.string());
  CHECK(open.exit_code == 3);
  CHECK_THAT(open.err, Catch::Contains("open.obj"));
  CHECK(std::count(open.err.begin(), open.err.end(), '\n') == 1);
  CHECK(!std::filesystem::exists(out));

  const ToolRun missing = run_tool("map " + (folder / "good.obj").string() + " " +
                                   (folder / "nope.obj").string() + " -o " + out.string());
  CHECK(missing.exit_code == 3);
  CHECK_THAT(missing.err, Catch::Contains("nope.obj"));
  CHECK(!std::filesystem::exists(out));

  const ToolRun wrong_format =
      run_tool("map " + (folder / "good.obj").string() + " " + (folder / "good.obj").string() + " -o " +
               (folder / "out.obj").string());
  CHECK(wrong_format.exit_code == 2);
  CHECK(!std::filesystem::exists(folder / "out.obj"));

  const ToolRun bad_view = run_tool("map " + (folder / "good.obj").string() + " " +
                                    (folder / "good.obj").string() + " --src-view 0,0");
  CHECK(bad_view.exit_code == 2);
  CHECK_THAT(bad_view.err, Catch::Contains("--src-view"));
}
