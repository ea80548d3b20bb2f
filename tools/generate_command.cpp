// `genusmap generate`: a procedural closed surface of a given genus, in any writable format.
#include <filesystem>
#include <fstream>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "errors.h"
#include "files.h"
#include "mesh_io.h"
#include "procedural.h"
#include "textured_obj.h"

namespace gm = genusmap;

namespace genusmap::cli {

CLI::App* add_generate_command(CLI::App& app, GenerateCommand& command) {
  auto* generate = app.add_subcommand("generate", "Write a procedural closed surface of a given genus");
  generate->add_option("--genus", command.genus, "Genus, 0 to 32")->check(CLI::Range(0, 32));
  generate->add_option("--faces", command.faces, "Approximate face count (default 20000)")
      ->check(CLI::PositiveNumber);
  generate->add_option("-o,--output", command.out, "Output file (obj, ply, off, gltf, glb)")->required();
  generate->add_flag(
      "--textured", command.textured,
      "OBJ only: box-projected UVs (a 3 x 2 atlas, with seams), an MTL beside it and a generated "
      "checker texture NAME.png, as a textured asset comes from a modelling tool");
  generate
      ->add_option("--holes", command.holes,
                   "Round holes cut into the surface, 0 to 6 (default 0): an open surface, whose "
                   "boundary loops map and morph close with hole disks")
      ->check(CLI::Range(0, 6));
  generate
      ->add_option("--parts", command.parts,
                   "Parts in the file, 1 to 8 (default 1): the surface and PARTS - 1 small spheres above "
                   "it, as an asset modelled from separate pieces; `morph` pairs the parts of two such files")
      ->check(CLI::Range(1, 8));
  generate->add_flag("--colors", command.colors,
                     "OBJ only: vertex colours from the position (red, green, blue = x, y, z)");
  generate->footer(
      "Example:\n  genusmap generate --genus 3 --faces 20000 -o plate3.glb\n"
      "  genusmap generate --genus 1 --faces 5000 --textured -o plate1.obj   # plate1.obj, .mtl, .png\n"
      "  genusmap generate --genus 2 --faces 8000 --holes 2 -o open2.obj       # genus 2, two holes\n"
      "  genusmap generate --genus 1 --faces 8000 --parts 3 -o parts3.obj      # a plate and two spheres");
  return generate;
}

int run_generate(const GenerateCommand& command) {
  check_output_extension(command.out);
  gm::Mesh mesh;
  try {
    mesh = gm::make_genus_surface(command.genus, command.faces.value_or(20000));
    if (command.holes > 0) mesh = gm::cut_holes(mesh, command.holes);
    if (command.parts > 1) mesh = gm::add_parts(mesh, command.parts);
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitUsage, e.what()};
  }
  if (!command.textured && !command.colors) {
    gm::io::write_mesh(mesh, command.out);
    return kExitOk;
  }
  if (gm::io::lower_extension(command.out) != ".obj")
    throw CommandError{kExitUsage, command.out + ": --textured and --colors write OBJ: use .obj"};
  gm::SurfaceAttributes attributes = gm::box_projected_attributes(mesh, command.colors);
  attributes.has_material = true;
  attributes.material.name = "genusmap_checker";
  if (command.textured) {
    std::filesystem::path texture = std::filesystem::absolute(command.out);
    texture.replace_extension(".png");
    const std::string png = gm::io::checker_texture_png(256, 8, command.genus % 6);
    gm::io::write_atomically(texture, [&](const std::filesystem::path& temporary) {
      std::ofstream(temporary, std::ios::binary).write(png.data(), std::streamsize(png.size()));
    });
    attributes.material.texture_path = texture.string();
  } else {
    attributes.uv[0].clear();  // colours only
  }
  gm::io::write_textured_obj(mesh, attributes, command.out);
  return kExitOk;
}

}  // namespace genusmap::cli
