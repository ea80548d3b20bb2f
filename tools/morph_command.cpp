// `genusmap morph`: the seed's morph (s.3, s.6) between two closed surfaces of any genus, as an
// animated glTF, with optional keyframe OBJs, subdivision and a contact sheet. Each job of
// `genusmap batch` runs the same run_morph_job().
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include <unistd.h>

#include <tbb/parallel_invoke.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "cross_parameterization.h"
#include "files.h"
#include "gltf_morph_animation_writer.h"
#include "input_attributes.h"
#include "keyframe_obj_writer.h"
#include "mesh_io.h"
#include "mesh_parts.h"
#include "metamesh_attributes.h"
#include "morph.h"
#include "morph_export.h"
#include "morph_job.h"
#include "morph_refine.h"
#include "morph_scene.h"
#include "preview.h"
#include "subdivision.h"

namespace gm = genusmap;

namespace genusmap::cli {

nlohmann::json morph_report(const std::string& source_path, const std::string& target_path,
                            const gm::CrossParameterization& map, const gm::Morph& morph,
                            const gm::MorphChecks& checks, const gm::CompositeDistortion& composite,
                            const std::string& out, std::uintmax_t bytes, double duration,
                            double export_seconds, double check_seconds) {
  nlohmann::json j;
  auto input = [](const std::string& path, const gm::ParameterizedMesh& m, int genus, std::size_t loops) {
    return nlohmann::json{{"file", path}, {"genus", genus}, {"vertices", m.input_vertices}, {"loops", loops}};
  };
  j["source"] = input(source_path, map.source, map.source_genus, map.source_loops.size());
  j["target"] = input(target_path, map.target, map.target_genus, map.target_loops.size());
  j["source"]["holes"] = map.source_holes;
  j["target"]["holes"] = map.target_holes;
  add_hole_pairing(map, j);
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
  // The quality of the keyframes the file shows at both ends, and of the map between them.
  j["quality"] =
      quality_json(checks.start, checks.end, gm::metamesh_ratio(meta, map.source, map.target), composite);
  j["checks"] = {{"start_genus", checks.start_genus},
                 {"end_genus", checks.end_genus},
                 {"start_holes", checks.start.holes},
                 {"end_holes", checks.end.holes},
                 {"start_hausdorff", checks.start_distance},
                 {"end_hausdorff", checks.end_distance},
                 {"nonmanifold_edges", checks.nonmanifold_edges}};
  const gm::QualityLimits limits;
  const std::vector<std::string> start_failed =
      gm::start_failures(checks.start, map.source_genus, limits, map.source_holes);
  const std::vector<std::string> end_failed =
      gm::end_failures(checks.end, map.target_genus, limits, map.target_holes);
  add_check_verdict(start_failed, end_failed, limits, j["checks"]);
  if (checks.nonmanifold_edges > 0)
    j["checks"]["failed"].push_back("non-manifold edges in the keyframes " +
                                    std::to_string(checks.nonmanifold_edges) + " (limit 0)");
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

namespace {}  // namespace

void print_seconds_text(const nlohmann::json& t) {
  std::printf(
      "seconds   %.3f total (map %.3f, implicit fit %.3f, keyframes %.3f, export %.3f); checks %.3f; command "
      "%.3f\n",
      t["total"].get<double>(), t["map"].get<double>(), t["implicit_fit"].get<double>(),
      t["keyframes"].get<double>(), t["export"].get<double>(), t["checks"].get<double>(),
      t["command"].get<double>());
}

namespace {

void print_morph_text(const nlohmann::json& j) {
  for (const char* role : {"source", "target"}) {
    const auto& m = j[role];
    std::printf("%-9s %s: genus %d, %u vertices, %zu loops\n", role, m["file"].get<std::string>().c_str(),
                m["genus"].get<int>(), m["vertices"].get<unsigned>(), m["loops"].get<std::size_t>());
  }
  print_alignment_text(j);
  print_hole_pairing_text(j);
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
  print_quality_text(j["quality"]);
  const auto& output = j["output"];
  if (output.contains("bytes_uncompressed"))
    std::printf(
        "wrote     %s (%ju bytes, %ju plain: %.2fx smaller; largest position error %.2e of the diagonal)\n",
        output["file"].get<std::string>().c_str(), output["bytes"].get<std::uintmax_t>(),
        output["bytes_uncompressed"].get<std::uintmax_t>(),
        double(output["bytes_uncompressed"].get<std::uintmax_t>()) /
            double(std::max<std::uintmax_t>(1, output["bytes"].get<std::uintmax_t>())),
        output["max_position_error"].get<double>());
  else
    std::printf("wrote     %s (%ju bytes)\n", output["file"].get<std::string>().c_str(),
                output["bytes"].get<std::uintmax_t>());
  print_seconds_text(j["seconds"]);
}

/// The animated glTF of the morph (s.6), refined first when the job asks for it. `kept` receives
/// the unrefined animation when given (the preview and keyframe files of attributed inputs use it).
ExportFigures write_animation(const MorphJob& job, gm::SubdivisionScheme scheme, const gm::Morph& result,
                              const gm::Metamesh& metamesh, const InputAttributes& inputs,
                              const Progress& progress, gm::io::MorphAnimation* kept) {
  const auto export_start = std::chrono::steady_clock::now();
  gm::io::MorphAnimation animation = gm::io::morph_animation(result, metamesh, job.duration, "morph",
                                                             &inputs.on_metamesh, inputs.target_charts.get());
  animation.materials = inputs.materials(job.embed_textures);
  if (kept) *kept = animation;
  return write_animation_file(job, scheme, std::move(animation), progress, export_start);
}

/// Every keyframe as FOLDER/frame_0000.obj ...
void write_keyframes(const std::string& folder, const gm::Morph& result, const gm::Metamesh& metamesh) {
  std::filesystem::create_directories(folder);
  for (std::size_t k = 0; k < result.times.size(); ++k) {
    const gm::FrameSurface frame = gm::frame_surface(result, metamesh, k);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.obj", k);
    gm::io::write_mesh(gm::Mesh(frame.positions, frame.triangles), std::filesystem::path(folder) / name);
  }
}

/// The contact sheet of these frames seen from `view`, with the inputs' textures where they have them.
void write_sheet(const MorphJob& job, const std::vector<gm::io::PreviewFrame>& frames,
                 const gm::Orientation& view, const gm::SurfaceAttributes& source,
                 const gm::SurfaceAttributes& target) {
  gm::io::PreviewOptions preview_options;
  preview_options.view = view;
  std::optional<gm::io::PreviewTexture> source_texture, target_texture;
  try {
    if (source.has_material && source.material.has_texture())
      source_texture = gm::io::load_preview_texture(source.material);
    if (target.has_material && target.material.has_texture())
      target_texture = gm::io::load_preview_texture(target.material);
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
  if (source_texture) preview_options.source_texture = &*source_texture;
  if (target_texture) preview_options.target_texture = &*target_texture;
  gm::io::write_preview_png(frames, preview_options, job.preview);
}

/// The contact sheet: keyframes evenly spread from SRC to DST (both ends included), seen as SRC is
/// oriented. With a textured input (`animation` given), SRC's texture at t = 0, DST's at the end,
/// blended between by the morph weight.
void write_preview(const MorphJob& job, const gm::Morph& result, const gm::Metamesh& metamesh,
                   const gm::Orientation& view, const InputAttributes& inputs,
                   const gm::io::MorphAnimation* animation) {
  const std::size_t keys = result.times.size();
  const std::size_t shown = std::min<std::size_t>(std::size_t(job.preview_frames), keys);
  std::vector<gm::io::PreviewFrame> frames;
  for (std::size_t i = 0; i < shown; ++i) {
    const std::size_t k = shown == 1 ? 0 : (i * (keys - 1) + (shown - 1) / 2) / (shown - 1);
    if (animation) {
      frames.push_back(preview_frame(*animation, k));
      continue;
    }
    gm::FrameSurface surface = gm::frame_surface(result, metamesh, k);
    gm::io::PreviewFrame& frame = frames.emplace_back();
    frame.positions = std::move(surface.positions);
    frame.triangles = std::move(surface.triangles);
    frame.time = job.duration * double(k) / double(keys - 1);
  }
  write_sheet(job, frames, view, inputs.source, inputs.target);
}

/// --morph-space aligned: DST, its corners' attribute positions and its tunnel and hole points moved onto SRC
/// by the alignment; its orientation turns with it (the same screen directions on the moved mesh).
void move_target_onto_source(const gm::Alignment& alignment, gm::Mesh& target,
                             gm::SurfaceAttributes& attributes, gm::CrossParameterizationOptions& options) {
  gm::apply_alignment(alignment, target);
  gm::apply_alignment(alignment, attributes.corner_positions);
  auto move = [&](gm::TunnelRef& ref) {
    if (ref.point) *ref.point = alignment.apply(*ref.point);
    if (ref.corners)
      for (Eigen::Vector3d& c : *ref.corners) c = alignment.apply(c);
  };
  for (gm::LandmarkTunnel& tunnel : options.tunnels) move(tunnel.target);
  if (options.holes)
    for (gm::LandmarkHole& hole : *options.holes) move(hole.target);
  options.target_orientation =
      gm::Orientation::from_rotation(options.target_orientation.rotation * alignment.rotation.transpose());
}

}  // namespace

gm::SubdivisionScheme check_job_options(const MorphJob& job) {
  const std::string ext = std::filesystem::path(job.out).extension().string();
  if (ext != ".glb" && ext != ".gltf")
    throw CommandError{kExitUsage, job.out + ": the morph is written as glTF: use .glb or .gltf"};
  if (job.frames < 2) throw CommandError{kExitUsage, "frames: at least 2 keyframes"};
  if (!(job.duration > 0)) throw CommandError{kExitUsage, "duration: must be positive"};
  if (job.subdiv < 0 || job.subdiv > gm::kMaxSubdivisionLevel)
    throw CommandError{kExitUsage, "subdiv: a level from 0 to " + std::to_string(gm::kMaxSubdivisionLevel)};
  const gm::SubdivisionScheme scheme = scheme_option(job.subdiv_scheme);
  if (!job.preview.empty() && gm::io::lower_extension(job.preview) != ".png")
    throw CommandError{kExitUsage, job.preview + ": the preview is written as PNG: use .png"};
  if (job.preview_frames < 1) throw CommandError{kExitUsage, "preview frames: at least 1"};
  if (job.align != "auto" && job.align != "none")
    throw CommandError{kExitUsage, "align: '" + job.align + "' is neither auto nor none"};
  if (job.morph_space != "target" && job.morph_space != "aligned")
    throw CommandError{kExitUsage, "morph space: '" + job.morph_space + "' is neither target nor aligned"};
  if (job.morph_space == "aligned" && job.align != "auto")
    throw CommandError{kExitUsage, "morph space aligned: needs align auto"};
  if (!job.compress.empty() && job.compress != "meshopt")
    throw CommandError{kExitUsage,
                       "compress: '" + job.compress + "' is not a codec genusmap writes (meshopt)"};
  return scheme;
}

ExportFigures write_animation_file(const MorphJob& job, gm::SubdivisionScheme scheme,
                                   gm::io::MorphAnimation animation, const Progress& progress,
                                   std::chrono::steady_clock::time_point export_start) {
  ExportFigures figures;
  if (job.subdiv > 0) {
    progress.stage(78, "subdivision");
    const auto start = std::chrono::steady_clock::now();
    animation = gm::io::refine_morph_animation(animation, {job.subdiv, scheme, true});
    figures.subdivision_seconds = seconds_since(start);
  }
  figures.animation_faces = animation.fixed.triangles.size() / 3;
  for (const auto& part : animation.parts) figures.animation_faces += part.triangles.size() / 3;
  gm::io::GltfCompression compression;
  compression.meshopt = job.compress == "meshopt";
  compression.quantize = job.quantize || compression.meshopt;
  figures.file = gm::io::write_morph_animation_gltf(animation, job.out, compression);
  animation = {};
  figures.export_seconds = seconds_since(export_start) - figures.subdivision_seconds;
  return figures;
}

gm::io::PreviewFrame preview_frame(const gm::io::MorphAnimation& animation, std::size_t k) {
  gm::io::PreviewFrame frame;
  const double w = animation.weights[k];
  frame.blend = w;
  frame.time = animation.times[k];
  auto add = [&](const gm::io::MorphPart& part) {
    const Index offset = Index(frame.positions.size() / 3);
    for (std::size_t i = 0; i < part.base.size(); ++i)
      frame.positions.push_back(w == 0   ? part.base[i]
                                : w == 1 ? part.target[i]
                                         : part.base[i] + w * (part.target[i] - part.base[i]));
    frame.uv_source.insert(frame.uv_source.end(), part.uv_source.begin(), part.uv_source.end());
    frame.uv_target.insert(frame.uv_target.end(), part.uv_target.begin(), part.uv_target.end());
    for (std::size_t i = 0; i < part.color_base.size(); ++i)
      frame.colors.push_back(part.color_target.empty()
                                 ? part.color_base[i]
                                 : part.color_base[i] + w * (part.color_target[i] - part.color_base[i]));
    for (const Index v : part.triangles) frame.triangles.push_back(offset + v);
  };
  add(animation.fixed);
  for (const auto& part : animation.parts)
    if (part.first <= k && k <= part.last) add(part);
  return frame;
}

void write_animation_preview(const MorphJob& job, const gm::io::MorphAnimation& animation,
                             const gm::Orientation& view, const gm::SurfaceAttributes& source,
                             const gm::SurfaceAttributes& target) {
  const std::size_t keys = animation.times.size();
  const std::size_t shown = std::min<std::size_t>(std::size_t(job.preview_frames), keys);
  std::vector<gm::io::PreviewFrame> frames;
  for (std::size_t i = 0; i < shown; ++i)
    frames.push_back(
        preview_frame(animation, shown == 1 ? 0 : (i * (keys - 1) + (shown - 1) / 2) / (shown - 1)));
  write_sheet(job, frames, view, source, target);
}

void write_animation_keyframes(const std::string& folder_name, const gm::io::MorphAnimation& animation) {
  std::filesystem::create_directories(folder_name);
  const std::filesystem::path folder = folder_name;
  const bool materials = animation.materials.has_source || animation.materials.has_target;
  if (materials) gm::io::write_keyframe_mtl(animation.materials, folder / "frames.mtl");
  for (std::size_t k = 0; k < animation.times.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.obj", k);
    gm::io::write_keyframe_obj(animation, k, folder / name,
                               materials ? folder / "frames.mtl" : std::filesystem::path());
  }
}

nlohmann::json run_morph_job(const MorphJob& job, const Progress& progress) {
  const auto job_start = std::chrono::steady_clock::now();
  gm::CrossParameterizationOptions options = pair_options(job.src_up, job.src_view, job.dst_up, job.dst_view);
  const gm::SubdivisionScheme scheme = check_job_options(job);
  progress.stage(0, "reading");
  InputAttributes inputs;
  gm::io::ImportedMesh source_file = load_input(job.source), target_file = load_input(job.target);
  if (gm::count_parts(source_file.mesh) > 1 || gm::count_parts(target_file.mesh) > 1)
    return run_parts_morph_job(job, scheme, progress, std::move(source_file), std::move(target_file),
                               job_start);
  const gm::Mesh source = closed_surface(job.source, std::move(source_file), &inputs.source, true);
  gm::Mesh target = closed_surface(job.target, std::move(target_file), &inputs.target, true);
  load_landmarks(job.landmarks, source, target, options);
  const PairAlignment aligned =
      align_pair(job.align, source, target, !job.dst_up.empty() || !job.dst_view.empty(), options);
  if (job.morph_space == "aligned")
    move_target_onto_source(*aligned.alignment, target, inputs.target, options);
  progress.stage(10, "map");
  const gm::CrossParameterization map =
      cross_parameterize_files(source, target, options, job.source, job.target, job.landmarks);
  gm::MorphOptions morph_options;
  morph_options.frames = job.frames;
  morph_options.implicit.time_scale = job.time_scale;
  progress.stage(50, "implicit functions");
  const gm::Morph result = gm::build_morph(map, morph_options);
  if (inputs.any()) {
    progress.stage(72, "attributes");
    inputs.carry(map.metamesh);
  }
  progress.stage(75, "animated glTF");
  // The unrefined animation is kept for the preview and keyframe files of attributed inputs.
  const bool keep = inputs.any() && (!job.preview.empty() || !job.frames_dir.empty());
  gm::io::MorphAnimation kept;
  const ExportFigures exported =
      write_animation(job, scheme, result, map.metamesh, inputs, progress, keep ? &kept : nullptr);
  if (!job.frames_dir.empty() && keep) {
    // With attributes: each keyframe with the UVs, colours and material of the input it is nearer.
    write_animation_keyframes(job.frames_dir, kept);
  } else if (!job.frames_dir.empty()) {
    write_keyframes(job.frames_dir, result, map.metamesh);
  }
  double preview_seconds = 0;
  if (!job.preview.empty()) {
    progress.stage(82, "preview");
    const auto start = std::chrono::steady_clock::now();
    write_preview(job, result, map.metamesh, options.source_orientation, inputs, keep ? &kept : nullptr);
    preview_seconds = seconds_since(start);
  }
  progress.stage(85, "checks");
  const auto check_start = std::chrono::steady_clock::now();
  gm::MorphChecks checks;
  gm::CompositeDistortion composite;
  tbb::parallel_invoke([&] { checks = gm::check_morph(result, map.metamesh, source, target); },
                       [&] { composite = gm::composite_distortion(map.metamesh); });
  progress.done();
  nlohmann::json report = morph_report(job.source, job.target, map, result, checks, composite, job.out,
                                       std::filesystem::file_size(job.out), job.duration,
                                       exported.export_seconds, seconds_since(check_start));
  report["animation"]["subdivision"] = {{"level", job.subdiv}, {"scheme", gm::to_string(scheme)}};
  report["animation"]["glb_faces"] = exported.animation_faces;
  report["seconds"]["subdivision"] = exported.subdivision_seconds;
  if (job.quantize || !job.compress.empty()) {
    // Only with a compact encoding: without one the report stays as it was.
    report["output"]["quantize"] = true;
    report["output"]["compress"] = job.compress.empty() ? "none" : job.compress;
    report["output"]["bytes_uncompressed"] = exported.file.bytes_uncompressed;
    report["output"]["max_position_error"] = exported.file.max_position_error;
  }
  if (inputs.any()) report["attributes"] = inputs.json();  // inputs without any: the report as before
  if (aligned.alignment) {                                 // --align none: the report as before
    report["alignment"] = alignment_json(aligned);
    report["alignment"]["morph_space"] = job.morph_space;
  }
  if (!job.preview.empty()) {
    report["preview"] = {{"file", job.preview}, {"bytes", std::filesystem::file_size(job.preview)}};
    report["seconds"]["preview"] = preview_seconds;
  }
  report["seconds"]["total"] = report["seconds"]["total"].get<double>() + exported.subdivision_seconds;
  // What the user waits for: reading, the pipeline, the extra outputs and the checks.
  report["seconds"]["command"] = seconds_since(job_start);
  return report;
}

CLI::App* add_morph_command(CLI::App& app, MorphCommand& command) {
  auto* morph = app.add_subcommand(
      "morph", "Morph SRC into DST as an animated glTF: SRC's extra tunnels close, DST's open");
  morph
      ->add_option("SRC", command.job.source,
                   "Source mesh (manifold, any genus; holes and several parts allowed)")
      ->required();
  morph
      ->add_option("DST", command.job.target,
                   "Target mesh (manifold, any genus; holes and several parts allowed)")
      ->required();
  morph
      ->add_option("-o,--output", command.job.out,
                   "Animated glTF to write: .glb (binary) or .gltf (embedded buffer)")
      ->required();
  morph
      ->add_option("--frames", command.job.frames,
                   "Keyframes, SRC at the first and DST at the last (default 30)")
      ->check(CLI::Range(2, 10000));
  morph->add_option("--duration", command.job.duration, "Seconds from SRC to DST (default 2)")
      ->check(CLI::Range(1e-3, 1e6));
  morph->add_option("--frames-dir", command.job.frames_dir,
                    "Also write each keyframe as DIR/frame_0000.obj ...");
  morph->add_option("--json", command.json, "Write the report as JSON to this file ('-': standard output)");
  morph->add_option("--landmarks", command.job.landmarks,
                    "Landmark file (JSON): vertex pairs the map takes exactly onto each other, and landmark "
                    "tunnels it maps loop to loop and keeps open");
  add_pair_orientation_options(morph, command.job.src_up, command.job.src_view, command.job.dst_up,
                               command.job.dst_view);
  add_align_option(morph, command.job.align);
  morph
      ->add_option("--morph-space", command.job.morph_space,
                   "target (default): the GLB morphs SRC in its place into DST in its place; aligned: into "
                   "DST moved onto SRC by the alignment (needs --align auto; the checks then measure "
                   "against the moved DST)")
      ->check(CLI::IsMember({"target", "aligned"}));
  morph
      ->add_option(
          "--time-scale", command.job.time_scale,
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
      "both ends of the animation, its distance to SRC and DST both ways, the end keyframes' folded area and "
      "sliver\n"
      "faces, the metamesh's size over the larger input's and the map's distortion.\n" +
      checks_help("GLB"));

  morph
      ->add_option("--subdiv", command.job.subdiv,
                   "Refine the animation with OpenSubdiv this many levels (default 0)")
      ->check(CLI::Range(0, gm::kMaxSubdivisionLevel));
  morph->add_option("--subdiv-scheme", command.job.subdiv_scheme, "loop (default), catmark or bilinear");
  morph->add_flag("--quantize", command.job.quantize,
                  "Write KHR_mesh_quantization: 16-bit positions and morph deltas on one grid of the whole "
                  "animation (dequantized by a parent node), 8-bit normals; the report gives the largest "
                  "position error");
  morph
      ->add_option("--compress", command.job.compress,
                   "meshopt: EXT_meshopt_compression (a decoder is then required, e.g. three.js's "
                   "MeshoptDecoder); implies --quantize")
      ->check(CLI::IsMember({"meshopt"}));
  morph->add_flag("--embed-textures", command.job.embed_textures,
                  "Put the inputs' texture images inside the glTF; without it they are referenced by a URI "
                  "relative to the output's folder");
  morph->add_option("--preview", command.job.preview,
                    "Also write a PNG contact sheet of a few keyframes (CPU-drawn)");
  morph
      ->add_option("--preview-frames", command.job.preview_frames,
                   "Keyframes on the sheet, SRC to DST (default 6)")
      ->check(CLI::Range(1, 64));
  return morph;
}

int run_morph(const MorphCommand& command, const GlobalOptions& global) {
  const Progress progress{!global.quiet && ::isatty(STDERR_FILENO) != 0};
  const nlohmann::json report = run_morph_job(command.job, progress);
  emit_report(report, command.json, global.quiet, [&] {
    if (report.contains("parts"))
      print_parts_morph_text(report);
    else
      print_morph_text(report);
  });
  return check_exit_code("morph", report);
}

}  // namespace genusmap::cli
