// genusmap: command-line tool. Exit codes: 0 ok, 1 failed, 2 usage error, 3 invalid input.
// Each subcommand is one file (commands.h); this parses the command line and reports errors.
#include <iostream>
#include <memory>

#include <tbb/global_control.h>
#include <CLI/CLI.hpp>

#include "commands.h"
#include "errors.h"

namespace cli = genusmap::cli;

int main(int argc, char** argv) {
  CLI::App app{
      "genusmap: bijective maps between closed triangle meshes of any genus, and glTF morphs between them"};
  app.set_version_flag("--version", std::string("genusmap ") + GENUSMAP_VERSION);
  app.require_subcommand(1);
  cli::GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet,
               "No text report and no progress (JSON reports and errors still come)");
  app.fallthrough();  // --threads and --quiet also after the subcommand
  app.add_option("--threads", global.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);

  cli::InfoCommand info;
  const CLI::App* info_app = cli::add_info_command(app, info);
  cli::GenerateCommand generate;
  const CLI::App* generate_app = cli::add_generate_command(app, generate);
  cli::LoopsCommand loops;
  const CLI::App* loops_app = cli::add_loops_command(app, loops);
  cli::MapCommand map;
  const CLI::App* map_app = cli::add_map_command(app, map);
  cli::MorphCommand morph;
  const CLI::App* morph_app = cli::add_morph_command(app, morph);
  cli::RefineCommand refine;
  const CLI::App* refine_app = cli::add_refine_command(app, refine);
  cli::BatchCommand batch;
  const CLI::App* batch_app = cli::add_batch_command(app, batch);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
  }
  std::unique_ptr<tbb::global_control> thread_limit;
  if (global.threads > 0)
    thread_limit =
        std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, global.threads);

  try {
    if (*info_app) return cli::run_info(info);
    if (*loops_app) return cli::run_loops(loops);
    if (*map_app) return cli::run_map(map, global);
    if (*morph_app) return cli::run_morph(morph, global);
    if (*refine_app) return cli::run_refine(refine, global);
    if (*batch_app) return cli::run_batch(batch);
    if (*generate_app) return cli::run_generate(generate);
  } catch (const cli::CommandError& e) {
    std::cerr << "genusmap: error: " << e.message << '\n';
    return e.code;
  } catch (const genusmap::InvalidInput& e) {
    std::cerr << "genusmap: error: " << e.what() << '\n';
    return cli::kExitInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "genusmap: error: " << e.what() << '\n';
    return cli::kExitFailed;
  }
  return cli::kExitOk;
}
