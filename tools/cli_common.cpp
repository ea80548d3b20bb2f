#include "cli_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "closed_surface.h"
#include "errors.h"
#include "landmark_file.h"
#include "mesh_parts.h"
#include "mesh_validation.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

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

}  // namespace

gm::io::ImportedMesh load_input(const std::string& path) {
  try {
    return gm::io::read_mesh(path);
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
}

gm::Mesh closed_surface(const std::string& path, gm::io::ImportedMesh imported,
                        gm::SurfaceAttributes* attributes, bool allow_holes) {
  if (attributes) *attributes = std::move(imported.attributes);
  try {
    return gm::prepare_closed_surface(std::move(imported.mesh), allow_holes);
  } catch (const gm::SurfaceDefect& e) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, e.what())};
  }
}

namespace {

/// A part the gate refuses for its size alone (one triangle, a strip with fewer than 4 vertices off
/// its rim): every defect that makes a surface unreadable or non-manifold is absent.
bool too_small_to_map(const gm::TopologyReport& r) {
  return r.nonfinite_vertices == 0 && r.degenerate_faces == 0 && r.duplicate_faces == 0 &&
         r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0 && r.orientable &&
         r.zero_area_faces < r.faces;
}

}  // namespace

std::vector<gm::MeshPart> closed_parts(const std::string& path, const gm::io::ImportedMesh& file,
                                       std::vector<std::string>* too_small) {
  std::vector<gm::MeshPart> parts = gm::split_into_parts(file.mesh);
  if (too_small) too_small->assign(parts.size(), {});
  for (std::size_t i = 0; i < parts.size(); ++i) {
    try {
      parts[i].mesh = too_small ? gm::prepare_closed_surface(parts[i].mesh, true)
                                : gm::prepare_closed_surface(std::move(parts[i].mesh), true);
    } catch (const gm::SurfaceDefect& e) {
      const gm::TopologyReport r = too_small ? gm::validate_mesh(parts[i].mesh) : gm::TopologyReport{};
      if (!too_small || !too_small_to_map(r))
        throw CommandError{kExitInvalidInput,
                           gm::io::file_message(path, "part " + std::to_string(i) + " of " +
                                                          std::to_string(parts.size()) + " " + e.what())};
      if (r.inconsistent_edges) gm::orient_consistently(parts[i].mesh);
      (*too_small)[i] = std::string("too small to map: it ") + e.what();
    }
  }
  return parts;
}

gm::Mesh load_closed_surface(const std::string& path, gm::SurfaceAttributes* attributes, bool allow_holes) {
  return closed_surface(path, load_input(path), attributes, allow_holes);
}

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

