// `genusmap map`: the cross-parameterization of two closed surfaces (seed s.5), its metamesh
// written as glTF with the target as a morph target, and a report of its quality.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "cross_parameterization.h"
#include "gltf_morph_animation_writer.h"
#include "gltf_morph_target_writer.h"
#include "input_attributes.h"
#include "mesh_parts.h"
#include "metamesh_quality.h"
#include "morph_scene.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

nlohmann::json input_json(const std::string& path, const gm::ParameterizedMesh& m, int genus,
                          std::size_t loops) {
  return nlohmann::json{{"file", path},
                        {"genus", genus},
                        {"vertices", m.input_vertices},
                        {"loops", loops},
                        {"prepared_vertices", m.mesh().num_vertices()},
                        {"prepared_faces", m.mesh().num_faces()},
                        {"silhouette_restricted_paths",
                         std::count(m.silhouette.restricted.begin(), m.silhouette.restricted.end(), true)}};
}

/// j["embeddings"], one entry per patch of both meshes, and j["flipped"].
void add_embeddings(const gm::CrossParameterization& map, nlohmann::json& j) {
  j["embeddings"] = nlohmann::json::array();
  std::size_t flipped = 0;
  for (const auto* m : {&map.source, &map.target})
    for (std::size_t p = 0; p < m->embedding.patches.size(); ++p) {
      const auto& e = m->embedding.patches[p];
      flipped += e.flipped;
      j["embeddings"].push_back({{"mesh", m == &map.source ? "source" : "target"},
                                 {"patch", p},
                                 {"faces", e.corner_uv.size() / 3},
                                 {"flipped", e.flipped},
                                 {"min_area", e.min_area}});
    }
  j["flipped"] = flipped;
}

/// j["landmarks"]: each landmark's image against its partner, both ways (exact up to rounding).
void add_landmarks(const gm::CrossParameterization& map, nlohmann::json& j) {
  j["landmarks"] = nlohmann::json::array();
  double landmark_error = 0;
  std::vector<std::pair<gm::LandmarkPair, bool>> all;
  for (const gm::LandmarkPair& pair : map.silhouette_landmarks) all.emplace_back(pair, true);
  for (const gm::LandmarkPair& pair : map.landmarks) all.emplace_back(pair, false);
  for (const auto& [pair, on_silhouette] : all) {
    const double forward = (gm::surface_position(map.target.mesh(), map.source_to_target[pair.source]) -
                            map.target.mesh().position(pair.target))
                               .norm();
    const double backward = (gm::surface_position(map.source.mesh(), map.target_to_source[pair.target]) -
                             map.source.mesh().position(pair.source))
                                .norm();
    landmark_error = std::max({landmark_error, forward, backward});
    j["landmarks"].push_back({{"src", pair.source},
                              {"dst", pair.target},
                              {"on_silhouette", on_silhouette},
                              {"forward_error", forward},
                              {"backward_error", backward}});
  }
  j["landmark_max_error"] = landmark_error;
}

/// j["distortion"] per patch and j["hausdorff"].
void add_quality(const gm::MetameshQuality& quality, nlohmann::json& j) {
  j["distortion"] = nlohmann::json::array();
  for (std::size_t p = 0; p < quality.patches.size(); ++p)
    j["distortion"].push_back({{"patch", p},
                               {"symmetric_dirichlet_mean", quality.patches[p].dirichlet_mean},
                               {"symmetric_dirichlet_max", quality.patches[p].dirichlet_max},
                               {"degenerate_faces", quality.patches[p].degenerate}});
  j["hausdorff"] = {{"target_to_metamesh", quality.target_to_metamesh},
                    {"metamesh_to_target", quality.metamesh_to_target},
                    {"max", std::max(quality.target_to_metamesh, quality.metamesh_to_target)},
                    {"source_distance", quality.source_distance}};
}

nlohmann::json map_seconds(const gm::CrossParameterization& map) {
  const auto& t = map.seconds;
  return {{"source_loops", t.source_loops},
          {"source_reduction", t.source_reduction},
          {"source_silhouette", t.source_silhouette},
          {"target_loops", t.target_loops},
          {"target_reduction", t.target_reduction},
          {"target_silhouette", t.target_silhouette},
          {"prepare", t.prepare},
          {"landmarks", t.landmarks},
          {"align", t.align},
          {"embedding", t.embedding},
          {"metamesh", t.metamesh},
          {"map", t.map},
          {"total", t.total}};
}

