#pragma once
/// One morph: what `genusmap morph` runs, and each job of `genusmap batch`.
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "morph.h"

namespace genusmap::cli {

struct MorphJob {
  std::string source, target, out, frames_dir;
  std::string src_up, src_view, dst_up, dst_view;
  int frames = MorphOptions{}.frames;
  double duration = 2.0, time_scale = 1.0;
  int subdiv = 0;  ///< OpenSubdiv levels applied to the animation (0: none)
  std::string subdiv_scheme = "loop";
  std::string preview;  ///< contact sheet PNG of a few keyframes ("" for none)
  int preview_frames = 6;
  std::string landmarks;        ///< landmark file ("" for none)
  bool quantize = false;        ///< KHR_mesh_quantization
  std::string compress;         ///< "meshopt" (EXT_meshopt_compression, implies quantize) or "" for none
  bool embed_textures = false;  ///< texture images inside the glTF (else referenced by relative URI)
  std::string align = "none";   ///< --align: none, or auto (DST onto SRC, align_pair())
  std::string morph_space = "target";  ///< --morph-space: target (DST in its place) or aligned (onto SRC)
};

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

/// Runs the morph and returns its report. \throw CommandError (bad input or options) or another
/// exception (a stage failed); no output is left then (the GLB is written last but for its frames).
/// A result that fails its checks is no exception: the GLB is written and the report's
/// checks.failed names each failed check (check_failure()); `morph` then exits 1 and `batch` marks
/// the job failed.
nlohmann::json run_morph_job(const MorphJob& job, const Progress& progress = {});

}  // namespace genusmap::cli
