// genusmap: command-line tool. Exit codes: 0 ok, 1 failed, 2 usage error, 3 invalid input.
#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <unistd.h>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cross_parameterization.h"
#include "errors.h"
#include "jacobi_loops.h"
#include "landmark_file.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morph.h"
#include "morph_animation.h"
#include "morph_export.h"
#include "morph_refine.h"
#include "morph_scene.h"
#include "orientation.h"
#include "preview.h"
#include "procedural.h"
#include "subdivision.h"
#include "weld.h"

namespace gm = genusmap;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInvalidInput = 3;

/// An error that already knows its exit code.
struct CommandError {
  int code;
  std::string message;
};

gm::io::ImportedMesh load_input(const std::string& path) {
  try {
    return gm::io::read_mesh(path);
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
}

/// A closed, manifold, single-component surface ready for the pipeline: faces consistently
/// oriented, unreferenced vertices dropped, corner table built. Anything else is refused with one
/// line naming the file and the defect.
gm::Mesh load_closed_surface(const std::string& path) {
  gm::Mesh mesh = load_input(path).mesh;
  gm::TopologyReport report = gm::validate_mesh(mesh);
  if (report.orientable && report.inconsistent_edges && report.manifold() && report.closed()) {
    gm::orient_consistently(mesh);
    report = gm::validate_mesh(mesh);
  }
  if (const std::string defect = gm::closed_surface_defect(report); !defect.empty())
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, defect)};
  if (report.unreferenced_vertices) {
    std::vector<double> positions;
    for (gm::Index v = 0; v < mesh.num_vertices(); ++v)
      positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
    std::vector<gm::Index> triangles(mesh.triangles().begin(), mesh.triangles().end());
    gm::remove_unreferenced_vertices(positions, triangles);
    mesh = gm::Mesh(positions, triangles);
  }
  mesh.build_corner_table();
  return mesh;
}

/// The cross-parameterization of two loaded inputs; an input too degenerate for the loop search is
/// refused as invalid input, in one line naming its file, and landmarks that cannot be honoured in
/// one line naming the landmark file.
gm::CrossParameterization cross_parameterize_files(const gm::Mesh& source, const gm::Mesh& target,
                                                   const gm::CrossParameterizationOptions& options,
                                                   const std::string& source_path,
                                                   const std::string& target_path,
                                                   const std::string& landmarks_path) {
  try {
    return gm::cross_parameterize(source, target, options);
  } catch (const gm::InputGeometryError& e) {
    throw CommandError{kExitInvalidInput,
                       gm::io::file_message(e.input() == 0 ? source_path : target_path, e.defect())};
  } catch (const gm::LandmarkError& e) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(landmarks_path, e.what())};
  }
}

