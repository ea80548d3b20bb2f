// Inputs the fuzz targets (fuzz/) found or that once broke genusmap, replayed through the same code
// the targets run (fuzz/fuzz_inputs.h): fuzz/regressions/import-* through import, validation and
// the closed-surface gate, fuzz/regressions/loops-* through the loop search and its invariants.
// Each must leave every invariant intact; for the import inputs that crash Assimp itself, that means
// one error line naming the file.
#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>

#include "../fuzz/fuzz_inputs.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

// A path given by the build, not derived from __FILE__: a compiler cache may rewrite source paths
// relative to the build folder, and the tests run from another one.
std::filesystem::path regressions_folder() { return GENUSMAP_FUZZ_REGRESSIONS; }

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::vector<std::filesystem::path> saved_inputs(const std::string& prefix) {
  std::vector<std::filesystem::path> out;
  if (std::filesystem::is_directory(regressions_folder()))
    for (const auto& entry : std::filesystem::directory_iterator(regressions_folder()))
      if (entry.path().filename().string().rfind(prefix, 0) == 0) out.push_back(entry.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::uint8_t> with_extension(const char* ext, const std::string& file) {
  std::vector<std::uint8_t> out;
  for (std::size_t k = 0; k < fuzz::kImportExtensions.size(); ++k)
    if (std::string(fuzz::kImportExtensions[k]) == ext) out.push_back(std::uint8_t(k));
  REQUIRE(out.size() == 1);
  out.insert(out.end(), file.begin(), file.end());
  return out;
}

}  // namespace

TEST_CASE("saved fuzz inputs keep the import invariants", "[fuzz]") {
  const auto folder = scratch_folder("fuzz-import");
  const auto inputs = saved_inputs("import-");
  REQUIRE(!inputs.empty());
  for (const auto& input : inputs) {
    INFO(input.filename().string());
    CHECK(fuzz::import_one(read_bytes(input), folder) == "");
  }
}

TEST_CASE("saved fuzz inputs keep the loop invariants", "[fuzz]") {
  const auto folder = scratch_folder("fuzz-loops");
  const auto inputs = saved_inputs("loops-");
  REQUIRE(!inputs.empty());
  for (const auto& input : inputs) {
    INFO(input.filename().string());
    CHECK(fuzz::loops_one(read_bytes(input), folder) == "");
  }
}

TEST_CASE("the fuzz targets' own decoders: every shape decodes to a closed surface", "[fuzz]") {
  // Without edits, each shape byte gives a mesh the loop search accepts, so the fuzzer starts from
  // valid surfaces and its edits explore from there.
  const auto folder = scratch_folder("fuzz-shapes");
  for (const std::vector<std::uint8_t>& input :
       {std::vector<std::uint8_t>{0, 1, 0, 1}, {1, 4, 2, 1}, {2, 0, 0, 1}, {2, 2, 0, 0}}) {
    fuzz::LoopInput decoded = fuzz::decode_loop_input(input);
    const fuzz::ClosedSurface surface = fuzz::prepare_closed_surface(decoded.mesh);
    INFO("shape " << int(input[0]));
    CHECK(surface.defect.empty());
    CHECK(surface.broken.empty());
    CHECK(surface.genus == (input[0] == 0 ? 0 : input[0] == 1 ? 1 : 1 + input[1] % 3));
    CHECK(fuzz::loops_one(input, folder) == "");
  }
}

TEST_CASE("a PLY header that sends Assimp's parser past its buffer is refused in one line", "[fuzz]") {
  // The first crash fuzz_import found: a binary PLY whose format line is cut short. Assimp's parser
  // then reads beyond the file and dies; genusmap refuses the header before Assimp sees it.
  const auto folder = scratch_folder("fuzz-ply-header");
  const std::string file = "ply\nformat binary_little_e\xc6\xc2\xbe" + std::string(40, '\0') +
                           "\x02"
                           "eK?";
  CHECK(fuzz::import_one(with_extension("ply", file), folder) == "");
  write_text(folder / "cut.ply", file);
  REQUIRE_THROWS_WITH(io::read_mesh(folder / "cut.ply"),
                      Catch::Contains("cut.ply: corrupt: unknown PLY format"));
}

TEST_CASE("a torus whose only saddle is 2-fold is refused, not given fewer loops than its genus", "[fuzz]") {
  // Found by fuzz_loops: a 3 x 3 torus with most vertices moved onto one another, seen from an odd
  // direction. Its fair Morse function has one minimum, one maximum and a single 2-fold saddle that
  // splits and merges the level set at once, so the Reeb graph is a path without the tunnel's
  // cycle. The loop search used to return 0 loops for genus 1; it now says why it cannot work.
  const auto input = read_bytes(regressions_folder() / "loops-monkey-saddle-torus");
  REQUIRE(!input.empty());
  fuzz::LoopInput decoded = fuzz::decode_loop_input(input);
  REQUIRE(decoded.valid_orientation);
  const fuzz::ClosedSurface surface = fuzz::prepare_closed_surface(decoded.mesh);
  REQUIRE(surface.defect.empty());
  REQUIRE(surface.genus == 1);
  REQUIRE_THROWS_AS(find_tunnel_loops(surface.mesh, decoded.orientation), TopologyError);
  REQUIRE_THROWS_WITH(
      find_tunnel_loops(surface.mesh, decoded.orientation),
      Catch::Contains("0 cycles on a surface of genus 1") && Catch::Contains("2-fold saddle"));
}

TEST_CASE("a mesh file Assimp would crash or hang on is refused in one line", "[fuzz]") {
  // fuzz/regressions/import-assimp-* crash Assimp 5.2.5 itself when it reads them in-process, or
  // keep it allocating and reading for minutes (an OFF without its keyword declaring 10^8 vertices).
  const auto folder = scratch_folder("fuzz-assimp");
  for (const auto& input : saved_inputs("import-assimp-")) {
    INFO(input.filename().string());
    const auto bytes = read_bytes(input);
    const std::string ext = fuzz::kImportExtensions[bytes.at(0) % fuzz::kImportExtensions.size()];
    const auto file = folder / ("crash." + ext);
    write_text(file, std::string(bytes.begin() + 1, bytes.end()));
    try {
      io::read_mesh(file);
      FAIL("read without an error");
    } catch (const IoError& e) {
      const std::string message = e.what();
      CHECK_THAT(message, Catch::StartsWith(file.string() + ": corrupt: ") ||
                              Catch::StartsWith(file.string() + ": truncated: "));
      CHECK(message.find('\n') == std::string::npos);
    }
  }
}
