#pragma once
/// Internal to `genusmap morph`: the pieces a single-part morph (morph_command.cpp) and a morph of
/// files with several parts (morph_parts.cpp) share.
#include <chrono>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "gltf_morph_animation_writer.h"
#include "mesh_io.h"
#include "metamesh_quality.h"
#include "morph.h"
#include "morph_animation.h"
#include "morph_job.h"
#include "orientation.h"
#include "preview.h"
#include "subdivision.h"
#include "surface_attributes.h"

namespace genusmap::cli {

/// The job's options that can be refused before anything is read. \throw CommandError (usage).
SubdivisionScheme check_job_options(const MorphJob& job);

struct ExportFigures {
  std::size_t animation_faces = 0;  ///< triangles in the written file
  double export_seconds = 0, subdivision_seconds = 0;
  io::GltfMorphFigures file;
};

/// The animation written as the job asks (refined first with --subdiv, quantized or compressed);
/// export_seconds counts from `export_start` and leaves the subdivision out.
ExportFigures write_animation_file(const MorphJob& job, SubdivisionScheme scheme,
                                   io::MorphAnimation animation, const Progress& progress,
                                   std::chrono::steady_clock::time_point export_start);

/// Keyframe k of an animation as the preview draws it: the parts shown at k, at k's weight, with
/// both inputs' UVs and the colours at that weight.
io::PreviewFrame preview_frame(const io::MorphAnimation& animation, std::size_t k);

/// The contact sheet of an animation seen from `view`, with the inputs' textures when they have them
/// (SRC's at t = 0, DST's at the end, blended by the morph weight).
void write_animation_preview(const MorphJob& job, const io::MorphAnimation& animation,
                             const Orientation& view, const SurfaceAttributes& source,
                             const SurfaceAttributes& target);

/// Every keyframe of an animation as FOLDER/frame_0000.obj ... (with its materials' MTL when it has any).
void write_animation_keyframes(const std::string& folder, const io::MorphAnimation& animation);

/// The report of one pair's morph (also each part pair's in a morph of several parts).
nlohmann::json morph_report(const std::string& source_path, const std::string& target_path,
                            const CrossParameterization& map, const Morph& morph, const MorphChecks& checks,
                            const CompositeDistortion& composite, const std::string& out,
                            std::uintmax_t bytes, double duration, double export_seconds,
                            double check_seconds);

/// The text report's "seconds" line of a morph report's `seconds`.
void print_seconds_text(const nlohmann::json& seconds);

/// The text report of a morph of several parts (morph_parts.cpp).
void print_parts_morph_text(const nlohmann::json& report);

/// The morph of two files of which one has several parts (mesh_parts.h): parts paired
/// (pair_parts()), each pair morphed as run_morph_job() morphs a single pair, the parts without a
/// partner shrinking to the other file's nearest surface point or growing from it, all in one
/// animation. \throw CommandError as run_morph_job().
nlohmann::json run_parts_morph_job(const MorphJob& job, SubdivisionScheme scheme, const Progress& progress,
                                   io::ImportedMesh source_file, io::ImportedMesh target_file,
                                   std::chrono::steady_clock::time_point job_start);

}  // namespace genusmap::cli