/// The landmark pairs and tunnels of a landmark file ("" for none) on the two loaded meshes, into
/// `options`.
void load_landmarks(const std::string& path, const gm::Mesh& source, const gm::Mesh& target,
                    gm::CrossParameterizationOptions& options) {
  if (path.empty()) return;
  try {
    const gm::io::LandmarkFile file = gm::io::read_landmark_file(path);
    const std::vector<gm::LandmarkPair> pairs = gm::io::resolve_landmarks(file, source, target);
    for (std::size_t k = 0; k < pairs.size(); ++k)
      (file.on_silhouette[k] ? options.silhouette_landmarks : options.landmarks).push_back(pairs[k]);
    options.tunnels = file.tunnels;
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
}

/// --up / --view values: "X,Y,Z". Empty for the default.
Eigen::Vector3d parse_direction(const std::string& option, const std::string& text,
                                const Eigen::Vector3d& fallback) {
  if (text.empty()) return fallback;
  Eigen::Vector3d d;
  std::istringstream in(text);
  char comma1 = 0, comma2 = 0;
  std::string rest;
  if (!(in >> d[0] >> comma1 >> d[1] >> comma2 >> d[2]) || comma1 != ',' || comma2 != ',' || (in >> rest))
    throw CommandError{kExitUsage, option + ": expected three numbers X,Y,Z, got '" + text + "'"};
  return d;
}

gm::Orientation orientation_from(const std::string& up, const std::string& view,
                                 const std::string& prefix = "") {
  const Eigen::Vector3d u = parse_direction("--" + prefix + "up", up, Eigen::Vector3d::UnitY());
  const Eigen::Vector3d w = parse_direction("--" + prefix + "view", view, -Eigen::Vector3d::UnitZ());
  try {
    return gm::Orientation::from_up_view(u, w);
  } catch (const gm::InvalidInput& e) {
    std::string message = "--" + prefix;
    message += "up/--" + prefix;
    message += "view: ";
    message += e.what();
    throw CommandError{kExitUsage, message};
  }
}

/// Both meshes' orientations from --src-up/--src-view/--dst-up/--dst-view.
gm::CrossParameterizationOptions pair_options(const std::string& src_up, const std::string& src_view,
                                              const std::string& dst_up, const std::string& dst_view) {
  gm::CrossParameterizationOptions options;
  options.source_orientation = orientation_from(src_up, src_view, "src-");
  options.target_orientation = orientation_from(dst_up, dst_view, "dst-");
  return options;
}

void add_pair_orientation_options(CLI::App* command, std::string& src_up, std::string& src_view,
                                  std::string& dst_up, std::string& dst_view) {
  command->add_option("--src-up", src_up, "Source screen up X,Y,Z (default 0,1,0)");
  command->add_option("--src-view", src_view, "Source viewing direction X,Y,Z (default 0,0,-1)");
  command->add_option("--dst-up", dst_up, "Target screen up X,Y,Z (default 0,1,0)");
  command->add_option("--dst-view", dst_view, "Target viewing direction X,Y,Z (default 0,0,-1)");
}

void add_orientation_options(CLI::App* command, std::string& up, std::string& view) {
  command->add_option("--up", up, "Screen up direction X,Y,Z (default 0,1,0)");
  command->add_option("--view", view, "Viewing direction X,Y,Z (default 0,0,-1)");
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void check_output_extension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (!gm::io::plugins().writer_for(ext)) {
    std::string known;
    for (const auto& e : gm::io::plugins().writer_extensions()) known += (known.empty() ? "" : ", ") + e;
    throw CommandError{kExitUsage, path + ": unknown output format '" + ext + "' (writable: " + known + ")"};
  }
}

nlohmann::json info_json(const gm::TopologyReport& r) {
  nlohmann::json j;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["components"] = r.components;
  j["boundary_loops"] = r.boundary_loops;
  j["nonmanifold_edges"] = r.nonmanifold_edges;
  j["nonmanifold_vertices"] = r.nonmanifold_vertices;
  j["duplicate_faces"] = r.duplicate_faces;
  j["closed"] = r.closed();
  j["manifold"] = r.manifold();
  j["genus"] = r.genus ? nlohmann::json(*r.genus) : nlohmann::json(nullptr);
  j["bbox_min"] = r.bbox_min;
  j["bbox_max"] = r.bbox_max;
  return j;
}

void print_info_text(const std::string& path, const gm::io::ImportedMesh& in, const gm::TopologyReport& r) {
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::printf("file               %s\n", path.c_str());
  std::printf("vertices           %u\n", r.vertices);
  std::printf("faces              %u\n", r.faces);
  std::printf("edges              %u\n", r.edges);
  std::printf("components         %u\n", r.components);
  std::printf("boundary loops     %u (%u boundary edges)\n", r.boundary_loops, r.boundary_edges);
  std::printf("non-manifold       %u edges, %u vertices\n", r.nonmanifold_edges, r.nonmanifold_vertices);
  if (r.duplicate_faces) std::printf("duplicate faces    %u\n", r.duplicate_faces);
  if (!r.orientable)
    std::printf("orientation        not orientable\n");
  else if (r.inconsistent_edges)
    std::printf("orientation        %u edges with inconsistently oriented faces\n", r.inconsistent_edges);
  else
    std::printf("orientation        consistent\n");
  std::printf("degenerate faces   %u repeat a vertex, %u have zero area\n", r.degenerate_faces,
              r.zero_area_faces);
  std::printf("unreferenced       %u vertices\n", r.unreferenced_vertices);
  std::printf("welded on import   %u vertices at exactly the same position\n", in.welded_vertices);
  std::printf("euler              %lld\n", r.euler_characteristic);
  if (r.genus)
    std::printf("genus              %d\n", *r.genus);
  else
    std::printf("genus              undefined (non-manifold or non-orientable)\n");
  std::printf("closed             %s\n", yes(r.closed()));
  std::printf("manifold           %s\n", yes(r.manifold()));
  std::printf("bbox               [%g, %g, %g] .. [%g, %g, %g]\n", r.bbox_min[0], r.bbox_min[1],
              r.bbox_min[2], r.bbox_max[0], r.bbox_max[1], r.bbox_max[2]);
}

nlohmann::json map_report(const std::string& source_path, const std::string& target_path,
                          const gm::CrossParameterization& map, const gm::MetameshQuality& quality) {
  nlohmann::json j;
  auto input = [](const std::string& path, const gm::ParameterizedMesh& m, int genus, std::size_t loops) {
    return nlohmann::json{{"file", path},
                          {"genus", genus},
                          {"vertices", m.input_vertices},
                          {"loops", loops},
                          {"prepared_vertices", m.mesh().num_vertices()},
                          {"prepared_faces", m.mesh().num_faces()},
                          {"silhouette_restricted_paths",
                           std::count(m.silhouette.restricted.begin(), m.silhouette.restricted.end(), true)}};
  };
  j["source"] = input(source_path, map.source, map.source_genus, map.source_loops.size());
  j["target"] = input(target_path, map.target, map.target_genus, map.target_loops.size());
  const gm::Metamesh& meta = map.metamesh;
  j["metamesh"] = {{"vertices", meta.mesh.num_vertices()},
                   {"faces", meta.mesh.num_faces()},
                   {"refinement_passes", meta.refinement_passes},
                   {"converged", meta.converged},
                   {"max_correspondence_error", meta.max_error}};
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
  // Each landmark's image against its partner, both ways (exact up to rounding).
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
  j["merged_sides"] = map.merged_sides;
  j["tunnels"] = nlohmann::json::array();
  for (const gm::TunnelPair& tunnel : map.tunnels)
    j["tunnels"].push_back({{"src", tunnel.source}, {"dst", tunnel.target}});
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
  const auto& t = map.seconds;
  j["seconds"] = {{"source_loops", t.source_loops},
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
  std::printf("at t=0: %.2e of the source's diagonal from the source\n", h["source_distance"].get<double>());
  std::printf("seconds   %.3f total (prepare %.3f, embedding %.3f, metamesh %.3f, map %.3f)\n",
              j["seconds"]["total"].get<double>(), j["seconds"]["prepare"].get<double>(),
              j["seconds"]["embedding"].get<double>(), j["seconds"]["metamesh"].get<double>(),
              j["seconds"]["map"].get<double>());
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

nlohmann::json morph_report(const std::string& source_path, const std::string& target_path,
                            const gm::CrossParameterization& map, const gm::Morph& morph,
                            const gm::MorphChecks& checks, const std::string& out, std::uintmax_t bytes,
                            double duration, double export_seconds, double check_seconds) {
  nlohmann::json j;
  auto input = [](const std::string& path, const gm::ParameterizedMesh& m, int genus, std::size_t loops) {
    return nlohmann::json{{"file", path}, {"genus", genus}, {"vertices", m.input_vertices}, {"loops", loops}};
  };
  j["source"] = input(source_path, map.source, map.source_genus, map.source_loops.size());
  j["target"] = input(target_path, map.target, map.target_genus, map.target_loops.size());
  const gm::Metamesh& meta = map.metamesh;
  std::size_t flipped = 0;
  for (const auto* m : {&map.source, &map.target})
    for (const auto& e : m->embedding.patches) flipped += e.flipped;
  j["metamesh"] = {{"vertices", meta.mesh.num_vertices()},
                   {"faces", meta.mesh.num_faces()},
                   {"refinement_passes", meta.refinement_passes},
                   {"converged", meta.converged},
                   {"flipped", flipped}};
  std::size_t part_triangles = 0;
  for (const auto& part : morph.parts) part_triangles += part.triangles.size() / 3;
  j["implicit"] = {{"patches", morph.implicits.size()},
                   {"seed_constraints", morph.seed_constraints},
                   {"fitted_constraints", morph.fitted_constraints},
                   {"fit_rounds", morph.fit_rounds},
                   {"sign_mismatches", morph.sign_mismatches}};
  j["animation"] = {{"keyframes", morph.times.size()},
                    {"parts", morph.parts.size()},
                    {"duration", duration},
                    {"fixed_faces", morph.fixed_faces.size()},
                    {"keyframe_triangles", part_triangles}};
  j["checks"] = {{"start_genus", checks.start_genus},
                 {"end_genus", checks.end_genus},
                 {"start_hausdorff", checks.start_distance},
                 {"end_hausdorff", checks.end_distance},
                 {"nonmanifold_edges", checks.nonmanifold_edges},
                 {"start_ok", checks.start_genus == map.source_genus && checks.start_distance <= 1e-6},
                 {"end_ok", checks.end_genus == map.target_genus && checks.end_distance <= 0.01}};
  j["output"] = {{"file", out}, {"bytes", bytes}};
  const auto& t = map.seconds;
  j["seconds"] = {{"prepare", t.prepare},
                  {"embedding", t.embedding},
                  {"metamesh", t.metamesh},
                  {"map", t.total},
                  {"implicit_fit", morph.seconds.fit},
                  {"keyframes", morph.seconds.frames},
                  {"export", export_seconds},
                  {"total", t.total + morph.seconds.fit + morph.seconds.frames + export_seconds},
                  {"checks", check_seconds}};
  return j;
}

void print_morph_text(const nlohmann::json& j) {
  for (const char* role : {"source", "target"}) {
    const auto& m = j[role];
    std::printf("%-9s %s: genus %d, %u vertices, %zu loops\n", role, m["file"].get<std::string>().c_str(),
                m["genus"].get<int>(), m["vertices"].get<unsigned>(), m["loops"].get<std::size_t>());
  }
  const auto& a = j["animation"];
  const auto& c = j["checks"];
  std::printf("metamesh  %u vertices, %u faces\n", j["metamesh"]["vertices"].get<unsigned>(),
              j["metamesh"]["faces"].get<unsigned>());
  std::printf(
      "morph     %zu keyframes over %g s; %zu faces whole throughout, %zu triangles in parts shown part of "
      "the time\n",
      a["keyframes"].get<std::size_t>(), a["duration"].get<double>(), a["fixed_faces"].get<std::size_t>(),
      a["keyframe_triangles"].get<std::size_t>());
  std::printf("start     genus %d, %.2e of the source's diagonal from it%s\n", c["start_genus"].get<int>(),
              c["start_hausdorff"].get<double>(), c["start_ok"].get<bool>() ? "" : "  (CHECK FAILED)");
  std::printf("end       genus %d, %.4f%% of the target's diagonal from it%s\n", c["end_genus"].get<int>(),
              100 * c["end_hausdorff"].get<double>(), c["end_ok"].get<bool>() ? "" : "  (CHECK FAILED)");
  std::printf("wrote     %s (%ju bytes)\n", j["output"]["file"].get<std::string>().c_str(),
              j["output"]["bytes"].get<std::uintmax_t>());
  const auto& t = j["seconds"];
  std::printf(
      "seconds   %.3f total (map %.3f, implicit fit %.3f, keyframes %.3f, export %.3f); checks %.3f\n",
      t["total"].get<double>(), t["map"].get<double>(), t["implicit_fit"].get<double>(),
      t["keyframes"].get<double>(), t["export"].get<double>(), t["checks"].get<double>());
}

/// Stage progress on standard error, only when it is a terminal (a build farm's logs stay clean)
/// and --quiet was not given.
struct Progress {
  bool on = false;
  void stage(int percent, const char* name) const {
    if (on) std::fprintf(stderr, "\rgenusmap: %3d%% %-24s", percent, name), std::fflush(stderr);
  }
  void done() const {
    if (on) std::fprintf(stderr, "\rgenusmap: 100%% %-24s\n", "done"), std::fflush(stderr);
  }
};

/// One morph: what `genusmap morph` and each job of `genusmap batch` run.
struct MorphJob {
  std::string source, target, out, frames_dir;
  std::string src_up, src_view, dst_up, dst_view;
  int frames = gm::MorphOptions{}.frames;
  double duration = 2.0, time_scale = 1.0;
  int subdiv = 0;  ///< OpenSubdiv levels applied to the animation (0: none)
  std::string subdiv_scheme = "loop";
  std::string preview;  ///< contact sheet PNG of a few keyframes ("" for none)
  int preview_frames = 6;
  std::string landmarks;  ///< landmark file ("" for none)
};

/// --scheme / --subdiv-scheme values, refused as a usage error.
gm::SubdivisionScheme scheme_option(const std::string& name) {
  try {
    return gm::subdivision_scheme(name);
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitUsage, e.what()};
  }
}

/// Runs the morph and returns its report. \throw CommandError (bad input or options) or another
/// exception (a stage failed); no output is left then (the GLB is written last but for its frames).
nlohmann::json run_morph_job(const MorphJob& job, const Progress& progress = {}) {
  gm::CrossParameterizationOptions options = pair_options(job.src_up, job.src_view, job.dst_up, job.dst_view);
  const std::string ext = std::filesystem::path(job.out).extension().string();
  if (ext != ".glb" && ext != ".gltf")
    throw CommandError{kExitUsage, job.out + ": the morph is written as glTF: use .glb or .gltf"};
  if (job.frames < 2) throw CommandError{kExitUsage, "frames: at least 2 keyframes"};
  if (!(job.duration > 0)) throw CommandError{kExitUsage, "duration: must be positive"};
  if (job.subdiv < 0 || job.subdiv > gm::kMaxSubdivisionLevel)
    throw CommandError{kExitUsage, "subdiv: a level from 0 to " + std::to_string(gm::kMaxSubdivisionLevel)};
  const gm::SubdivisionScheme scheme = scheme_option(job.subdiv_scheme);
  if (!job.preview.empty() && lower_extension(job.preview) != ".png")
    throw CommandError{kExitUsage, job.preview + ": the preview is written as PNG: use .png"};
  if (job.preview_frames < 1) throw CommandError{kExitUsage, "preview frames: at least 1"};
  progress.stage(0, "reading");
  const gm::Mesh source = load_closed_surface(job.source);
  const gm::Mesh target = load_closed_surface(job.target);
  load_landmarks(job.landmarks, source, target, options);
  progress.stage(10, "map");
  const gm::CrossParameterization map =
      cross_parameterize_files(source, target, options, job.source, job.target, job.landmarks);
  gm::MorphOptions morph_options;
  morph_options.frames = job.frames;
  morph_options.implicit.time_scale = job.time_scale;
  progress.stage(50, "implicit functions");
  const gm::Morph result = gm::build_morph(map, morph_options);
  progress.stage(75, "animated glTF");
  const auto export_start = std::chrono::steady_clock::now();
  gm::io::MorphAnimation animation = gm::io::morph_animation(result, map.metamesh, job.duration);
  double subdivision_seconds = 0;
  if (job.subdiv > 0) {
    progress.stage(78, "subdivision");
    const auto start = std::chrono::steady_clock::now();
    animation = gm::io::refine_morph_animation(animation, {job.subdiv, scheme, true});
    subdivision_seconds = seconds_since(start);
  }
  std::size_t animation_faces = animation.fixed.triangles.size() / 3;
  for (const auto& part : animation.parts) animation_faces += part.triangles.size() / 3;
  gm::io::write_morph_animation_gltf(animation, job.out);
  animation = {};
  const double export_seconds = seconds_since(export_start) - subdivision_seconds;
  if (!job.frames_dir.empty()) {
    std::filesystem::create_directories(job.frames_dir);
    for (std::size_t k = 0; k < result.times.size(); ++k) {
      const gm::FrameSurface frame = gm::frame_surface(result, map.metamesh, k);
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04zu.obj", k);
      gm::io::write_mesh(gm::Mesh(frame.positions, frame.triangles),
                         std::filesystem::path(job.frames_dir) / name);
    }
  }
  double preview_seconds = 0;
  if (!job.preview.empty()) {
    progress.stage(82, "preview");
    const auto start = std::chrono::steady_clock::now();
    // Keyframes evenly spread from SRC to DST (both ends included), seen as SRC is oriented.
    const std::size_t keys = result.times.size();
    const std::size_t shown = std::min<std::size_t>(std::size_t(job.preview_frames), keys);
    std::vector<gm::io::PreviewFrame> frames;
    for (std::size_t i = 0; i < shown; ++i) {
      const std::size_t k = shown == 1 ? 0 : (i * (keys - 1) + (shown - 1) / 2) / (shown - 1);
      gm::FrameSurface surface = gm::frame_surface(result, map.metamesh, k);
      frames.push_back({std::move(surface.positions), std::move(surface.triangles),
                        job.duration * double(k) / double(keys - 1)});
    }
    gm::io::PreviewOptions preview_options;
    preview_options.view = options.source_orientation;
    gm::io::write_preview_png(frames, preview_options, job.preview);
    preview_seconds = seconds_since(start);
  }
  progress.stage(85, "checks");
  const auto check_start = std::chrono::steady_clock::now();
  const gm::MorphChecks checks = gm::check_morph(result, map.metamesh, source, target);
  progress.done();
  nlohmann::json report =
      morph_report(job.source, job.target, map, result, checks, job.out, std::filesystem::file_size(job.out),
                   job.duration, export_seconds, seconds_since(check_start));
  report["animation"]["subdivision"] = {{"level", job.subdiv}, {"scheme", gm::to_string(scheme)}};
  report["animation"]["glb_faces"] = animation_faces;
  report["seconds"]["subdivision"] = subdivision_seconds;
  if (!job.preview.empty()) {
    report["preview"] = {{"file", job.preview}, {"bytes", std::filesystem::file_size(job.preview)}};
    report["seconds"]["preview"] = preview_seconds;
  }
  report["seconds"]["total"] = report["seconds"]["total"].get<double>() + subdivision_seconds;
  return report;
}

// ---- refine ------------------------------------------------------------------------------

/// `genusmap refine`: a static mesh (any readable format) or genusmap's morph GLB, refined with
/// OpenSubdiv. Returns the report. \throw CommandError on bad input or options.
nlohmann::json run_refine(const std::string& in, const std::string& out, int level,
                          const std::string& scheme_name) {
  const gm::SubdivisionScheme scheme = scheme_option(scheme_name);
  const auto start = std::chrono::steady_clock::now();
  const std::string in_ext = lower_extension(in);
  const bool gltf_out = lower_extension(out) == ".glb" || lower_extension(out) == ".gltf";
  std::optional<gm::io::MorphAnimation> animation;
  if (in_ext == ".glb" || in_ext == ".gltf") {
    try {
      animation = gm::io::read_morph_animation_gltf(in);
    } catch (const gm::IoError& e) {
      throw CommandError{kExitInvalidInput, e.what()};
    }
  }
  if (animation && !gltf_out)
    throw CommandError{kExitUsage, out + ": a morph animation is written as glTF: use .glb or .gltf"};
  if (!animation) check_output_extension(out);
  nlohmann::json j;
  std::size_t faces_in = 0, faces_out = 0, vertices_out = 0;
  double read_seconds = 0, refine_seconds = 0;
  if (animation) {
    faces_in = animation->fixed.triangles.size() / 3;
    for (const auto& part : animation->parts) faces_in += part.triangles.size() / 3;
    read_seconds = seconds_since(start);
    const auto refine_start = std::chrono::steady_clock::now();
    try {
      *animation = gm::io::refine_morph_animation(*animation, {level, scheme, true});
    } catch (const gm::InvalidInput& e) {
      throw CommandError{kExitInvalidInput, gm::io::file_message(in, e.what())};
    }
    refine_seconds = seconds_since(refine_start);
    faces_out = animation->fixed.triangles.size() / 3;
    vertices_out = animation->fixed.base.size() / 3;
    for (const auto& part : animation->parts) {
      faces_out += part.triangles.size() / 3;
      vertices_out += part.base.size() / 3;
    }
    j["input"] = {{"file", in},
                  {"faces", faces_in},
                  {"animated", true},
                  {"keyframes", animation->times.size()},
                  {"parts", animation->parts.size() + (animation->fixed.triangles.empty() ? 0 : 1)}};
    gm::io::write_morph_animation_gltf(*animation, out);
  } else {
    gm::Mesh mesh = load_input(in).mesh;
    gm::TopologyReport report = gm::validate_mesh(mesh);
    auto refuse = [&](const std::string& defect) {
      throw CommandError{kExitInvalidInput, gm::io::file_message(in, defect)};
    };
    if (report.nonfinite_vertices)
      refuse("has " + std::to_string(report.nonfinite_vertices) +
             " vertices with NaN or infinite coordinates");
    if (report.degenerate_faces)
      refuse("has " + std::to_string(report.degenerate_faces) + " faces that repeat a vertex");
    if (report.nonmanifold_edges)
      refuse("has " + std::to_string(report.nonmanifold_edges) +
             " edges with more than two faces; subdivision needs a manifold mesh");
    if (!report.orientable) refuse("is not orientable; subdivision needs consistently oriented faces");
    if (report.inconsistent_edges) {
      gm::orient_consistently(mesh);
      report = gm::validate_mesh(mesh);
    }
    if (report.unreferenced_vertices) {
      std::vector<double> positions;
      for (gm::Index v = 0; v < mesh.num_vertices(); ++v)
        positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
      std::vector<gm::Index> triangles(mesh.triangles().begin(), mesh.triangles().end());
      gm::remove_unreferenced_vertices(positions, triangles);
      mesh = gm::Mesh(positions, triangles);
    }
    faces_in = mesh.num_faces();
    read_seconds = seconds_since(start);
    const auto refine_start = std::chrono::steady_clock::now();
    gm::Mesh refined;
    try {
      // A static mesh's open boundary is smoothed as a crease, as modelling tools do.
      refined = gm::subdivide(mesh, {level, scheme, false});
    } catch (const gm::InvalidInput& e) {
      throw CommandError{kExitInvalidInput, gm::io::file_message(in, e.what())};
    }
    refine_seconds = seconds_since(refine_start);
    faces_out = refined.num_faces();
    vertices_out = refined.num_vertices();
    j["input"] = {{"file", in},
                  {"faces", faces_in},
                  {"animated", false},
                  {"genus", report.genus ? nlohmann::json(*report.genus) : nlohmann::json()}};
    gm::io::write_mesh(refined, out);
  }
  j["level"] = level;
  j["scheme"] = gm::to_string(scheme);
  j["output"] = {{"file", out},
                 {"faces", faces_out},
                 {"vertices", vertices_out},
                 {"bytes", std::filesystem::file_size(out)}};
  const double total = seconds_since(start);
  j["seconds"] = {{"read", read_seconds},
                  {"refine", refine_seconds},
                  {"write", total - read_seconds - refine_seconds},
                  {"total", total}};
  j["refined_faces_per_second"] = refine_seconds > 0 ? double(faces_out) / refine_seconds : 0.0;
  return j;
}

// ---- batch -------------------------------------------------------------------------------

/// FNV-1a, 64 bits: identifies a job's inputs and options (not a cryptographic hash).
struct Fnv1a {
  std::uint64_t state = 14695981039346656037ull;
  void add(std::string_view bytes) {
    for (const unsigned char c : bytes) state = (state ^ c) * 1099511628211ull;
    state = (state ^ 0xff) * 1099511628211ull;  // field separator
  }
  std::string hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(state));
    return text;
  }
};

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct BatchEntry {
  MorphJob job;
  nlohmann::json options = nlohmann::json::object();  ///< as given, for the hash and the summary
  std::string error;                                  ///< a defect of the entry itself
};

