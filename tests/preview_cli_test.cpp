// `genusmap morph --preview SHEET.png` as a user runs it: a PNG contact sheet whose tiles show the
// morph from SRC to DST (SRC's two holes in the first tile, DST's one in the last), from the batch
// manifest too; a wrong extension is refused before anything is written.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include "test_helpers.h"

using namespace genusmap::test;

namespace {

struct Png {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

Png read_png(const std::filesystem::path& path) {
  Png png;
  int channels = 0;
  unsigned char* data = stbi_load(path.string().c_str(), &png.width, &png.height, &channels, 3);
  REQUIRE(data != nullptr);
  png.rgb.assign(data, data + std::size_t(png.width) * png.height * 3);
  stbi_image_free(data);
  return png;
}

/// A tile's pixels as background (the colour of its top-left corner) or not.
std::vector<char> background_mask(const Png& png, int tile, int column, int row) {
  std::vector<char> mask(std::size_t(tile) * tile);
  const auto at = [&](int i, int j) {
    return &png.rgb[3 * (std::size_t(row * tile + j) * png.width + column * tile + i)];
  };
  const std::uint8_t* corner = at(2, 2);
  for (int j = 0; j < tile; ++j)
    for (int i = 0; i < tile; ++i) {
      const std::uint8_t* p = at(i, j);
      mask[std::size_t(j) * tile + i] =
          std::abs(p[0] - corner[0]) + std::abs(p[1] - corner[1]) + std::abs(p[2] - corner[2]) < 12;
    }
  return mask;
}

/// Regions of background that do not touch the tile's border (4-connected): the holes one sees
/// through a surface.
int enclosed_regions(const std::vector<char>& background, int tile) {
  std::vector<int> label(background.size(), -1);
  int enclosed = 0;
  for (std::size_t start = 0; start < background.size(); ++start) {
    if (!background[start] || label[start] >= 0) continue;
    bool touches_border = false;
    std::size_t size = 0;
    std::vector<std::size_t> stack{start};
    label[start] = 1;
    while (!stack.empty()) {
      const std::size_t p = stack.back();
      stack.pop_back();
      ++size;
      const int i = int(p % tile), j = int(p / tile);
      if (i == 0 || j == 0 || i == tile - 1 || j == tile - 1) touches_border = true;
      const int di[] = {1, -1, 0, 0}, dj[] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int a = i + di[k], b = j + dj[k];
        if (a < 0 || b < 0 || a >= tile || b >= tile) continue;
        const std::size_t q = std::size_t(b) * tile + a;
        if (background[q] && label[q] < 0) label[q] = 1, stack.push_back(q);
      }
    }
    if (!touches_border && size > 20) ++enclosed;  // a few stray pixels at a rim are no hole
  }
  return enclosed;
}

double foreground_fraction(const std::vector<char>& background) {
  return 1.0 - double(std::count(background.begin(), background.end(), 1)) / double(background.size());
}

}  // namespace

TEST_CASE("morph --preview writes a contact sheet from SRC's holes to DST's", "[preview_cli]") {
  const auto folder = scratch_folder("preview-cli");
  const auto src = folder / "g2.obj", dst = folder / "g1.obj", sheet = folder / "sheet.png";
  REQUIRE(run_tool(std::string("generate --genus 2 --faces 3000 -o ") += src.string()).exit_code == 0);
  REQUIRE(run_tool(std::string("generate --genus 1 --faces 2500 -o ") += dst.string()).exit_code == 0);
  std::string arguments = "morph ";
  for (const std::string& w :
       {src.string(), dst.string(), std::string("-o"), (folder / "m.glb").string(),
        std::string("--frames 12 --preview"), sheet.string(), std::string("--json -")}) {
    arguments += w;
    arguments += ' ';
  }
  const ToolRun run = run_tool(arguments);
  INFO(run.err);
  REQUIRE(wrote_outputs(run));
  const auto report = nlohmann::json::parse(run.out);
  CHECK(report["preview"]["bytes"].get<std::uintmax_t>() == std::filesystem::file_size(sheet));

  const Png png = read_png(sheet);
  const int tile = 256;
  REQUIRE(png.width == 3 * tile);  // 6 keyframes: 3 columns, 2 rows
  REQUIRE(png.height == 2 * tile);
  for (int k = 0; k < 6; ++k) {
    INFO("tile " << k);
    CHECK(foreground_fraction(background_mask(png, tile, k % 3, k / 3)) > 0.2);
  }
  // Seen along -z as SRC is oriented: SRC's two holes at the start, DST's one at the end.
  CHECK(enclosed_regions(background_mask(png, tile, 0, 0), tile) == 2);
  CHECK(enclosed_regions(background_mask(png, tile, 2, 1), tile) == 1);

  // Fewer frames: one row. The same bytes on one thread.
  const auto three = folder / "three.png", three_one_thread = folder / "three-1.png";
  // Appended piece by piece: `"literal" + std::string` trips a false -Wrestrict in GCC 12.
  std::string base = "morph ";
  base += src.string();
  base += ' ';
  base += dst.string();
  base += " --frames 12 --preview-frames 3 -o ";
  REQUIRE(wrote_outputs(run_tool(base + (folder / "m3.glb").string() + " --preview " + three.string())));
  REQUIRE(wrote_outputs(run_tool(std::string("--threads 1 ") + base + (folder / "m3-1.glb").string() +
                                 " --preview " + three_one_thread.string())));
  const Png row = read_png(three);
  CHECK(row.width == 3 * tile);
  CHECK(row.height == tile);
  CHECK(read_text(three) == read_text(three_one_thread));

  // A batch job takes the key, relative to the manifest.
  write_text(folder / "farm.json",
             R"({"jobs":[{"src":"g2.obj","dst":"g1.obj","out":"b.glb","frames":12,"preview":"b.png"}]})");
  REQUIRE(batch_wrote_outputs(run_tool(std::string("batch ") += (folder / "farm.json").string())));
  CHECK(read_text(folder / "b.png") == read_text(sheet));

  // A preview that is not PNG is refused before any output.
  const ToolRun bad =
      run_tool(base + (folder / "bad.glb").string() + " --preview " + (folder / "sheet.jpg").string());
  CHECK(bad.exit_code == 2);
  CHECK_THAT(bad.err, Catch::Contains(".png"));
  CHECK(!std::filesystem::exists(folder / "bad.glb"));
  CHECK(!std::filesystem::exists(folder / "sheet.jpg"));
}
