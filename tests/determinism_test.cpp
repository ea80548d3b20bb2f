// The same inputs and options give the same bytes, whatever the number of threads and run to run:
// build farms cache outputs by content and diff them.
#include <catch2/catch.hpp>

#include "test_helpers.h"

using namespace genusmap::test;

TEST_CASE("outputs are byte-identical on 1, 2 and 8 threads", "[determinism]") {
  const auto folder = scratch_folder("determinism");
  const auto src = folder / "g3.obj", dst = folder / "g1.obj";
  REQUIRE(run_tool("generate --genus 3 --faces 3000 -o " + src.string()).exit_code == 0);
  REQUIRE(run_tool("generate --genus 1 --faces 2500 -o " + dst.string()).exit_code == 0);
  std::string reference_glb, reference_frame, reference_map, reference_loops, reference_smooth,
      reference_sheet, reference_refined;
  for (const int threads : {1, 2, 8, 2}) {
    INFO(threads << " threads");
    const std::string t = "--threads " + std::to_string(threads) + " ";
    const auto glb = folder / ("morph-" + std::to_string(threads) + ".glb");
    const auto frames = folder / ("frames-" + std::to_string(threads));
    REQUIRE(
        wrote_outputs(run_tool(t + "morph " + src.string() + " " + dst.string() + " --frames 6 --quiet -o " +
                               glb.string() + " --frames-dir " + frames.string())));
    const auto map = folder / ("map-" + std::to_string(threads) + ".glb");
    REQUIRE(wrote_outputs(
        run_tool(t + "map " + src.string() + " " + dst.string() + " --quiet -o " + map.string())));
    const auto loops = folder / ("loops-" + std::to_string(threads) + ".obj");
    REQUIRE(run_tool(t + "loops " + src.string() + " -o " + loops.string()).exit_code == 0);
    // The refined morph with its contact sheet, and a static mesh refined.
    const auto smooth = folder / ("smooth-" + std::to_string(threads) + ".glb");
    const auto sheet = folder / ("sheet-" + std::to_string(threads) + ".png");
    REQUIRE(wrote_outputs(run_tool(t + "morph " + src.string() + " " + dst.string() +
                                   " --frames 6 --quiet --subdiv 1 -o " + smooth.string() + " --preview " +
                                   sheet.string())));
    const auto refined = folder / ("refined-" + std::to_string(threads) + ".ply");
    REQUIRE(
        run_tool(t + "refine " + src.string() + " --level 2 --scheme catmark --quiet -o " + refined.string())
            .exit_code == 0);
    const std::string bytes = read_text(glb), frame = read_text(frames / "frame_0003.obj");
    REQUIRE(!bytes.empty());
    REQUIRE(!frame.empty());
    if (reference_glb.empty()) {
      reference_glb = bytes, reference_frame = frame, reference_map = read_text(map),
      reference_loops = read_text(loops);
      reference_smooth = read_text(smooth), reference_sheet = read_text(sheet),
      reference_refined = read_text(refined);
    } else {
      CHECK(bytes == reference_glb);
      CHECK(frame == reference_frame);
      CHECK(read_text(map) == reference_map);
      CHECK(read_text(loops) == reference_loops);
      CHECK(read_text(smooth) == reference_smooth);
      CHECK(read_text(sheet) == reference_sheet);
      CHECK(read_text(refined) == reference_refined);
    }
  }
}