/// The manifest's jobs; paths relative to the manifest's folder. A bad job is kept with its error
/// (it fails alone); a manifest that is not {"jobs": [...]} is refused.
std::vector<BatchEntry> read_manifest(const std::string& path) {
  const std::string text = file_bytes(path);
  if (text.empty() && !std::filesystem::exists(path))
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, "cannot read the manifest")};
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw CommandError{kExitInvalidInput,
                       gm::io::file_message(path, std::string("not valid JSON: ") + e.what())};
  }
  if (!manifest.is_object() || !manifest.contains("jobs") || !manifest["jobs"].is_array())
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, "expected {\"jobs\": [...]}")};
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  auto resolve = [&](const std::string& p) {
    const std::filesystem::path q(p);
    return (q.is_absolute() ? q : folder / q).lexically_normal().string();
  };
  std::vector<BatchEntry> entries;
  for (const nlohmann::json& j : manifest["jobs"]) {
    BatchEntry e;
    try {
      if (!j.is_object()) throw std::invalid_argument("a job is not an object");
      for (const char* key : {"src", "dst", "out"})
        if (!j.contains(key) || !j[key].is_string())
          throw std::invalid_argument(std::string("'") + key + "' must be a path");
      e.job.source = resolve(j["src"]);
      e.job.target = resolve(j["dst"]);
      e.job.out = resolve(j["out"]);
      for (const auto& [key, value] : j.items()) {
        if (key == "src" || key == "dst" || key == "out") continue;
        e.options[key] = value;
        if (key == "frames" && value.is_number_integer()) {
          e.job.frames = value.get<int>();
        } else if (key == "duration" && value.is_number()) {
          e.job.duration = value.get<double>();
        } else if ((key == "src_up" || key == "src_view" || key == "dst_up" || key == "dst_view") &&
                   (value.is_string() || (value.is_array() && value.size() == 3))) {
          std::string direction;
          if (value.is_string()) {
            direction = value.get<std::string>();
          } else {
            for (std::size_t k = 0; k < 3; ++k) {
              if (!value[k].is_number()) throw std::invalid_argument("'" + key + "' must be X,Y,Z");
              if (k) direction += ',';
              direction += std::to_string(value[k].get<double>());
            }
          }
          (key == "src_up"     ? e.job.src_up
           : key == "src_view" ? e.job.src_view
           : key == "dst_up"   ? e.job.dst_up
                               : e.job.dst_view) = direction;
        } else if (key == "subdiv" && value.is_number_integer()) {
          e.job.subdiv = value.get<int>();
        } else if (key == "subdiv_scheme" && value.is_string()) {
          e.job.subdiv_scheme = value.get<std::string>();
        } else if (key == "preview" && value.is_string()) {
          e.job.preview = resolve(value.get<std::string>());
        } else if (key == "landmarks" && value.is_string()) {
          e.job.landmarks = resolve(value.get<std::string>());
        } else {
          throw std::invalid_argument("unknown key or wrong type: '" + key + "'");
        }
      }
    } catch (const std::exception& x) {
      e.error = x.what();
    }
    entries.push_back(std::move(e));
  }
  return entries;
}

