// `genusmap refine`: OpenSubdiv refinement of a static mesh (any readable format) or of a morph
// GLB written by `genusmap morph` (every part at both ends of its morph target, with the same
// stencils).
#include <cstdio>
#include <filesystem>
#include <optional>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "closed_surface.h"
#include "commands.h"
#include "errors.h"
#include "files.h"
#include "gltf_morph_animation_reader.h"
#include "gltf_morph_animation_writer.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morph_refine.h"
#include "subdivision.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

using Clock = std::chrono::steady_clock;

/// What refining wrote, for the report.
struct RefineFigures {
  std::size_t faces_out = 0, vertices_out = 0;
  double read_seconds = 0, refine_seconds = 0;
};

/// A morph animation refined with pinned part boundaries, written as glTF; j["input"] filled.
RefineFigures refine_animation(gm::io::MorphAnimation& animation, const std::string& in,
                               const std::string& out, int level, gm::SubdivisionScheme scheme,
                               Clock::time_point start, nlohmann::json& j) {
  RefineFigures figures;
  std::size_t faces_in = animation.fixed.triangles.size() / 3;
  for (const auto& part : animation.parts) faces_in += part.triangles.size() / 3;
  figures.read_seconds = seconds_since(start);
  const auto refine_start = Clock::now();
  try {
    animation = gm::io::refine_morph_animation(animation, {level, scheme, true});
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(in, e.what())};
  }
  figures.refine_seconds = seconds_since(refine_start);
  figures.faces_out = animation.fixed.triangles.size() / 3;
  figures.vertices_out = animation.fixed.base.size() / 3;
  for (const auto& part : animation.parts) {
    figures.faces_out += part.triangles.size() / 3;
    figures.vertices_out += part.base.size() / 3;
  }
  j["input"] = {{"file", in},
                {"faces", faces_in},
                {"animated", true},
                {"keyframes", animation.times.size()},
                {"parts", animation.parts.size() + (animation.fixed.triangles.empty() ? 0 : 1)}};
  gm::io::write_morph_animation_gltf(animation, out);
  return figures;
}

/// A static mesh as subdivision takes it: finite, no repeated vertex in a face, edge-manifold and
/// orientable; faces oriented consistently and unreferenced vertices dropped. Returns its genus
/// (when defined). \throw CommandError (invalid input) naming the file and the defect.
std::optional<int> prepare_subdivision_mesh(gm::Mesh& mesh, const std::string& in) {
  gm::TopologyReport report = gm::validate_mesh(mesh);
  auto refuse = [&](const std::string& defect) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(in, defect)};
  };
  if (report.nonfinite_vertices)
    refuse("has " + std::to_string(report.nonfinite_vertices) + " vertices with NaN or infinite coordinates");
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
  if (report.unreferenced_vertices) gm::drop_unreferenced_vertices(mesh);
  return report.genus;
}

/// A static mesh refined (its open boundary smoothed as a crease), written in the output's format;
/// j["input"] filled.
RefineFigures refine_static_mesh(const std::string& in, const std::string& out, int level,
                                 gm::SubdivisionScheme scheme, Clock::time_point start, nlohmann::json& j) {
  RefineFigures figures;
  gm::Mesh mesh = load_input(in).mesh;
  const std::optional<int> genus = prepare_subdivision_mesh(mesh, in);
  const std::size_t faces_in = mesh.num_faces();
  figures.read_seconds = seconds_since(start);
  const auto refine_start = Clock::now();
  gm::Mesh refined;
  try {
    // A static mesh's open boundary is smoothed as a crease, as modelling tools do.
    refined = gm::subdivide(mesh, {level, scheme, false});
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(in, e.what())};
  }
  figures.refine_seconds = seconds_since(refine_start);
  figures.faces_out = refined.num_faces();
  figures.vertices_out = refined.num_vertices();
  j["input"] = {{"file", in},
                {"faces", faces_in},
                {"animated", false},
                {"genus", genus ? nlohmann::json(*genus) : nlohmann::json()}};
  gm::io::write_mesh(refined, out);
  return figures;
}

/// Refines `in` into `out` and returns the report. \throw CommandError on bad input or options.
nlohmann::json refine_file(const std::string& in, const std::string& out, int level,
                           const std::string& scheme_name) {
  const gm::SubdivisionScheme scheme = scheme_option(scheme_name);
  const auto start = Clock::now();
  const std::string in_ext = gm::io::lower_extension(in);
  const bool gltf_out = gm::io::lower_extension(out) == ".glb" || gm::io::lower_extension(out) == ".gltf";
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
  const RefineFigures figures = animation ? refine_animation(*animation, in, out, level, scheme, start, j)
                                          : refine_static_mesh(in, out, level, scheme, start, j);
  j["level"] = level;
  j["scheme"] = gm::to_string(scheme);
  j["output"] = {{"file", out},
                 {"faces", figures.faces_out},
                 {"vertices", figures.vertices_out},
                 {"bytes", std::filesystem::file_size(out)}};
  const double total = seconds_since(start);
  j["seconds"] = {{"read", figures.read_seconds},
                  {"refine", figures.refine_seconds},
                  {"write", total - figures.read_seconds - figures.refine_seconds},
                  {"total", total}};
  j["refined_faces_per_second"] =
      figures.refine_seconds > 0 ? double(figures.faces_out) / figures.refine_seconds : 0.0;
  return j;
}

}  // namespace

CLI::App* add_refine_command(CLI::App& app, RefineCommand& command) {
  auto* refine = app.add_subcommand("refine", "Refine a mesh or a genusmap morph GLB with OpenSubdiv");
  refine->add_option("IN", command.in, "Mesh file, or a GLB/glTF written by genusmap morph")->required();
  refine->add_option("-o,--output", command.out, "File to write (a morph is written as .glb or .gltf)")
      ->required();
  refine->add_option("--level", command.level, "Uniform refinement levels (default 1)")
      ->check(CLI::Range(1, gm::kMaxSubdivisionLevel));
  refine->add_option("--scheme", command.scheme, "loop (default), catmark or bilinear");
  refine->add_option("--json", command.json, "Write the report as JSON to this file ('-': standard output)");
  refine->footer(
      "Example:\n  genusmap refine morph.glb -o morph-smooth.glb --level 2\n"
      "Loop multiplies the triangles by 4 per level; catmark and bilinear make 3 quads of a triangle, then 4 "
      "per\n"
      "level, written as 2 triangles each. On a morph GLB every part is refined at both ends of its morph "
      "target\n"
      "with the same stencils, keyframes and animation are kept, part boundaries stay straight (so the parts "
      "stay\n"
      "watertight) and normals are recomputed. A static mesh's open boundary is smoothed as a crease.");
  return refine;
}

int run_refine(const RefineCommand& command, const GlobalOptions& global) {
  const nlohmann::json report = refine_file(command.in, command.out, command.level, command.scheme);
  emit_report(report, command.json, global.quiet, [&] {
    std::printf(
        "refined   %s: %zu -> %zu faces (%s, level %d) in %.3f s, %.3g faces/s; wrote %s (%ju bytes)\n",
        command.in.c_str(), report["input"]["faces"].get<std::size_t>(),
        report["output"]["faces"].get<std::size_t>(), report["scheme"].get<std::string>().c_str(),
        command.level, report["seconds"]["refine"].get<double>(),
        report["refined_faces_per_second"].get<double>(), command.out.c_str(),
        report["output"]["bytes"].get<std::uintmax_t>());
  });
  return kExitOk;
}

}  // namespace genusmap::cli