nlohmann::json map_report(const std::string& source_path, const std::string& target_path,
                          const gm::CrossParameterization& map, const gm::MetameshQuality& quality,
                          double check_seconds) {
  nlohmann::json j;
  j["source"] = input_json(source_path, map.source, map.source_genus, map.source_loops.size());
  j["target"] = input_json(target_path, map.target, map.target_genus, map.target_loops.size());
  j["source"]["holes"] = map.source_holes;
  j["target"]["holes"] = map.target_holes;
  const gm::Metamesh& meta = map.metamesh;
  j["metamesh"] = {{"vertices", meta.mesh.num_vertices()},
                   {"faces", meta.mesh.num_faces()},
                   {"refinement_passes", meta.refinement_passes},
                   {"converged", meta.converged},
                   {"max_correspondence_error", meta.max_error}};
  add_embeddings(map, j);
  add_landmarks(map, j);
  add_hole_pairing(map, j);
  j["merged_sides"] = map.merged_sides;
  j["tunnels"] = nlohmann::json::array();
  for (const gm::TunnelPair& tunnel : map.tunnels)
    j["tunnels"].push_back({{"src", tunnel.source}, {"dst", tunnel.target}});
  add_quality(quality, j);
  j["quality"] = quality_json(quality.start, quality.end, quality.metamesh_ratio, quality.composite);
  j["checks"] = {{"start_genus", quality.start.genus},
                 {"end_genus", quality.end.genus},
                 {"start_holes", quality.start.holes},
                 {"end_holes", quality.end.holes}};
  const gm::QualityLimits limits;
  add_check_verdict(gm::start_failures(quality.start, map.source_genus, limits, map.source_holes),
                    gm::end_failures(quality.end, map.target_genus, limits, map.target_holes), limits,
                    j["checks"]);
  j["seconds"] = map_seconds(map);
  j["seconds"]["checks"] = check_seconds;
  return j;
}

void print_map_text(const nlohmann::json& j) {
  for (const char* role : {"source", "target"}) {
    const auto& m = j[role];
    std::printf("%-9s %s: genus %d, %u vertices, %zu loops; prepared %u vertices, %u faces\n", role,
                m["file"].get<std::string>().c_str(), m["genus"].get<int>(), m["vertices"].get<unsigned>(),
                m["loops"].get<std::size_t>(), m["prepared_vertices"].get<unsigned>(),
                m["prepared_faces"].get<unsigned>());
  }
  print_alignment_text(j);
  print_hole_pairing_text(j);
  const auto& meta = j["metamesh"];
  std::printf("metamesh  %u vertices, %u faces, %d refinement passes%s\n", meta["vertices"].get<unsigned>(),
              meta["faces"].get<unsigned>(), meta["refinement_passes"].get<int>(),
              meta["converged"].get<bool>() ? "" : " (tolerance not reached)");
  for (const auto& e : j["embeddings"])
    std::printf("embedding %s patch %zu: %zu faces, %zu flipped\n", e["mesh"].get<std::string>().c_str(),
                e["patch"].get<std::size_t>(), e["faces"].get<std::size_t>(),
                e["flipped"].get<std::size_t>());
  for (const auto& d : j["distortion"])
    std::printf("distortion patch %zu: symmetric Dirichlet mean %.3f, max %.3g, %zu degenerate\n",
                d["patch"].get<std::size_t>(), d["symmetric_dirichlet_mean"].get<double>(),
                d["symmetric_dirichlet_max"].get<double>(), d["degenerate_faces"].get<std::size_t>());
  const auto& h = j["hausdorff"];
  std::printf(
      "hausdorff at t=1: %.4f%% of the target's diagonal (target->metamesh %.4f%%, metamesh->target "
      "%.4f%%)\n",
      100 * h["max"].get<double>(), 100 * h["target_to_metamesh"].get<double>(),
      100 * h["metamesh_to_target"].get<double>());
  const auto& c = j["checks"];
  std::printf("at t=0: %.2e of the source's diagonal from the source%s\n", h["source_distance"].get<double>(),
              c["start_ok"].get<bool>() ? "" : "  (CHECK FAILED)");
  std::printf("at t=1: genus %d%s\n", c["end_genus"].get<int>(),
              c["end_ok"].get<bool>() ? "" : "  (CHECK FAILED)");
  print_quality_text(j["quality"]);
  const auto& t = j["seconds"];
  std::printf(
      "seconds   %.3f total (prepare %.3f, embedding %.3f, metamesh %.3f, map %.3f); checks %.3f; command "
      "%.3f\n",
      t["total"].get<double>(), t["prepare"].get<double>(), t["embedding"].get<double>(),
      t["metamesh"].get<double>(), t["map"].get<double>(), t["checks"].get<double>(),
      t["command"].get<double>());
}

}  // namespace