/// Runs every job of the manifest, at most `parallel_jobs` at a time (each job's own parallel
/// stages share the same threads); returns the summary lines in manifest order.
std::vector<nlohmann::json> run_batch(std::vector<BatchEntry>& entries, int parallel_jobs) {
  std::vector<nlohmann::json> lines(entries.size());
  const std::size_t lanes =
      std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(parallel_jobs), entries.size()));
  tbb::parallel_for(std::size_t(0), lanes, [&](std::size_t lane) {
    for (std::size_t i = lane; i < entries.size(); i += lanes) {
      BatchEntry& e = entries[i];
      nlohmann::json line = {{"src", e.job.source}, {"dst", e.job.target}, {"out", e.job.out}};
      const auto start = std::chrono::steady_clock::now();
      try {
        if (!e.error.empty()) throw CommandError{kExitUsage, e.error};
        Fnv1a hash;
        hash.add(GENUSMAP_VERSION);
        hash.add(file_bytes(e.job.source));
        hash.add(file_bytes(e.job.target));
        if (!e.job.landmarks.empty()) hash.add(file_bytes(e.job.landmarks));
        hash.add(e.options.dump());
        const std::string stamp = e.job.out + ".genusmap-hash";
        if (std::filesystem::exists(e.job.out) && file_bytes(stamp) == hash.hex() + "\n") {
          line["status"] = "skipped";
        } else {
          const nlohmann::json report = run_morph_job(e.job);
          line["status"] = "ok";
          line["source_genus"] = report["source"]["genus"];
          line["target_genus"] = report["target"]["genus"];
          line["bytes"] = report["output"]["bytes"];
          line["checks_ok"] =
              report["checks"]["start_ok"].get<bool>() && report["checks"]["end_ok"].get<bool>();
          line["stage_seconds"] = report["seconds"];
          const std::string temporary = stamp + ".partial";
          std::ofstream(temporary) << hash.hex() << '\n';
          std::filesystem::rename(temporary, stamp);
        }
      } catch (const CommandError& x) {
        line["status"] = "failed";
        line["error"] = x.message;
      } catch (const std::exception& x) {
        line["status"] = "failed";
        line["error"] = x.what();
      }
      line["seconds"] = seconds_since(start);
      lines[i] = std::move(line);
    }
  });
  return lines;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "genusmap: bijective maps between closed triangle meshes of any genus, and glTF morphs between them"};
  app.set_version_flag("--version", std::string("genusmap ") + GENUSMAP_VERSION);
  app.require_subcommand(1);
  int threads = 0;
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "No text report and no progress (JSON reports and errors still come)");
  app.fallthrough();  // --threads and --quiet also after the subcommand
  app.add_option("--threads", threads, "Worker threads (default: all cores)")->check(CLI::PositiveNumber);

  std::string info_path;
  bool info_as_json = false;
  auto* info = app.add_subcommand("info", "Report a mesh's size, topology and defects");
  info->add_option("FILE", info_path, "Mesh file (obj, ply, stl, off, gltf, glb, fbx, dae)")->required();
  info->add_flag("--json", info_as_json, "Print one JSON object instead of text");
  info->footer(
      "Example:\n  genusmap info bunny.obj --json\n"
      "Exit 0 for any readable mesh (an open or non-manifold mesh is reported, not refused).");

  int genus = 3;
  std::optional<gm::Index> faces;
  std::string generate_out;
  auto* generate = app.add_subcommand("generate", "Write a procedural closed surface of a given genus");
  generate->add_option("--genus", genus, "Genus, 0 to 32")->check(CLI::Range(0, 32));
  generate->add_option("--faces", faces, "Approximate face count (default 20000)")
      ->check(CLI::PositiveNumber);
  generate->add_option("-o,--output", generate_out, "Output file (obj, ply, off, gltf, glb)")->required();
  generate->footer("Example:\n  genusmap generate --genus 3 --faces 20000 -o plate3.glb");

  std::string loops_path, loops_out;
  bool loops_as_json = false;
  std::string loops_up, loops_view;
  auto* loops = app.add_subcommand("loops", "Find one Jacobi loop per tunnel of a closed surface");
  loops->add_option("FILE", loops_path, "Closed manifold mesh")->required();
  add_orientation_options(loops, loops_up, loops_view);
  loops->add_flag("--json", loops_as_json, "Print one JSON object instead of text");
  std::vector<std::string> tunnel_orientations;
  loops->add_option("--tunnel-orientation", tunnel_orientations,
                    "K:UX,UY,UZ:VX,VY,VZ  replace loop K by loop K found under that up/view orientation "
                    "(a loop can go around the tunnel or around its handle); repeatable");
  loops->add_option("-o,--output", loops_out,
                    "Write the refined mesh with the loops: OBJ (loops as l lines) or glTF/GLB (LINE_STRIP)");
  loops->footer(
      "Example:\n  genusmap loops fertility.off --up 0,1,0 --view 0,0,-1 -o fertility-loops.glb\n"
      "The loops are simple, pairwise disjoint, and cutting along all of them leaves a genus-0 surface.");

  std::string map_source, map_target, map_out, map_landmarks;
  bool map_as_json = false;
  std::string src_up, src_view, dst_up, dst_view;
  int refine_passes = gm::MetameshOptions{}.max_passes;
  double tolerance = gm::MetameshOptions{}.tolerance;
  auto* map = app.add_subcommand("map", "Build the bijective map between two closed meshes and its metamesh");
  map->add_option("SRC", map_source, "Source mesh (closed, manifold, any genus)")->required();
  map->add_option("DST", map_target, "Target mesh (closed, manifold, any genus)")->required();
  map->add_option("-o,--output", map_out,
                  "Write the metamesh: glb or gltf, positions on SRC, one morph target onto DST");
  map->add_flag("--json", map_as_json, "Print the report as one JSON object");
  map->add_option("--landmarks", map_landmarks,
                  "Landmark file (JSON): vertex pairs the map takes exactly onto each other, and landmark "
                  "tunnels it maps loop to loop and keeps open");
  add_pair_orientation_options(map, src_up, src_view, dst_up, dst_view);
  map->add_option("--refine", refine_passes,
                  "Refinement passes at most (default 48; 0 keeps the source connectivity)")
      ->check(CLI::Range(0, 1000));
  map->add_option("--tolerance", tolerance,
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
      "the Hausdorff distance of the metamesh at t=1 to DST.");

  std::string morph_source, morph_target, morph_out, morph_json, frames_dir, morph_landmarks;
  std::string m_src_up, m_src_view, m_dst_up, m_dst_view;
  int frames = gm::MorphOptions{}.frames;
  double duration = 2.0, time_scale = 1.0;
  int subdiv = 0, preview_frames = 6;
  std::string subdiv_scheme = "loop", preview;
  auto* morph = app.add_subcommand(
      "morph", "Morph SRC into DST as an animated glTF: SRC's extra tunnels close, DST's open");
  morph->add_option("SRC", morph_source, "Source mesh (closed, manifold, any genus)")->required();
  morph->add_option("DST", morph_target, "Target mesh (closed, manifold, any genus)")->required();
  morph
      ->add_option("-o,--output", morph_out,
                   "Animated glTF to write: .glb (binary) or .gltf (embedded buffer)")
      ->required();
  morph->add_option("--frames", frames, "Keyframes, SRC at the first and DST at the last (default 30)")
      ->check(CLI::Range(2, 10000));
  morph->add_option("--duration", duration, "Seconds from SRC to DST (default 2)")
      ->check(CLI::Range(1e-3, 1e6));
  morph->add_option("--frames-dir", frames_dir, "Also write each keyframe as DIR/frame_0000.obj ...");
  morph->add_option("--json", morph_json, "Write the report as JSON to this file ('-': standard output)");
  morph->add_option("--landmarks", morph_landmarks,
                    "Landmark file (JSON): vertex pairs the map takes exactly onto each other, and landmark "
                    "tunnels it maps loop to loop and keeps open");
  add_pair_orientation_options(morph, m_src_up, m_src_view, m_dst_up, m_dst_view);
  morph
      ->add_option(
          "--time-scale", time_scale,
          "Scale of the time axis of the tunnels' implicit functions (default 1: the largest loop's radius)")
      ->check(CLI::Range(1e-3, 1e3));
  morph->footer(
      "Example:\n  genusmap morph fertility.off 3holes.off -o fertility-3holes.glb --frames 30 --json "
      "report.json\n"
      "The GLB plays the morph in three.js, Blender, Unity (glTFast) and Babylon: one morph target with a "
      "LINEAR\n"
      "weights animation moves the surface; the parts that are clipped at some time (where tunnels close or\n"
      "open) are one node per keyframe, shown in turn by a STEP scale animation. The report holds the genus "
      "at\n"
      "both ends of the animation and its distance to SRC and DST.");

  morph->add_option("--subdiv", subdiv, "Refine the animation with OpenSubdiv this many levels (default 0)")
      ->check(CLI::Range(0, gm::kMaxSubdivisionLevel));
  morph->add_option("--subdiv-scheme", subdiv_scheme, "loop (default), catmark or bilinear");
  morph->add_option("--preview", preview, "Also write a PNG contact sheet of a few keyframes (CPU-drawn)");
  morph->add_option("--preview-frames", preview_frames, "Keyframes on the sheet, SRC to DST (default 6)")
      ->check(CLI::Range(1, 64));

  std::string refine_in, refine_out, refine_json, refine_scheme = "loop";
  int refine_level = 1;
  auto* refine = app.add_subcommand("refine", "Refine a mesh or a genusmap morph GLB with OpenSubdiv");
  refine->add_option("IN", refine_in, "Mesh file, or a GLB/glTF written by genusmap morph")->required();
  refine->add_option("-o,--output", refine_out, "File to write (a morph is written as .glb or .gltf)")
      ->required();
  refine->add_option("--level", refine_level, "Uniform refinement levels (default 1)")
      ->check(CLI::Range(1, gm::kMaxSubdivisionLevel));
  refine->add_option("--scheme", refine_scheme, "loop (default), catmark or bilinear");
  refine->add_option("--json", refine_json, "Write the report as JSON to this file ('-': standard output)");
  refine->footer(
      "Example:\n  genusmap refine morph.glb -o morph-smooth.glb --level 2\n"
      "Loop multiplies the triangles by 4 per level; catmark and bilinear make 3 quads of a triangle, then 4 "
      "per\n"
      "level, written as 2 triangles each. On a morph GLB every part is refined at both ends of its morph "
      "target\n"
      "with the same stencils, keyframes and animation are kept, part boundaries stay straight (so the parts "
      "stay\n"
      "watertight) and normals are recomputed. A static mesh's open boundary is smoothed as a crease.");

  std::string manifest_path, summary_path;
  int parallel_jobs = 1;
  auto* batch = app.add_subcommand("batch", "Run many morphs from a JSON manifest, one summary line per job");
  batch->add_option("MANIFEST", manifest_path, "{\"jobs\":[{\"src\":PATH,\"dst\":PATH,\"out\":PATH, ...}]}")
      ->required();
  batch->add_option("-j,--jobs", parallel_jobs, "Jobs run at the same time (default 1)")
      ->check(CLI::Range(1, 1024));
  batch->add_option("--summary", summary_path,
                    "Write the summary (JSON lines) to this file instead of standard output");
  batch->footer(
      "Example:\n  genusmap batch farm.json -j 2 --summary farm.jsonl\n"
      "Optional job keys mirror `morph`: frames, duration, subdiv, subdiv_scheme, preview, src_up, "
      "src_view,\n"
      "dst_up, dst_view (\"X,Y,Z\" or [x,y,z]); relative paths are relative to the manifest. A failing job "
      "does\n"
      "not stop the others; the exit code is 1 when any failed. A job whose output exists from the same "
      "input bytes and options (hash in\n"
      "OUT.genusmap-hash) is skipped.");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit =
        std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);

  try {
    if (*info) {
      const gm::io::ImportedMesh in = load_input(info_path);
      const gm::TopologyReport report = gm::validate_mesh(in.mesh);
      if (info_as_json)
        std::cout << info_json(report).dump(2) << '\n';
      else
        print_info_text(info_path, in, report);
    } else if (*loops) {
      const gm::Orientation orientation = orientation_from(loops_up, loops_view);
      if (!loops_out.empty()) check_output_extension(loops_out);
      const gm::Mesh mesh = load_closed_surface(loops_path);
      const int genus = *gm::validate_mesh(mesh).genus;
      gm::TunnelLoops found;
      try {
        found = gm::find_tunnel_loops(mesh, orientation);
      } catch (const gm::TopologyError& e) {  // geometry too degenerate for one loop per tunnel
        throw CommandError{kExitInvalidInput, gm::io::file_message(loops_path, e.what())};
      } catch (const gm::InvalidInput& e) {
        throw CommandError{kExitInvalidInput, gm::io::file_message(loops_path, e.what())};
      }
      for (const std::string& choice : tunnel_orientations) {
        const auto first = choice.find(':'), second = choice.find(':', first + 1);
        std::size_t k = 0;
        try {
          if (first == std::string::npos || second == std::string::npos) throw std::invalid_argument(choice);
          k = std::stoul(choice.substr(0, first));
        } catch (const std::exception&) {
          throw CommandError{kExitUsage,
                             "--tunnel-orientation: expected K:UX,UY,UZ:VX,VY,VZ, got '" + choice + "'"};
        }
        const gm::Orientation other =
            orientation_from(choice.substr(first + 1, second - first - 1), choice.substr(second + 1));
        const gm::MorseFunction f = gm::fair_morse_function(mesh, other);
        const gm::ReebGraph graph = gm::build_reeb_graph(mesh, f.rank);
        const auto pairs = gm::pair_saddles(graph);
        if (k >= pairs.size() || k >= found.loops.loops.size())
          throw CommandError{kExitUsage, "--tunnel-orientation: there is no loop " + std::to_string(k)};
        found.loops = gm::retrace_loop(found.loops, k, graph, pairs[k]);
      }
      if (!tunnel_orientations.empty())
        if (const std::string defect = gm::independent_loops_defect(found.loops.mesh, found.loops.loops);
            !defect.empty())
          throw CommandError{kExitFailed,
                             "--tunnel-orientation: the chosen loops are not independent: " + defect};
      std::vector<std::vector<gm::Index>> polylines;
      for (const auto& loop : found.loops.loops) polylines.push_back(loop.vertices);
      if (!loops_out.empty()) gm::io::write_mesh(found.loops.mesh, loops_out, polylines);
      if (loops_as_json) {
        nlohmann::json j;
        j["genus"] = genus;
        j["minima"] = found.critical.minima;
        j["maxima"] = found.critical.maxima;
        j["saddles"] = found.critical.saddles;
        j["loops"] = nlohmann::json::array();
        for (const auto& loop : found.loops.loops)
          j["loops"].push_back({{"vertices", loop.vertices.size()},
                                {"length", loop.length},
                                {"split_saddle", loop.split_saddle},
                                {"merge_saddle", loop.merge_saddle}});
        std::cout << j.dump(2) << '\n';
      } else {
        std::printf("genus     %d\n", genus);
        std::printf("critical  %u minima, %u maxima, %u saddles\n", found.critical.minima,
                    found.critical.maxima, found.critical.saddles);
        for (std::size_t i = 0; i < found.loops.loops.size(); ++i) {
          const auto& loop = found.loops.loops[i];
          std::printf("loop %-4zu %zu vertices, length %g, saddles %u -> %u\n", i, loop.vertices.size(),
                      loop.length, loop.split_saddle, loop.merge_saddle);
        }
      }
    } else if (*map) {
      gm::CrossParameterizationOptions options = pair_options(src_up, src_view, dst_up, dst_view);
      options.metamesh.max_passes = refine_passes;
      options.metamesh.tolerance = tolerance;
      if (!map_out.empty()) {
        const std::string ext = std::filesystem::path(map_out).extension().string();
        if (ext != ".glb" && ext != ".gltf")
          throw CommandError{kExitUsage, map_out + ": the metamesh is written as glTF: use .glb or .gltf"};
      }
      const gm::Mesh source = load_closed_surface(map_source);
      const gm::Mesh target = load_closed_surface(map_target);
      load_landmarks(map_landmarks, source, target, options);
      const gm::CrossParameterization result =
          cross_parameterize_files(source, target, options, map_source, map_target, map_landmarks);
      const gm::MetameshQuality quality = gm::measure_metamesh(result.metamesh, result.source, result.target);
      if (!map_out.empty())
        gm::io::write_morph_target_gltf(result.metamesh.mesh, result.metamesh.target, map_out, "target");
      const nlohmann::json report = map_report(map_source, map_target, result, quality);
      if (map_as_json)
        std::cout << report.dump(2) << '\n';
      else if (!quiet)
        print_map_text(report);
    } else if (*morph) {
      MorphJob job;
      job.source = morph_source, job.target = morph_target, job.out = morph_out, job.frames_dir = frames_dir;
      job.src_up = m_src_up, job.src_view = m_src_view, job.dst_up = m_dst_up, job.dst_view = m_dst_view;
      job.frames = frames, job.duration = duration, job.time_scale = time_scale;
      job.subdiv = subdiv, job.subdiv_scheme = subdiv_scheme;
      job.preview = preview, job.preview_frames = preview_frames;
      job.landmarks = morph_landmarks;
      const Progress progress{!quiet && ::isatty(STDERR_FILENO) != 0};
      const nlohmann::json report = run_morph_job(job, progress);
      if (morph_json == "-") {
        std::cout << report.dump(2) << '\n';
      } else {
        if (!morph_json.empty()) {
          const std::string temporary = morph_json + ".partial";
          std::ofstream(temporary) << report.dump(2) << '\n';
          std::filesystem::rename(temporary, morph_json);
        }
        if (!quiet) print_morph_text(report);
      }
    } else if (*refine) {
      const nlohmann::json report = run_refine(refine_in, refine_out, refine_level, refine_scheme);
      if (refine_json == "-") {
        std::cout << report.dump(2) << '\n';
      } else {
        if (!refine_json.empty()) {
          const std::string temporary = refine_json + ".partial";
          std::ofstream(temporary) << report.dump(2) << '\n';
          std::filesystem::rename(temporary, refine_json);
        }
        if (!quiet)
          std::printf(
              "refined   %s: %zu -> %zu faces (%s, level %d) in %.3f s, %.3g faces/s; wrote %s (%ju bytes)\n",
              refine_in.c_str(), report["input"]["faces"].get<std::size_t>(),
              report["output"]["faces"].get<std::size_t>(), report["scheme"].get<std::string>().c_str(),
              refine_level, report["seconds"]["refine"].get<double>(),
              report["refined_faces_per_second"].get<double>(), refine_out.c_str(),
              report["output"]["bytes"].get<std::uintmax_t>());
      }
    } else if (*batch) {
      std::vector<BatchEntry> entries = read_manifest(manifest_path);
      const std::vector<nlohmann::json> lines = run_batch(entries, parallel_jobs);
      std::string summary;
      bool failed = false;
      for (const auto& line : lines) {
        summary += line.dump();
        summary += '\n';
        failed |= line["status"] == "failed";
      }
      if (summary_path.empty()) {
        std::cout << summary;
      } else {
        const std::string temporary = summary_path + ".partial";
        std::ofstream(temporary, std::ios::binary) << summary;
        std::filesystem::rename(temporary, summary_path);
      }
      if (failed) return kExitFailed;
    } else if (*generate) {
      check_output_extension(generate_out);
      gm::Mesh mesh;
      try {
        mesh = gm::make_genus_surface(genus, faces.value_or(20000));
      } catch (const gm::InvalidInput& e) {
        throw CommandError{kExitUsage, e.what()};
      }
      gm::io::write_mesh(mesh, generate_out);
    }
  } catch (const CommandError& e) {
    std::cerr << "genusmap: error: " << e.message << '\n';
    return e.code;
  } catch (const gm::InvalidInput& e) {
    std::cerr << "genusmap: error: " << e.what() << '\n';
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "genusmap: error: " << e.what() << '\n';
    return kExitFailed;
  }
  return kExitOk;
}