void load_landmarks(const std::string& path, const gm::Mesh& source, const gm::Mesh& target,
                    gm::CrossParameterizationOptions& options) {
  if (path.empty()) return;
  try {
    const gm::io::LandmarkFile file = gm::io::read_landmark_file(path);
    const std::vector<gm::LandmarkPair> pairs = gm::io::resolve_landmarks(file, source, target);
    for (std::size_t k = 0; k < pairs.size(); ++k)
      (file.on_silhouette[k] ? options.silhouette_landmarks : options.landmarks).push_back(pairs[k]);
    options.tunnels = file.tunnels;
    options.holes = file.holes;
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
}

gm::Orientation orientation_from(const std::string& up, const std::string& view, const std::string& prefix) {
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

void check_output_extension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (!gm::io::plugins().writer_for(ext)) {
    std::string known;
    for (const auto& e : gm::io::plugins().writer_extensions()) known += (known.empty() ? "" : ", ") + e;
    throw CommandError{kExitUsage, path + ": unknown output format '" + ext + "' (writable: " + known + ")"};
  }
}

gm::SubdivisionScheme scheme_option(const std::string& name) {
  try {
    return gm::subdivision_scheme(name);
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitUsage, e.what()};
  }
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

nlohmann::json quality_json(const gm::EndQuality& start, const gm::EndQuality& end, double metamesh_ratio,
                            const gm::CompositeDistortion& composite) {
  // JSON has no infinity: an unbounded maximum is null, and degenerate_faces says why.
  const nlohmann::json max = std::isfinite(composite.max) ? nlohmann::json(composite.max) : nlohmann::json();
  return {{"start_folded_area", start.folded_area},
          {"end_folded_area", end.folded_area},
          {"start_sliver_faces", start.sliver_faces},
          {"end_sliver_faces", end.sliver_faces},
          {"metamesh_ratio", metamesh_ratio},
          {"composite_dirichlet",
           {{"mean", composite.mean},
            {"p95", composite.p95},
            {"max", max},
            {"faces", composite.faces},
            {"degenerate_faces", composite.degenerate}}},
          {"start_coverage",
           {{"source_to_start", start.input_to_frame}, {"start_to_source", start.frame_to_input}}},
          {"end_coverage", {{"target_to_end", end.input_to_frame}, {"end_to_target", end.frame_to_input}}}};
}

nlohmann::json limits_json(const gm::QualityLimits& limits) {
  return {{"start_distance", limits.start_distance},
          {"start_folded_area", limits.start_folded_area},
          {"end_folded_area", limits.end_folded_area},
          {"end_sliver_faces", limits.end_sliver_faces},
          {"end_coverage", limits.end_coverage}};
}

void add_check_verdict(const std::vector<std::string>& start_failed,
                       const std::vector<std::string>& end_failed, const gm::QualityLimits& limits,
                       nlohmann::json& checks) {
  checks["start_ok"] = start_failed.empty();
  checks["end_ok"] = end_failed.empty();
  checks["failed"] = nlohmann::json::array();
  for (const auto* list : {&start_failed, &end_failed})
    for (const std::string& phrase : *list) checks["failed"].push_back(phrase);
  checks["limits"] = limits_json(limits);
}

std::string checks_help(const std::string& written) {
  const gm::QualityLimits limits;
  char text[512];
  std::snprintf(
      text, sizeof text,
      "Exit code 1 when a check fails: t = 0 must be SRC (its genus, within %g of its diagonal both "
      "ways,\n"
      "no folded area); t = 1 must be DST's genus with at most %g%% of its area folded, %g%% sliver "
      "faces\n"
      "(an angle under 1 degree) and coverage within %g%% of DST's diagonal both ways. One line on "
      "standard\n"
      "error names the failed check and its figure; the %s and the report are still written.",
      limits.start_distance, 100 * limits.end_folded_area, 100 * limits.end_sliver_faces,
      100 * limits.end_coverage, written.c_str());
  return text;
}

void print_quality_text(const nlohmann::json& q) {
  const auto& d = q["composite_dirichlet"];
  const std::string max = d["max"].is_null() ? std::string("inf") : [&] {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", d["max"].get<double>());
    return std::string(text);
  }();
  std::printf(
      "quality   end folded %.3g%%, slivers %.3g%%, metamesh %.2fx, distortion mean %.3g p95 %.3g max %s, "
      "coverage %.3g%% / %.3g%%\n",
      100 * q["end_folded_area"].get<double>(), 100 * q["end_sliver_faces"].get<double>(),
      q["metamesh_ratio"].get<double>(), d["mean"].get<double>(), d["p95"].get<double>(), max.c_str(),
      100 * q["end_coverage"]["target_to_end"].get<double>(),
      100 * q["end_coverage"]["end_to_target"].get<double>());
  std::printf(
      "          start folded %.3g%%, slivers %.3g%%; %zu of %zu faces degenerate; coverage is target->end / "
      "end->target\n",
      100 * q["start_folded_area"].get<double>(), 100 * q["start_sliver_faces"].get<double>(),
      d["degenerate_faces"].get<std::size_t>(), d["faces"].get<std::size_t>());
}

std::string check_failure(const nlohmann::json& report) {
  const auto& failed = report["checks"]["failed"];
  if (failed.empty()) return "";
  std::string line = "check failed: ";
  for (std::size_t i = 0; i < failed.size(); ++i) {
    if (i > 0) line += "; ";
    line += failed[i].get<std::string>();
  }
  return line;
}

int check_exit_code(const char* command, const nlohmann::json& report) {
  const std::string failure = check_failure(report);
  if (failure.empty()) return kExitOk;
  std::cerr << "genusmap " << command << ": " << failure << '\n';
  return kExitFailed;
}

void emit_report(const nlohmann::json& report, const std::string& json, bool quiet,
                 const std::function<void()>& print_text) {
  if (json == "-") {
    std::cout << report.dump(2) << '\n';
  } else {
    if (!json.empty()) {
      const std::string temporary = json + ".partial";
      std::ofstream(temporary) << report.dump(2) << '\n';
      std::filesystem::rename(temporary, json);
    }
    if (!quiet) print_text();
  }
}

void add_align_option(CLI::App* command, std::string& align) {
  command
      ->add_option("--align", align,
                   "none (default): DST is oriented by --dst-up/--dst-view (default 0,1,0 / 0,0,-1) "
                   "alone. auto: find the similarity (rotation, uniform scale, translation) taking DST "
                   "onto SRC and view DST from the direction matching SRC's view, so both silhouettes "
                   "correspond; the report's `alignment` gives it. When --dst-up or --dst-view is given, "
                   "that orients DST and the alignment is only reported. (auto is not the default yet: "
                   "on most real pairs its map is more distorted than the files' own frames give)")
      ->check(CLI::IsMember({"auto", "none"}));
}

PairAlignment align_pair(const std::string& mode, const gm::Mesh& source, const gm::Mesh& target,
                         bool target_orientation_given, gm::CrossParameterizationOptions& options) {
  if (mode == "none") return {};
  if (mode != "auto") throw CommandError{kExitUsage, "align: '" + mode + "' is neither auto nor none"};
  PairAlignment pair{gm::align_surfaces(source, target), !target_orientation_given};
  if (pair.orients_target)
    options.target_orientation = pair.alignment->target_orientation(options.source_orientation);
  return pair;
}

nlohmann::json alignment_json(const PairAlignment& pair) {
  const gm::Alignment& a = *pair.alignment;
  nlohmann::json rotation = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rotation.push_back({a.rotation(i, 0), a.rotation(i, 1), a.rotation(i, 2)});
  return {{"rotation", rotation},
          {"scale", a.scale},
          {"translation", {a.translation.x(), a.translation.y(), a.translation.z()}},
          {"residual", a.residual},
          {"coarse_residual", a.coarse_residual},
          {"candidate", a.candidate},
          {"iterations", a.iterations},
          {"orients_target", pair.orients_target},
          {"seconds", a.seconds}};
}

void add_hole_pairing(const CrossParameterization& map, nlohmann::json& report) {
  if (map.source_holes == 0 && map.target_holes == 0) return;
  report["hole_pairs"] = nlohmann::json::array();
  for (const HolePair& pair : map.holes)
    report["hole_pairs"].push_back({{"src", pair.source},
                                    {"dst", pair.target},
                                    {"automatic", pair.automatic},
                                    {"distance", pair.distance}});
  report["unpaired_holes"] = map.unpaired_holes;
}

void print_hole_pairing_text(const nlohmann::json& report) {
  if (!report.contains("hole_pairs")) return;
  for (const auto& pair : report["hole_pairs"]) {
    if (pair["automatic"].get<bool>())
      std::printf(
          "holes     source %u onto target %u, paired by position (rims %.3g apart in the unit boxes)\n",
          pair["src"].get<unsigned>(), pair["dst"].get<unsigned>(), pair["distance"].get<double>());
    else
      std::printf("holes     source %u onto target %u (landmark file)\n", pair["src"].get<unsigned>(),
                  pair["dst"].get<unsigned>());
  }
  for (const auto& line : report["unpaired_holes"])
    std::printf("holes     %s: opens or closes\n", line.get<std::string>().c_str());
}

void print_alignment_text(const nlohmann::json& report) {
  if (!report.contains("alignment")) return;
  const auto& a = report["alignment"];
  const auto& r = a["rotation"];
  const double trace = r[0][0].get<double>() + r[1][1].get<double>() + r[2][2].get<double>();
  const double angle = std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0)) * 180 / 3.141592653589793;
  std::printf(
      "alignment DST onto SRC: %.1f degree rotation, scale %.4g, residual %.3g%% of the diagonal "
      "(candidate %d, %.3f s)%s\n",
      angle, a["scale"].get<double>(), 100 * a["residual"].get<double>(), a["candidate"].get<int>(),
      a["seconds"].get<double>(),
      a["orients_target"].get<bool>() ? "" : "; DST oriented by --dst-up/--dst-view");
}

}  // namespace genusmap::cli
