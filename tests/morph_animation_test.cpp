// The animated morph export (io/gltf_morph_animation_writer.h): files the Khronos glTF-Validator passes, that
// play back (through the file's own animation) exactly the keyframes written, byte for byte
// reproducible, refused when inconsistent, and readable by Assimp.
#include <catch2/catch.hpp>

#include <limits>
#include <optional>

#include <assimp/anim.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <nlohmann/json.hpp>

#include "errors.h"
#include "gltf_morph_animation_reader.h"
#include "gltf_morph_animation_writer.h"
#include "gltf_morph_target_writer.h"
#include "gltf_player.h"
#include "mesh_io.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// The morph's displacement: at weight 0 a part lies in the plane z = 0, at weight 1 it is
/// stretched along x and tilted (so normals morph too). One field for every part: shared edges
/// stay shared.
Eigen::Vector3d lifted(double x, double y) { return {1.1 * x, y, 1 + 0.25 * y}; }

/// A grid of nx x ny quads over [x0, x1] x [y0, y1] at z = 0, counter-clockwise seen from +z.
io::MorphPart grid_part(double x0, double x1, Index nx, double y0, double y1, Index ny) {
  io::MorphPart part;
  for (Index j = 0; j <= ny; ++j)
    for (Index i = 0; i <= nx; ++i) {
      const double x = x0 + (x1 - x0) * i / nx, y = y0 + (y1 - y0) * j / ny;
      const Eigen::Vector3d t = lifted(x, y);
      part.base.insert(part.base.end(), {x, y, 0});
      part.target.insert(part.target.end(), {t.x(), t.y(), t.z()});
    }
  auto id = [&](Index i, Index j) { return j * (nx + 1) + i; };
  for (Index j = 0; j < ny; ++j)
    for (Index i = 0; i < nx; ++i)
      part.triangles.insert(part.triangles.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j),
                                                   id(i + 1, j + 1), id(i, j + 1)});
  return part;
}

/// A plane of 3 x 3 quads that is whole at every keyframe, and beside it a strip that grows by one
/// quad per keyframe (clipped differently each time), over 2 seconds, weights k / 4.
io::MorphAnimation growing_strip() {
  io::MorphAnimation animation;
  animation.name = "grow";
  animation.fixed = grid_part(0, 3, 3, 0, 3, 3);
  animation.fixed.base_normals.assign(animation.fixed.base.size(), 0);  // given normals: +z
  for (std::size_t v = 0; v < animation.fixed.base.size() / 3; ++v)
    animation.fixed.base_normals[3 * v + 2] = 1;
  for (int k = 0; k < 5; ++k) {
    animation.parts.push_back(grid_part(3, 4, 1, 0, 0.5 * (k + 1), Index(k + 1)));
    animation.parts.back().first = animation.parts.back().last = std::size_t(k);
    animation.times.push_back(0.5 * k);
    animation.weights.push_back(k / 4.0);
  }
  // A vertex no triangle uses has no normal of its own: it must still get a unit one.
  io::MorphPart& part = animation.parts[3];
  part.base.insert(part.base.end(), {5, 5, 0});
  part.target.insert(part.target.end(), {5.5, 5, 2.25});
  return animation;
}

/// Checks that `played` is the fixed part followed by the parts shown at keyframe k (those with
/// triangles), at morph weight w, placed by `world`, within float precision.
void require_keyframe(const io::PlayedSurface& played, const io::MorphAnimation& animation, std::size_t k,
                      double w, const Eigen::Affine3d& world = Eigen::Affine3d::Identity()) {
  std::vector<double> positions;
  std::vector<Index> triangles;
  std::size_t nodes = 0;
  std::vector<const io::MorphPart*> shown = {&animation.fixed};
  for (const auto& part : animation.parts)
    if (part.first <= k && k <= part.last) shown.push_back(&part);
  for (const io::MorphPart* part : shown) {
    if (part->triangles.empty()) continue;
    const Index first = Index(positions.size() / 3);
    for (std::size_t v = 0; v < part->base.size() / 3; ++v) {
      const Eigen::Vector3d base(&part->base[3 * v]), target(&part->target[3 * v]);
      const Eigen::Vector3d p = world * (base + w * (target - base));
      positions.insert(positions.end(), {p.x(), p.y(), p.z()});
    }
    for (Index t : part->triangles) triangles.push_back(first + t);
    ++nodes;
  }
  CHECK(played.visible_nodes == nodes);
  REQUIRE(played.triangles == triangles);
  REQUIRE(played.positions.size() == positions.size());
  double error = 0;
  for (std::size_t i = 0; i < positions.size(); ++i)
    error = std::max(error, std::abs(played.positions[i] - positions[i]));
  CHECK(error <= 1e-6);
}