CLI::App* add_map_command(CLI::App& app, MapCommand& command) {
  auto* map = app.add_subcommand("map", "Build the bijective map between two closed meshes and its metamesh");
  map->add_option("SRC", command.source, "Source mesh (closed, manifold, any genus)")->required();
  map->add_option("DST", command.target, "Target mesh (closed, manifold, any genus)")->required();
  map->add_option("-o,--output", command.out,
                  "Write the metamesh: glb or gltf, positions on SRC, one morph target onto DST");
  map->add_flag("--json", command.json, "Print the report as one JSON object");
  map->add_flag(
      "--embed-textures", command.embed_textures,
      "Put the inputs' texture images into the file (default: referenced by a path relative to it)");
  map->add_option("--landmarks", command.landmarks,
                  "Landmark file (JSON): vertex pairs the map takes exactly onto each other, and landmark "
                  "tunnels it maps loop to loop and keeps open");
  add_pair_orientation_options(map, command.src_up, command.src_view, command.dst_up, command.dst_view);
  add_align_option(map, command.align);
  map->add_option("--refine", command.refine_passes,
                  "Refinement passes at most (default 48; 0 keeps the source connectivity)")
      ->check(CLI::Range(0, 1000));
  map->add_option("--tolerance", command.tolerance,
                  "Refine until the metamesh at t=1 is this close to DST, as a fraction of its diagonal "
                  "(default 0.0025)")
      ->check(CLI::Range(1e-6, 1.0));
  map->footer(
      "Example:\n  genusmap map kitten.off torus.off -o kitten-torus.glb --json\n"
      "Both meshes are cut along their tunnel loops to genus 0, split by their silhouettes into a front and "
      "a\n"
      "back patch, and each patch is embedded bijectively in the unit disk; the metamesh is SRC refined "
      "until\n"
      "DST is resolved. The report lists flipped triangles per embedding (always 0), distortion per patch "
      "and\n"
      "of the composite map, the Hausdorff distance of the metamesh at t=1 to DST both ways, its folded area "
      "and\n"
      "sliver faces at both ends (faces off that end's scaffold) and its size over the larger input's.\n" +
      checks_help("metamesh file"));
  return map;
}

int run_map(const MapCommand& command, const GlobalOptions& global) {
  const auto command_start = std::chrono::steady_clock::now();
  gm::CrossParameterizationOptions options =
      pair_options(command.src_up, command.src_view, command.dst_up, command.dst_view);
  options.metamesh.max_passes = command.refine_passes;
  options.metamesh.tolerance = command.tolerance;
  if (!command.out.empty()) {
    const std::string ext = std::filesystem::path(command.out).extension().string();
    if (ext != ".glb" && ext != ".gltf")
      throw CommandError{kExitUsage, command.out + ": the metamesh is written as glTF: use .glb or .gltf"};
  }
  InputAttributes inputs;
  auto one_part = [](const std::string& path) {
    gm::io::ImportedMesh file = load_input(path);
    if (const gm::Index parts = gm::count_parts(file.mesh); parts > 1) {
      closed_parts(path, file);  // a part's own defect first
      throw CommandError{kExitInvalidInput,
                         gm::io::file_message(path, "has " + std::to_string(parts) +
                                                        " parts: map takes files of one part (morph pairs "
                                                        "the parts of two files)")};
    }
    return file;
  };
  const gm::Mesh source = closed_surface(command.source, one_part(command.source), &inputs.source, true);
  const gm::Mesh target = closed_surface(command.target, one_part(command.target), &inputs.target, true);
  load_landmarks(command.landmarks, source, target, options);
  const PairAlignment aligned = align_pair(command.align, source, target,
                                           !command.dst_up.empty() || !command.dst_view.empty(), options);
  const gm::CrossParameterization result =
      cross_parameterize_files(source, target, options, command.source, command.target, command.landmarks);
  const auto check_start = std::chrono::steady_clock::now();
  const gm::MetameshQuality quality = gm::measure_metamesh(result.metamesh, result.source, result.target);
  const double check_seconds = seconds_since(check_start);
  if (!command.out.empty() && inputs.any()) {
    // Both inputs' UVs, colours and materials on the metamesh, a vertex split per side of a seam.
    inputs.carry(result.metamesh);
    const gm::io::MorphPart part =
        gm::io::metamesh_part(result.metamesh, inputs.on_metamesh, inputs.target_charts.get());
    gm::io::write_metamesh_gltf(part, inputs.materials(command.embed_textures), command.out, "target");
  } else if (!command.out.empty()) {
    gm::io::write_morph_target_gltf(result.metamesh.mesh, result.metamesh.target, command.out, "target");
  }
  nlohmann::json report = map_report(command.source, command.target, result, quality, check_seconds);
  if (inputs.any()) report["attributes"] = inputs.json();  // inputs without any: the report as before
  if (aligned.alignment) report["alignment"] = alignment_json(aligned);  // --align none: as before
  report["seconds"]["command"] = seconds_since(command_start);  // reading, the map, the file, the checks
  if (command.json)
    std::cout << report.dump(2) << '\n';
  else if (!global.quiet)
    print_map_text(report);
  return check_exit_code("map", report);
}

}  // namespace genusmap::cli
