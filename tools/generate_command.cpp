// `genusmap generate`: a procedural closed surface of a given genus, in any writable format.
#include <CLI/CLI.hpp>

#include "commands.h"
#include "errors.h"
#include "mesh_io.h"
#include "procedural.h"

namespace gm = genusmap;

namespace genusmap::cli {

CLI::App* add_generate_command(CLI::App& app, GenerateCommand& command) {
  auto* generate = app.add_subcommand("generate", "Write a procedural closed surface of a given genus");
  generate->add_option("--genus", command.genus, "Genus, 0 to 32")->check(CLI::Range(0, 32));
  generate->add_option("--faces", command.faces, "Approximate face count (default 20000)")
      ->check(CLI::PositiveNumber);
  generate->add_option("-o,--output", command.out, "Output file (obj, ply, off, gltf, glb)")->required();
  generate->footer("Example:\n  genusmap generate --genus 3 --faces 20000 -o plate3.glb");
  return generate;
}

int run_generate(const GenerateCommand& command) {
  check_output_extension(command.out);
  gm::Mesh mesh;
  try {
    mesh = gm::make_genus_surface(command.genus, command.faces.value_or(20000));
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitUsage, e.what()};
  }
  gm::io::write_mesh(mesh, command.out);
  return kExitOk;
}

}  // namespace genusmap::cli
