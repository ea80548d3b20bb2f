#pragma once
/// What every genusmap subcommand shares: exit codes and the error that carries one, reading the
/// input meshes, screen orientations and other options, and writing reports.
/// Exit codes: 0 ok, 1 failed (a stage failed, or `map` / `morph` wrote their file but its checks
/// failed), 2 usage error, 3 invalid input.
#include <chrono>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "alignment.h"
#include "cross_parameterization.h"
#include "mesh_io.h"
#include "mesh_parts.h"
#include "metamesh_quality.h"
#include "orientation.h"
#include "subdivision.h"

namespace CLI {
class App;
}

namespace genusmap::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInvalidInput = 3;

/// An error that already knows its exit code.
struct CommandError {
  int code;
  std::string message;
};

/// Options given before or after the subcommand.
struct GlobalOptions {
  int threads = 0;  ///< worker threads (0: all cores)
  bool quiet = false;
};

/// Any readable mesh. \throw CommandError (invalid input) naming the file.
io::ImportedMesh load_input(const std::string& path);

/// A closed, manifold, single-component surface ready for the pipeline (prepare_closed_surface()).
/// \throw CommandError (invalid input): one line naming the file and the defect.
/// attributes: when given, the file's UVs, colours and material go there (empty when it has none).
/// allow_holes: an open surface passes too (`map` and `morph` close its holes with hole disks).
Mesh load_closed_surface(const std::string& path, SurfaceAttributes* attributes = nullptr,
                         bool allow_holes = false);
/// The parts of a file read from `path` (split_into_parts()), each through the closed-surface gate
/// with holes allowed; each part's `mesh` is the gated one (oriented; its faces in the same order,
/// so `face` still names them in the file). With `too_small`, a part refused for its size alone (a
/// loose triangle, fewer than 4 vertices off its rim) is kept as it is (oriented) and its entry
/// says why; every other entry is empty.
/// \throw CommandError (invalid input) naming the file, the part and its defect
/// ("part 0 of 2 is not manifold: ...").
std::vector<MeshPart> closed_parts(const std::string& path, const io::ImportedMesh& file,
                                   std::vector<std::string>* too_small = nullptr);
/// load_closed_surface() of a mesh already read from `path`.
Mesh closed_surface(const std::string& path, io::ImportedMesh imported, SurfaceAttributes* attributes,
                    bool allow_holes);

/// The cross-parameterization of two loaded inputs; an input too degenerate for the loop search is
/// refused as invalid input, in one line naming its file, and landmarks that cannot be honoured in
/// one line naming the landmark file.
CrossParameterization cross_parameterize_files(const Mesh& source, const Mesh& target,
                                               const CrossParameterizationOptions& options,
                                               const std::string& source_path, const std::string& target_path,
                                               const std::string& landmarks_path);

/// The landmark pairs and tunnels of a landmark file ("" for none) on the two loaded meshes, into
/// `options`.
void load_landmarks(const std::string& path, const Mesh& source, const Mesh& target,
                    CrossParameterizationOptions& options);

/// The orientation of --PREFIXup / --PREFIXview values ("X,Y,Z", "" for the default).
/// \throw CommandError (usage) naming the option.
Orientation orientation_from(const std::string& up, const std::string& view, const std::string& prefix = "");

/// Both meshes' orientations from --src-up/--src-view/--dst-up/--dst-view.
CrossParameterizationOptions pair_options(const std::string& src_up, const std::string& src_view,
                                          const std::string& dst_up, const std::string& dst_view);

void add_orientation_options(CLI::App* command, std::string& up, std::string& view);
void add_pair_orientation_options(CLI::App* command, std::string& src_up, std::string& src_view,
                                  std::string& dst_up, std::string& dst_view);

/// --align and its help: `none` (the default) or `auto`.
void add_align_option(CLI::App* command, std::string& align);

/// What --align gives a pair: with `auto`, the similarity taking DST onto SRC (align_surfaces());
/// it orients DST (Alignment::target_orientation of SRC's orientation) unless the user gave
/// --dst-up or --dst-view (`target_orientation_given`), which then win. With `none`, nothing.
struct PairAlignment {
  std::optional<Alignment> alignment;
  bool orients_target = false;
};
/// \throw CommandError (usage) for a mode other than auto or none.
PairAlignment align_pair(const std::string& mode, const Mesh& source, const Mesh& target,
                         bool target_orientation_given, CrossParameterizationOptions& options);

/// The report's "alignment": rotation (3 rows), scale, translation, residual (of SRC's diagonal),
/// coarse_residual, candidate, iterations, orients_target, seconds.
nlohmann::json alignment_json(const PairAlignment& pair);
/// Its line in a text report (nothing without an alignment).
void print_alignment_text(const nlohmann::json& report);

/// The report's "hole_pairs" (src, dst, automatic, distance: the rims' distance in the unit
/// boxes for an automatic pair) and "unpaired_holes" (one line per hole left unpaired, why); both
/// only when either input has a hole.
void add_hole_pairing(const CrossParameterization& map, nlohmann::json& report);
/// Their lines in a text report (nothing without holes).
void print_hole_pairing_text(const nlohmann::json& report);

/// \throw CommandError (usage) unless a mesh writer is registered for the path's extension.
void check_output_extension(const std::string& path);

/// --scheme / --subdiv-scheme values, refused as a usage error.
SubdivisionScheme scheme_option(const std::string& name);

double seconds_since(std::chrono::steady_clock::time_point start);

/// The quality figures of a map or morph, under the names every report uses (`map`, `morph`, the
/// batch summary): start_/end_folded_area, start_/end_sliver_faces, metamesh_ratio,
/// composite_dirichlet {mean, p95, max (null: infinite, a face is degenerate), faces,
/// degenerate_faces}, start_coverage {source_to_start, start_to_source}, end_coverage
/// {target_to_end, end_to_target} (of that input's diagonal).
nlohmann::json quality_json(const EndQuality& start, const EndQuality& end, double metamesh_ratio,
                            const CompositeDistortion& composite);

/// The limits of QualityLimits as a report states them.
nlohmann::json limits_json(const QualityLimits& limits);

/// The report's "checks": start_ok, end_ok, failed (one phrase per failed check), limits.
void add_check_verdict(const std::vector<std::string>& start_failed,
                       const std::vector<std::string>& end_failed, const QualityLimits& limits,
                       nlohmann::json& checks);

/// The --help paragraph on the checks and exit code 1, with the limits of QualityLimits; `written`
/// names what is still written when a check fails.
std::string checks_help(const std::string& written);

/// The text report's quality lines from quality_json().
void print_quality_text(const nlohmann::json& quality);

/// "check failed: A; B" from a report's checks.failed; "" when every check passed.
std::string check_failure(const nlohmann::json& report);

/// After the report of `map` or `morph` is out: when a check failed, one line on standard error
/// ("genusmap morph: check failed: end folded area 10.1% (limit 0.1%)") and kExitFailed; else kExitOk.
int check_exit_code(const char* command, const nlohmann::json& report);

/// A command's report as --json asks: "-" prints the JSON alone; a path writes it there and the
/// text report (`print_text`) still comes unless --quiet; "" prints the text report unless --quiet.
/// A report file is written beside its path and renamed onto it.
void emit_report(const nlohmann::json& report, const std::string& json, bool quiet,
                 const std::function<void()>& print_text);

}  // namespace genusmap::cli
