#include "cli_common.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "closed_surface.h"
#include "errors.h"
#include "landmark_file.h"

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

gm::Mesh load_closed_surface(const std::string& path) {
  gm::Mesh mesh = load_input(path).mesh;
  try {
    return gm::prepare_closed_surface(std::move(mesh));
  } catch (const gm::SurfaceDefect& e) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, e.what())};
  }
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

}  // namespace genusmap::cli
