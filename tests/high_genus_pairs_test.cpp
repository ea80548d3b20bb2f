// Surfaces of many tunnels onto the shared meshes of genus 0, 1 and 4: the morph's end checks (the
// ends' genus, t = 0 exactly the source, the end frame within 0.5% of the target both ways, at most
// 0.1% of its area folded and 1% slivers) pass, through the tool as a user runs it.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

TEST_CASE("generated genus-12 and genus-32 surfaces morph onto shared meshes of genus 0, 1 and 4",
          "[morph_cli][suite]") {
  if (shared_meshes().empty()) {
    WARN("skipped: ../shared/meshes is absent");
    return;
  }
  const auto folder = scratch_folder("high-genus");
  struct Source {
    int genus, faces;
  };
  struct Target {
    const char* file;
    int genus;
  };
  for (const Source s : {Source{12, 20000}, Source{32, 40000}}) {
    std::string name = "g";
    name += std::to_string(s.genus);
    name += ".obj";
    const auto src = folder / name;
    std::string generate = "generate --genus ";
    generate += std::to_string(s.genus);
    generate += " --faces ";
    generate += std::to_string(s.faces);
    generate += " -o ";
    generate += src.string();
    REQUIRE(run_tool(generate).exit_code == 0);
    for (const Target t : {Target{"spot.obj", 0}, Target{"torus-2304v.obj", 1}, Target{"fertility.off", 4}}) {
      INFO("genus " << s.genus << " -> " << t.file);
      const auto out = folder / "morph.glb", report = folder / "morph.json";
      const ToolRun run = run_tool("morph " + src.string() + " " + (shared_meshes() / t.file).string() +
                                   " --frames 3 -o " + out.string() + " --json " + report.string());
      INFO(run.err);
      CHECK(run.exit_code == 0);
      const auto j = nlohmann::json::parse(read_text(report));
      INFO(j["checks"].dump() << "\n" << j["quality"].dump());
      CHECK(j["checks"]["start_genus"] == s.genus);
      CHECK(j["checks"]["end_genus"] == t.genus);
      CHECK(j["checks"]["start_ok"] == true);
      CHECK(j["checks"]["end_ok"] == true);
      CHECK(j["quality"]["start_folded_area"] == 0.0);
      CHECK(j["quality"]["end_folded_area"].get<double>() <= 0.001);
      CHECK(j["quality"]["end_sliver_faces"].get<double>() <= 0.01);
    }
  }
}