/// Plays the file at every keyframe, midway between keyframes, before the start and after the end.
void require_plays_back(const std::filesystem::path& file, const io::MorphAnimation& animation) {
  const auto& t = animation.times;
  const auto& w = animation.weights;
  const std::size_t n = t.size();
  for (std::size_t k = 0; k < n; ++k) {
    INFO(file.filename().string() << " at keyframe " << k);
    require_keyframe(io::play_gltf_animation(file, t[k]), animation, k, w[k]);
    if (k + 1 < n) {
      INFO("midway to the next keyframe: shown with the interpolated weight");
      require_keyframe(io::play_gltf_animation(file, 0.5 * (t[k] + t[k + 1])), animation, k,
                       0.5 * (w[k] + w[k + 1]));
    }
  }
  INFO("before the start and after the end, the first and last keyframes");
  require_keyframe(io::play_gltf_animation(file, t[0] - 1), animation, 0, w[0]);
  require_keyframe(io::play_gltf_animation(file, t[n - 1] + 10), animation, n - 1, w[n - 1]);
}

/// RFC 4648 base64, for data URIs written by hand.
std::string base64(const std::string& bytes) {
  static const char* const digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t group = 0;
    for (std::size_t k = 0; k < n; ++k)
      group |= std::uint32_t(static_cast<unsigned char>(bytes[i + k])) << (16 - 8 * k);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? digits[(group >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

}  // namespace

TEST_CASE("an animated morph is valid glTF that plays back every keyframe", "[morph_animation]") {
  const std::filesystem::path clients = GENUSMAP_CLIENTS;
  if (!std::filesystem::exists(clients / "node_modules" / "gltf-validator"))
    FAIL("the glTF-Validator is not installed: run scripts/clients.sh (scripts/test.sh does)");
  const auto folder = scratch_folder("morph-animation");
  const io::MorphAnimation animation = growing_strip();
  // A keyframe without triangles gets no node: at its time only the fixed part shows.
  io::MorphAnimation gap = animation;
  gap.parts[1] = io::MorphPart();
  gap.parts[1].first = gap.parts[1].last = 1;
  // No fixed part: every node is a keyframe.
  io::MorphAnimation no_fixed = animation;
  no_fixed.fixed = io::MorphPart();
  // Parts shown over runs of keyframes (1..3, and 0..4 = all of them) beside the single ones.
  io::MorphAnimation runs = animation;
  runs.parts.push_back(grid_part(0, 3, 1, 4, 5, 1));
  runs.parts.back().first = 1, runs.parts.back().last = 3;
  runs.parts.push_back(grid_part(0, 2, 2, 6, 3, 2));
  runs.parts.back().first = 0, runs.parts.back().last = 4;

  const std::vector<std::filesystem::path> files = {folder / "grow.glb", folder / "grow.gltf",
                                                    folder / "gap.glb", folder / "no-fixed.gltf",
                                                    folder / "runs.glb"};
  io::write_morph_animation_gltf(animation, files[0]);
  io::write_morph_animation_gltf(animation, files[1]);
  io::write_morph_animation_gltf(gap, files[2]);
  io::write_morph_animation_gltf(no_fixed, files[3]);
  io::write_morph_animation_gltf(runs, files[4]);
  const ToolRun run = validate_gltf(files);
  INFO(run.out);
  REQUIRE(run.exit_code == 0);
  for (const auto& f : files) CHECK_THAT(run.out, Catch::Contains(f.string() + ": 0 errors, 0 warnings"));
  CHECK_THAT(run.out, Catch::Contains("grow.glb: 0 errors, 0 warnings, 0 infos, morph targets"));

  require_plays_back(files[0], animation);
  require_plays_back(files[1], animation);
  require_plays_back(files[2], gap);
  require_plays_back(files[3], no_fixed);
  require_plays_back(files[4], runs);
}

TEST_CASE("an animated morph is written to the same bytes every time", "[morph_animation]") {
  const auto folder = scratch_folder("morph-animation-bytes");
  const io::MorphAnimation animation = growing_strip();
  for (const std::string ext : {".glb", ".gltf"}) {
    io::write_morph_animation_gltf(animation, folder / ("a" + ext));
    io::write_morph_animation_gltf(animation, folder / ("b" + ext));
    const std::string a = read_text(folder / ("a" + ext));
    CHECK(a.size() > 1000);
    CHECK(a == read_text(folder / ("b" + ext)));
  }
  // The .gltf is one self-contained file: its buffer is a data URI, no .bin beside it.
  const auto gltf = nlohmann::json::parse(read_text(folder / "a.gltf"));
  REQUIRE(gltf["buffers"].size() == 1);
  CHECK(gltf["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0) == 0);
  CHECK(gltf["asset"]["generator"] == "genusmap");
  CHECK(std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()) ==
        4);
}

TEST_CASE("an inconsistent animated morph is refused and nothing is written", "[morph_animation]") {
  const auto folder = scratch_folder("morph-animation-bad");
  const auto out = folder / "out.glb";
  auto refused = [&](const io::MorphAnimation& animation, const std::string& words,
                     const std::filesystem::path& path) {
    INFO(words);
    REQUIRE_THROWS_AS(io::write_morph_animation_gltf(animation, path), IoError);
    REQUIRE_THROWS_WITH(io::write_morph_animation_gltf(animation, path),
                        Catch::Contains(path.filename().string()) && Catch::Contains(words));
    CHECK(std::filesystem::is_empty(folder));
  };
  const io::MorphAnimation good = growing_strip();
  refused(good, "use .glb or .gltf", folder / "out.obj");
  refused(good, "use .glb or .gltf", folder / "out");

  io::MorphAnimation bad = good;
  bad.times.pop_back();
  refused(bad, "4 times but 5 weights", out);
  bad = good;
  bad.weights.push_back(1);
  refused(bad, "5 times but 6 weights", out);
  bad = good;
  bad.parts.clear(), bad.times.clear(), bad.weights.clear();
  refused(bad, "no keyframes", out);
  bad = good;
  bad.times[2] = bad.times[1];
  refused(bad, "strictly increasing", out);
  bad = good;
  bad.weights[1] = std::nan("");
  refused(bad, "[0, 1]", out);
  bad = good;
  bad.parts[2].target.pop_back();
  refused(bad, "keyframe_2: target positions do not match", out);
  bad = good;
  bad.fixed.base_normals.resize(6);
  refused(bad, "fixed: base normals do not match", out);
  bad = good;
  bad.parts[4].target_normals.resize(3);
  refused(bad, "keyframe_4: target normals do not match", out);
  bad = good;
  bad.parts[0].triangles.back() = 99;
  refused(bad, "keyframe_0: a triangle refers to vertex 99", out);
  bad = good;
  bad.fixed.triangles.pop_back();
  refused(bad, "fixed: triangle indices are not 3 per face", out);
  bad = good;
  bad.fixed.base[4] = std::numeric_limits<double>::infinity();
  refused(bad, "fixed: NaN or infinite", out);
  bad = good;
  bad.fixed = io::MorphPart();
  for (auto& part : bad.parts)
    part.triangles.clear(), part.base.clear(), part.target.clear(), part.base_normals.clear(),
        part.target_normals.clear();
  refused(bad, "no triangles", out);

  // An existing file is left as it was.
  write_text(out, "keep");
  bad = good;
  bad.times.pop_back();
  REQUIRE_THROWS_AS(io::write_morph_animation_gltf(bad, out), IoError);
  CHECK(read_text(out) == "keep");
}

TEST_CASE("Assimp imports an animated morph: every part with its morph target, and the animation",
          "[morph_animation]") {
  const auto folder = scratch_folder("morph-animation-assimp");
  const io::MorphAnimation animation = growing_strip();
  const auto glb = folder / "grow.glb";
  io::write_morph_animation_gltf(animation, glb);

  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(glb.string(), 0);
  INFO(importer.GetErrorString());
  REQUIRE(scene != nullptr);
  REQUIRE(scene->mNumMeshes == 1 + animation.parts.size());
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const io::MorphPart& part = m == 0 ? animation.fixed : animation.parts[m - 1];
    INFO("mesh " << m << " " << mesh->mName.C_Str());
    CHECK(mesh->mNumVertices == part.base.size() / 3);
    CHECK(mesh->mNumFaces == part.triangles.size() / 3);
    REQUIRE(mesh->mNumAnimMeshes == 1);
    const aiAnimMesh* target = mesh->mAnimMeshes[0];
    REQUIRE(target->mNumVertices == mesh->mNumVertices);
    REQUIRE(target->mVertices != nullptr);
    double error = 0;
    for (unsigned v = 0; v < mesh->mNumVertices; ++v)
      for (unsigned k = 0; k < 3; ++k)
        error = std::max(error, std::abs(target->mVertices[v][k] - part.target[3 * v + k]));
    CHECK(error <= 1e-6);
    CHECK(target->mNormals != nullptr);
  }
  REQUIRE(scene->mNumAnimations >= 1);
  const aiAnimation* clip = scene->mAnimations[0];
  CHECK(std::string(clip->mName.C_Str()) == "grow");
  CHECK(clip->mNumMorphMeshChannels == scene->mNumMeshes);
  // Keyframes 1..4 are shown by their scale channels (keyframe 0 too: it hides at 0.5 s).
  CHECK(clip->mNumChannels == animation.parts.size());
}

TEST_CASE("the player shows a file's rest pose and refuses what it cannot play", "[morph_animation]") {
  const auto folder = scratch_folder("morph-animation-player");
  // A morph target file without animation: the mesh's weight applies at every time.
  const Mesh octa = octahedron();
  std::vector<double> target;
  for (Index v = 0; v < octa.num_vertices(); ++v) {
    const Eigen::Vector3d p = 2 * octa.position(v) + Eigen::Vector3d(0, 0, 1);
    target.insert(target.end(), {p.x(), p.y(), p.z()});
  }
  io::write_morph_target_gltf(octa, target, folder / "octa.glb", "double", 0.25);
  for (double time : {0.0, 3.0}) {
    const io::PlayedSurface played = io::play_gltf_animation(folder / "octa.glb", time);
    CHECK(played.visible_nodes == 1);
    REQUIRE(played.triangles == std::vector<Index>(octa.triangles().begin(), octa.triangles().end()));
    REQUIRE(played.positions.size() == 3 * std::size_t(octa.num_vertices()));
    for (Index v = 0; v < octa.num_vertices(); ++v)
      for (int k = 0; k < 3; ++k)
        CHECK(played.positions[3 * v + k] ==
              Approx(0.75 * octa.position(v)[k] + 0.25 * target[3 * v + k]).margin(1e-6));
  }
  // A static mesh with loops: the LINE_STRIP primitives are no part of the surface.
  const std::vector<std::vector<Index>> loops = {{0, 1, 2, 3}};
  io::write_mesh(octa, folder / "loops.gltf", loops);
  const io::PlayedSurface loops_played = io::play_gltf_animation(folder / "loops.gltf", 1.0);
  CHECK(loops_played.visible_nodes == 1);
  CHECK(loops_played.triangles.size() == octa.triangles().size());

  // Without its animation, an animated morph shows its rest pose: keyframe 0 at the first weight
  // (the other keyframes are scaled to 0 at rest).
  const io::MorphAnimation animation = growing_strip();
  io::write_morph_animation_gltf(animation, folder / "grow.gltf");
  auto gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  gltf.erase("animations");
  write_text(folder / "rest.gltf", gltf.dump());
  require_keyframe(io::play_gltf_animation(folder / "rest.gltf", 1.5), animation, 0, animation.weights[0]);

  // Node transforms compose down the hierarchy: the parts under a translated, rotated parent.
  gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  const double half = std::sqrt(0.5);  // a quarter turn about z
  gltf["nodes"].push_back({{"name", "root"},
                           {"translation", {1, 2, 3}},
                           {"rotation", {0, 0, half, half}},
                           {"children", gltf["scenes"][0]["nodes"]}});
  gltf["scenes"][0]["nodes"] = {gltf["nodes"].size() - 1};
  write_text(folder / "moved.gltf", gltf.dump());
  const Eigen::Affine3d moved =
      Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ());
  require_keyframe(io::play_gltf_animation(folder / "moved.gltf", 1.25), animation, 2, 0.5 * (0.5 + 0.75),
                   moved);

  // CUBICSPLINE is refused, not misread.
  gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  gltf["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE";
  write_text(folder / "cubic.gltf", gltf.dump());
  REQUIRE_THROWS_WITH(io::play_gltf_animation(folder / "cubic.gltf", 0.3), Catch::Contains("CUBICSPLINE"));

  // Broken files give an IoError naming the file.
  io::write_morph_animation_gltf(animation, folder / "grow.glb");
  const std::string bytes = read_text(folder / "grow.glb");
  write_text(folder / "cut.glb", bytes.substr(0, bytes.size() / 2));
  REQUIRE_THROWS_AS(io::play_gltf_animation(folder / "cut.glb", 0), IoError);
  REQUIRE_THROWS_WITH(io::play_gltf_animation(folder / "cut.glb", 0), Catch::Contains("cut.glb"));
  gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  gltf["accessors"][0]["count"] = 100000;
  write_text(folder / "overrun.gltf", gltf.dump());
  REQUIRE_THROWS_AS(io::play_gltf_animation(folder / "overrun.gltf", 0), IoError);
  REQUIRE_THROWS_WITH(io::play_gltf_animation(folder / "missing.glb", 0), Catch::Contains("missing.glb"));
}

TEST_CASE("an animated morph reads back as written, in float precision", "[morph_animation]") {
  const auto folder = scratch_folder("morph-animation-reader");
  const io::MorphAnimation animation = growing_strip();
  for (const std::string ext : {".glb", ".gltf"}) {
    const auto file = folder / ("grow" + ext);
    io::write_morph_animation_gltf(animation, file);
    const std::optional<io::MorphAnimation> back = io::read_morph_animation_gltf(file);
    INFO(file.filename().string());
    REQUIRE(back);
    CHECK(back->name == "grow");
    REQUIRE(back->times.size() == animation.times.size());
    for (std::size_t k = 0; k < animation.times.size(); ++k) {
      CHECK(back->times[k] == double(float(animation.times[k])));
      CHECK(back->weights[k] == double(float(animation.weights[k])));
    }
    REQUIRE(back->parts.size() == animation.parts.size());
    std::vector<std::pair<const io::MorphPart*, const io::MorphPart*>> parts = {
        {&back->fixed, &animation.fixed}};
    for (std::size_t i = 0; i < animation.parts.size(); ++i)
      parts.emplace_back(&back->parts[i], &animation.parts[i]);
    for (const auto& [read, written] : parts) {
      CHECK(read->first == written->first);
      CHECK(read->last == written->last);
      CHECK(read->triangles == written->triangles);
      CHECK(read->base_normals.empty());
      CHECK(read->target_normals.empty());
      REQUIRE(read->base.size() == written->base.size());
      REQUIRE(read->target.size() == written->target.size());
      for (std::size_t c = 0; c < read->base.size(); ++c) {
        CHECK(read->base[c] == double(float(written->base[c])));
        CHECK(read->target[c] == Approx(written->target[c]).margin(1e-6));
      }
    }
  }
}

TEST_CASE("the morph reader returns nothing for a static glTF and refuses other layouts in one line",
          "[morph_animation]") {
  const auto folder = scratch_folder("morph-animation-reader-refusals");
  const Mesh octa = octahedron();
  io::write_mesh(octa, folder / "static.glb");
  CHECK_FALSE(io::read_morph_animation_gltf(folder / "static.glb"));

  auto refused = [&](const std::filesystem::path& file, const std::string& words) {
    INFO(file.filename().string());
    try {
      io::read_morph_animation_gltf(file);
      FAIL("read without an error");
    } catch (const IoError& e) {
      const std::string message = e.what();
      CHECK_THAT(message, Catch::StartsWith(file.string() + ": ") && Catch::Contains(words));
      CHECK(message.find('\n') == std::string::npos);
    }
  };
  // A mesh with a morph target but no animation is not genusmap's animated layout.
  std::vector<double> target(3 * std::size_t(octa.num_vertices()), 0.5);
  io::write_morph_target_gltf(octa, target, folder / "target.glb", "target");
  refused(folder / "target.glb", "not a genusmap morph animation (0 animations)");

  io::write_morph_animation_gltf(growing_strip(), folder / "grow.gltf");
  auto gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  gltf["nodes"][0]["translation"] = {1, 2, 3};
  write_text(folder / "moved.gltf", gltf.dump());
  refused(folder / "moved.gltf", "node 'fixed' is transformed");

  gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  gltf["nodes"][1]["name"] = "keyframe_9";
  write_text(folder / "renamed.gltf", gltf.dump());
  refused(folder / "renamed.gltf", "node 'keyframe_9' is no morph part");

  gltf = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  gltf["accessors"][0]["count"] = 100000;
  write_text(folder / "overrun.gltf", gltf.dump());
  refused(folder / "overrun.gltf", "invalid glTF: accessor 0 reaches outside its bufferView");

  // What the writer would refuse is refused on reading, as a defect of the file read (`genusmap
  // refine` writes what it reads): keyframe times that do not increase, weights outside [0, 1],
  // positions that are not finite. Each file has one accessor moved onto floats of its own.
  const auto grow = nlohmann::json::parse(read_text(folder / "grow.gltf"));
  auto with_floats = [&](const std::string& name, int accessor, std::vector<float> values) {
    const std::string bytes(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
    auto gltf = grow;
    REQUIRE(values.size() % gltf["accessors"][accessor]["count"].get<std::size_t>() == 0);
    gltf["buffers"].push_back(
        {{"byteLength", bytes.size()}, {"uri", "data:application/octet-stream;base64," + base64(bytes)}});
    gltf["bufferViews"].push_back({{"buffer", gltf["buffers"].size() - 1}, {"byteLength", bytes.size()}});
    gltf["accessors"][accessor]["bufferView"] = gltf["bufferViews"].size() - 1;
    gltf["accessors"][accessor].erase("byteOffset");
    write_text(folder / name, gltf.dump());
    return folder / name;
  };
  const int times = grow["animations"][0]["samplers"][0]["input"];
  const int weights = grow["animations"][0]["samplers"][0]["output"];
  const int positions = grow["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
  refused(with_floats("times.gltf", times, {0, 0.5f, 0.5f, 1.5f, 2}),
          "invalid glTF: animation keyframe times are not finite, non-negative and strictly increasing");
  refused(with_floats("weights.gltf", weights, {0, 0.25f, 2, 0.75f, 1}), "a morph weight outside [0, 1]");
  std::vector<float> nan_position(growing_strip().fixed.base.size(), 0.5f);
  nan_position[7] = std::numeric_limits<float>::quiet_NaN();
  refused(with_floats("nan.gltf", positions, nan_position),
          "invalid glTF: mesh 'fixed': NaN or infinite positions at weight 0 or 1");
  // The same files with honest floats read (the accessors moved are not what is refused).
  CHECK(io::read_morph_animation_gltf(with_floats("honest.gltf", times, {0, 0.5f, 1, 1.5f, 2})));

  write_text(folder / "empty.glb", "");
  refused(folder / "empty.glb", "the file is empty");
  refused(folder / "missing.glb", "no such file");
}
