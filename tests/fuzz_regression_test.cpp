// Inputs the fuzz targets (fuzz/) found or that once broke genusmap, replayed through the same code
// the targets run (fuzz/fuzz_inputs.h): fuzz/regressions/import-* through import, validation and
// the closed-surface gate, fuzz/regressions/loops-* through the loop search and its invariants,
// landmark_file-* through the landmark file reader, morph_gltf-* through `genusmap refine`'s path.
// Each must leave every invariant intact; for the import inputs that crash Assimp itself, that means
// one error line naming the file.
#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>

#include "../fuzz/fuzz_inputs.h"
#include "fixtures.h"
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

TEST_CASE("saved fuzz inputs keep the landmark file and morph glTF invariants", "[fuzz]") {
  const auto folder = scratch_folder("fuzz-landmarks-morphs");
  REQUIRE(!saved_inputs("landmark_file-").empty());
  for (const auto& input : saved_inputs("landmark_file-")) {
    INFO(input.filename().string());
    CHECK(fuzz::landmark_file_one(read_bytes(input), folder) == "");
  }
  for (const auto& input : saved_inputs("morph_gltf-")) {
    INFO(input.filename().string());
    CHECK(fuzz::morph_gltf_one(read_bytes(input), folder) == "");
  }
}

TEST_CASE("the landmark file and morph glTF targets take what genusmap reads and writes", "[fuzz]") {
  // The targets' own checks hold on honest inputs: a landmark file with every kind of entry, and an
  // animated morph as genusmap writes it, in both encodings, through read, refine, write, read.
  const auto folder = scratch_folder("fuzz-honest");
  CHECK(fuzz::landmark_mesh(1).num_vertices() == 42);
  const std::string landmarks =
      R"({"vertices": [{"src": 0, "dst": 41}, {"src": [0.1, 0.5, 0.2], "dst": [1, 0, 0], "on_silhouette": true}],)"
      R"( "tunnels": [{"src": 0, "dst": [0, 1, 0], "src_corners": [[0, 0, 0], [1, 1, 1]],)"
      R"( "dst_corners": [[1, 0, 0], [0, 1, 0]]}], "silhouette": true})";
  CHECK(fuzz::landmark_file_one(std::vector<std::uint8_t>(landmarks.begin(), landmarks.end()), folder) == "");
  const std::string out_of_range = R"({"vertices": [{"src": 4, "dst": 0}]})";
  CHECK(fuzz::landmark_file_one(std::vector<std::uint8_t>(out_of_range.begin(), out_of_range.end()),
                                folder) == "");

  const Mesh octa = octahedron();
  io::MorphAnimation animation;
  animation.times = {0, 1};
  animation.weights = {0, 1};
  for (Index f = 0; f < octa.num_faces(); ++f) {
    io::MorphPart& part = f < 4 ? animation.fixed : animation.parts.emplace_back();
    const Index first = Index(part.base.size() / 3);
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d p = octa.position(octa.vertex(3 * f + c));
      part.base.insert(part.base.end(), {p.x(), p.y(), p.z()});
      part.target.insert(part.target.end(), {2 * p.x(), 2 * p.y(), 2 * p.z()});
      part.triangles.push_back(first + Index(c));
    }
    part.first = f % 2;
    part.last = 1;
  }
  for (const char* ext : {".glb", ".gltf"}) {
    const auto file = folder / (std::string("octa") + ext);
    io::write_morph_animation_gltf(animation, file);
    INFO(file.filename().string());
    CHECK(fuzz::morph_gltf_one(read_bytes(file), folder) == "");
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

TEST_CASE("a landmark file with a number beyond double's range is refused in one line", "[fuzz]") {
  // Found by fuzz_landmark_file: JSON's parser refuses -1e318 with an out_of_range exception, not
  // a parse_error, and the reader let it escape instead of naming the file.
  const auto folder = scratch_folder("fuzz-landmark-overflow");
  const auto input = read_bytes(regressions_folder() / "landmark_file-number-overflow");
  REQUIRE(!input.empty());
  write_text(folder / "overflow.json", std::string(input.begin(), input.end()));
  REQUIRE_THROWS_AS(io::read_landmark_file(folder / "overflow.json"), IoError);
  REQUIRE_THROWS_WITH(io::read_landmark_file(folder / "overflow.json"),
                      Catch::StartsWith((folder / "overflow.json").string() + ": not valid JSON: ") &&
                          Catch::Contains("number overflow"));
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
