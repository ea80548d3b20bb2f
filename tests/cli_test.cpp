// The genusmap binary as build farms run it: exit codes, one-line errors, JSON reports, no
// output file on failure.
#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

namespace {

using Run = ToolRun;

std::size_t lines(const std::string& text) { return std::count(text.begin(), text.end(), '\n'); }

}  // namespace

TEST_CASE("genusmap --version and --help", "[cli]") {
  const Run version = run_tool("--version");
  REQUIRE(version.exit_code == 0);
  REQUIRE_THAT(version.out, Catch::StartsWith("genusmap "));
  const Run help = run_tool("--help");
  REQUIRE(help.exit_code == 0);
  REQUIRE_THAT(help.out, Catch::Contains("info") && Catch::Contains("generate"));
  for (const char* command : {"info", "generate"}) {
    const Run sub = run_tool(std::string(command) + " --help");
    REQUIRE(sub.exit_code == 0);
    REQUIRE_THAT(sub.out, Catch::Contains("Example:"));
  }
  REQUIRE(run_tool("").exit_code == 2);
  REQUIRE(run_tool("frobnicate").exit_code == 2);
}

TEST_CASE("generate then info --json reports the genus", "[cli]") {
  const auto folder = scratch_folder("cli-generate");
  for (int genus : {0, 1, 3}) {
    INFO("genus " << genus);
    char name[32];  // snprintf, not "g" + to_string(): GCC 12 warns falsely (-Wrestrict) on that
    std::snprintf(name, sizeof name, "g%d.glb", genus);
    const auto path = folder / name;
    const Run gen =
        run_tool("generate --genus " + std::to_string(genus) + " --faces 3000 -o " + path.string());
    INFO(gen.err);
    REQUIRE(gen.exit_code == 0);
    const Run info = run_tool("info --json " + path.string());
    REQUIRE(info.exit_code == 0);
    const auto report = nlohmann::json::parse(info.out);
    std::vector<std::string> keys;
    for (const auto& item : report.items()) keys.push_back(item.key());
    std::sort(keys.begin(), keys.end());
    REQUIRE(keys == std::vector<std::string>{"bbox_max", "bbox_min", "boundary_loops", "closed", "components",
                                             "duplicate_faces", "faces", "genus", "holes",
                                             "inconsistent_edges", "manifold", "nonmanifold_edges",
                                             "nonmanifold_vertices", "orientable", "parts", "vertices"});
    REQUIRE(report["holes"].empty());
    REQUIRE(report["parts"].size() == 1);
    REQUIRE(report["parts"][0]["genus"] == genus);
    REQUIRE(report["genus"] == genus);
    REQUIRE(report["closed"] == true);
    REQUIRE(report["manifold"] == true);
    REQUIRE(report["components"] == 1);
    REQUIRE(report["faces"].get<int>() > 2500);
    REQUIRE(report["bbox_min"].size() == 3);
  }
  const Run text = run_tool("info " + (folder / "g3.glb").string());
  REQUIRE(text.exit_code == 0);
  REQUIRE_THAT(text.out, Catch::Contains("genus              3"));
}

TEST_CASE("info reports open meshes and refuses unreadable ones", "[cli]") {
  const auto folder = scratch_folder("cli-info");
  write_text(folder / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const Run open = run_tool("info --json " + (folder / "open.obj").string());
  REQUIRE(open.exit_code == 0);
  const auto report = nlohmann::json::parse(open.out);
  REQUIRE(report["closed"] == false);
  REQUIRE(report["boundary_loops"] == 1);
  REQUIRE(report["genus"] == 0);
  REQUIRE(report["holes"].size() == 1);
  REQUIRE(report["holes"][0]["edges"] == 3);
  REQUIRE(report["holes"][0]["vertices"] == 3);
  REQUIRE(report["holes"][0]["length"].get<double>() == Approx(2 + std::sqrt(2.0)));
  REQUIRE(report["holes"][0]["part"] == 0);

  write_text(folder / "nonmanifold.obj",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  const auto nm = nlohmann::json::parse(run_tool("info --json " + (folder / "nonmanifold.obj").string()).out);
  REQUIRE(nm["nonmanifold_edges"] == 1);
  REQUIRE(nm["genus"].is_null());
  REQUIRE(nm["manifold"] == false);

  for (const std::string bad : {"missing.obj", "empty.obj", "nan.obj"}) {
    if (bad == "empty.obj") write_text(folder / bad, "");
    if (bad == "nan.obj") write_text(folder / bad, "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const Run r = run_tool("info " + (folder / bad).string());
    INFO(r.err);
    REQUIRE(r.exit_code == 3);
    REQUIRE(r.out.empty());
    REQUIRE(lines(r.err) == 1);
    REQUIRE_THAT(r.err, Catch::Contains((folder / bad).string()));
  }
}

TEST_CASE("generate refuses bad options without writing", "[cli]") {
  const auto folder = scratch_folder("cli-bad-options");
  REQUIRE(run_tool("generate --genus 33 -o " + (folder / "x.obj").string()).exit_code == 2);
  REQUIRE(run_tool("generate --genus 2 -o " + (folder / "x.xyz").string()).exit_code == 2);
  REQUIRE(run_tool("generate --genus 2 --faces 10 -o " + (folder / "y.obj").string()).exit_code == 2);
  const Run no_folder =
      run_tool("generate --genus 1 --faces 2000 -o " + (folder / "nope" / "z.obj").string());
  REQUIRE(no_folder.exit_code == 1);
  REQUIRE(lines(no_folder.err) == 1);
  REQUIRE(std::filesystem::is_empty(folder));
}
