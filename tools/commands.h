#pragma once
/// genusmap's subcommands, one file each: `add_X_command` declares X's options and help on the
/// application and binds them to an `XCommand`; `run_X` runs it once the command line is parsed.
/// Each run_X returns the exit code or throws a CommandError (cli_common.h) or another exception.
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "mesh.h"
#include "metamesh.h"
#include "morph_job.h"

namespace CLI {
class App;
}

namespace genusmap::cli {

/// `genusmap info FILE [--json]`: size, topology and defects of any readable mesh.
struct InfoCommand {
  std::string path;
  bool json = false;
};
CLI::App* add_info_command(CLI::App& app, InfoCommand& command);
int run_info(const InfoCommand& command);

/// `genusmap generate --genus G --faces N -o FILE`: a procedural closed surface.
struct GenerateCommand {
  int genus = 3;
  std::optional<Index> faces;
  std::string out;
  bool textured = false;  ///< OBJ with box-projected UVs, an MTL and a generated texture
  bool colors = false;    ///< with vertex colours from the position
  int holes = 0;          ///< round holes cut into the plate (an open surface), 0 to 6
  int parts = 1;          ///< the plate and parts - 1 small spheres (a file of several parts), 1 to 8
};
CLI::App* add_generate_command(CLI::App& app, GenerateCommand& command);
int run_generate(const GenerateCommand& command);

/// `genusmap loops FILE`: one Jacobi loop per tunnel (seed s.5), with homotopy choices.
struct LoopsCommand {
  std::string path, out;
  bool json = false;
  std::string up, view;
  std::vector<std::string> tunnel_orientations;  ///< "K:UX,UY,UZ:VX,VY,VZ" each
};
CLI::App* add_loops_command(CLI::App& app, LoopsCommand& command);
int run_loops(const LoopsCommand& command);

/// `genusmap map SRC DST`: the cross-parameterization and its metamesh.
struct MapCommand {
  std::string source, target, out, landmarks;
  bool json = false;
  bool embed_textures = false;  ///< texture images inside the glTF (else referenced by relative URI)
  std::string src_up, src_view, dst_up, dst_view;
  std::string align = "none";  ///< --align: none or auto
  int refine_passes = MetameshOptions{}.max_passes;
  double tolerance = MetameshOptions{}.tolerance;
};
CLI::App* add_map_command(CLI::App& app, MapCommand& command);
int run_map(const MapCommand& command, const GlobalOptions& global);

/// `genusmap morph SRC DST -o OUT.glb`: the animated glTF morph.
struct MorphCommand {
  MorphJob job;
  std::string json;  ///< report file ("-": standard output, "": none)
};
CLI::App* add_morph_command(CLI::App& app, MorphCommand& command);
int run_morph(const MorphCommand& command, const GlobalOptions& global);

/// `genusmap refine IN -o OUT`: OpenSubdiv refinement of a mesh or of a morph GLB.
struct RefineCommand {
  std::string in, out, json, scheme = "loop";
  int level = 1;
};
CLI::App* add_refine_command(CLI::App& app, RefineCommand& command);
int run_refine(const RefineCommand& command, const GlobalOptions& global);

/// `genusmap batch MANIFEST`: many morphs, one summary line each.
struct BatchCommand {
  std::string manifest, summary;
  int parallel_jobs = 1;
  std::string shard;  ///< "I/N": run shard I of N only
  std::string cache;  ///< a cache folder shared by a farm
  std::string merge;  ///< --merge-summaries OUT: join the summary parts given as PARTS
  std::vector<std::string> parts;
  std::string slurm;      ///< --slurm DIR: write (and with `submit`, submit) a Slurm job array
  std::size_t tasks = 0;  ///< array tasks (0: one per job, at most 8)
  int cpus_per_task = 2;
  std::string partition, time;
  std::vector<std::string> sbatch_args;
  bool submit = false;
};
CLI::App* add_batch_command(CLI::App& app, BatchCommand& command);
int run_batch(const BatchCommand& command);

}  // namespace genusmap::cli
