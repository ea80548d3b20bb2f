// `genusmap loops` as a user runs it: JSON report, and OBJ output checked independently by
// re-reading its faces and `l` lines and cutting along the loops.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "mesh_io.h"
#include "test_helpers.h"
#include "topology_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

using Run = ToolRun;

/// The faces and `l` lines of an OBJ written by `loops -o`, parsed here rather than by the
/// project's reader, so the check does not trust the code under test.
void parse_loop_obj(const std::string& text, Mesh& mesh, std::vector<std::vector<Index>>& loops) {
  std::vector<double> positions;
  std::vector<Index> triangles;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    if (kind == "v") {
      double x, y, z;
      words >> x >> y >> z;
      positions.insert(positions.end(), {x, y, z});
    } else if (kind == "f") {
      for (Index i, k = 0; k < 3 && (words >> i); ++k) triangles.push_back(i - 1);
    } else if (kind == "l") {
      std::vector<Index> loop;
      for (Index i; words >> i;) loop.push_back(i - 1);
      REQUIRE(loop.size() >= 4);
      REQUIRE(loop.front() == loop.back());  // closed by repeating the first index
      loop.pop_back();
      loops.push_back(loop);
    }
  }
  mesh = Mesh(positions, triangles);
  mesh.build_corner_table();
}

void require_loop_output(const std::filesystem::path& input, const std::filesystem::path& output, int genus) {
  const Run run = run_tool("loops --json " + input.string() + " -o " + output.string());
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const auto report = nlohmann::json::parse(run.out);
  REQUIRE(report["genus"] == genus);
  REQUIRE(report["minima"] == 1);
  REQUIRE(report["maxima"] == 1);
  REQUIRE(report["saddles"] == 2 * genus);
  REQUIRE(report["loops"].size() == std::size_t(genus));
  for (const auto& loop : report["loops"]) {
    REQUIRE(loop["vertices"].get<int>() >= 3);
    REQUIRE(loop["length"].get<double>() > 0);
    REQUIRE(loop["split_saddle"] != loop["merge_saddle"]);
  }
  Mesh mesh;
  std::vector<std::vector<Index>> loops;
  parse_loop_obj(read_text(output), mesh, loops);
  const std::string defect = loop_defect(mesh, loops, genus);
  INFO(defect);
  REQUIRE(defect.empty());
}

}  // namespace

TEST_CASE("genusmap loops on generated surfaces", "[cli][loops]") {
  const auto folder = scratch_folder("cli-loops");
  for (int genus : {0, 1, 3, 8}) {
    INFO("genus " << genus);
    char name[32];
    std::snprintf(name, sizeof name, "plate%d.obj", genus);
    const Run gen = run_tool("generate --genus " + std::to_string(genus) + " --faces 4000 -o " +
                             (folder / name).string());
    REQUIRE(gen.exit_code == 0);
    require_loop_output(folder / name, folder / "loops.obj", genus);
  }
  // Another orientation, and GLB output with the loops as line strips.
  const Run tilted = run_tool("loops --json --up 1,0.2,0 --view 0,0,-1 " + (folder / "plate3.obj").string() +
                              " -o " + (folder / "loops.glb").string());
  REQUIRE(tilted.exit_code == 0);
  REQUIRE(nlohmann::json::parse(tilted.out)["loops"].size() == 3);
  REQUIRE(std::filesystem::file_size(folder / "loops.glb") > 0);
}

TEST_CASE("genusmap loops --tunnel-orientation picks another homotopy type for one loop", "[cli][loops]") {
  const auto folder = scratch_folder("cli-loops-homotopy");
  REQUIRE(run_tool("generate --genus 3 --faces 4000 -o " + (folder / "plate3.obj").string()).exit_code == 0);
  const auto plain = nlohmann::json::parse(run_tool("loops --json " + (folder / "plate3.obj").string()).out);
  const std::string choice = " --tunnel-orientation 1:0,0,1:1,0,0";
  const Run chosen = run_tool("loops --json " + (folder / "plate3.obj").string() + choice + " -o " +
                              (folder / "loops.obj").string());
  INFO(chosen.err);
  REQUIRE(chosen.exit_code == 0);
  const auto report = nlohmann::json::parse(chosen.out);
  REQUIRE(report["loops"][0] == plain["loops"][0]);
  REQUIRE(report["loops"][2] == plain["loops"][2]);
  REQUIRE(report["loops"][1] != plain["loops"][1]);
  Mesh mesh;
  std::vector<std::vector<Index>> loops;
  parse_loop_obj(read_text(folder / "loops.obj"), mesh, loops);
  const std::string defect = loop_defect(mesh, loops, 3);
  INFO(defect);
  REQUIRE(defect.empty());
  REQUIRE(run_tool("loops " + (folder / "plate3.obj").string() + " --tunnel-orientation 7:0,0,1:1,0,0")
              .exit_code == 2);
  REQUIRE(run_tool("loops " + (folder / "plate3.obj").string() + " --tunnel-orientation 1:0,0,1").exit_code ==
          2);
}

TEST_CASE("genusmap loops on the shared meshes of genus > 0", "[cli][loops][suite]") {
  const auto folder = shared_meshes();
  if (folder.empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto out = scratch_folder("cli-loops-suite");
  for (auto [name, genus] : {std::pair{"torus-25v.obj", 1},
                             {"torus-100v.obj", 1},
                             {"torus-1600v.obj", 1},
                             {"torus-2304v.obj", 1},
                             {"kitten-750v.obj", 1},
                             {"skull-5k.obj", 2},
                             {"3holes.off", 3},
                             {"fertility.off", 4}}) {
    INFO(name);
    require_loop_output(folder / name, out / "loops.obj", genus);
  }
  // A choice whose loop would make the set dependent is refused, not written.
  const Run refused = run_tool("loops " + (folder / "fertility.off").string() +
                               " --tunnel-orientation 0:1,0,0:0,0,-1 -o " + (out / "refused.obj").string());
  REQUIRE(refused.exit_code == 1);
  REQUIRE_THAT(refused.err, Catch::Contains("not independent"));
  REQUIRE(!std::filesystem::exists(out / "refused.obj"));
}

TEST_CASE("genusmap loops refuses what is not one closed manifold surface", "[cli][loops]") {
  const auto folder = scratch_folder("cli-loops-bad");
  write_text(folder / "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const Run open = run_tool("loops " + (folder / "open.obj").string() + " -o " + (folder / "x.obj").string());
  REQUIRE(open.exit_code == 3);
  REQUIRE_THAT(open.err, Catch::Contains("open.obj") && Catch::Contains("not closed"));
  REQUIRE(std::count(open.err.begin(), open.err.end(), '\n') == 1);
  REQUIRE(!std::filesystem::exists(folder / "x.obj"));
  REQUIRE(run_tool("loops --up 0,0,1 --view 0,0,2 " + (folder / "open.obj").string()).exit_code == 2);
  const auto suite = shared_meshes();
  if (!suite.empty()) {
    for (const char* bad :
         {"bad/hand-open-boundary.obj", "bad/beetle-nonmanifold.obj", "bad/teapot-open-multicomponent.obj"}) {
      const Run r = run_tool("loops " + (suite / bad).string());
      INFO(bad << ": " << r.err);
      REQUIRE(r.exit_code == 3);
      REQUIRE_THAT(r.err, Catch::Contains(bad));
    }
  }
}
