// `genusmap loops`: the seed's loop search (s.5) on one closed surface, with a homotopy choice
// (Figure 7) per --tunnel-orientation, written as the refined mesh with the loops as polylines.
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "errors.h"
#include "jacobi_loops.h"
#include "mesh_io.h"
#include "mesh_validation.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// find_tunnel_loops(); geometry too degenerate for one loop per tunnel is refused as invalid
/// input, in one line naming the file.
gm::TunnelLoops find_loops(const gm::Mesh& mesh, const gm::Orientation& orientation,
                           const std::string& path) {
  try {
    return gm::find_tunnel_loops(mesh, orientation);
  } catch (const gm::TopologyError& e) {  // geometry too degenerate for one loop per tunnel
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, e.what())};
  } catch (const gm::InvalidInput& e) {
    throw CommandError{kExitInvalidInput, gm::io::file_message(path, e.what())};
  }
}

/// A --tunnel-orientation value, K:UX,UY,UZ:VX,VY,VZ. \throw CommandError (usage).
gm::HomotopyChoice parse_homotopy_choice(const std::string& choice) {
  const auto first = choice.find(':'), second = choice.find(':', first + 1);
  std::size_t k = 0;
  try {
    if (first == std::string::npos || second == std::string::npos) throw std::invalid_argument(choice);
    k = std::stoul(choice.substr(0, first));
  } catch (const std::exception&) {
    throw CommandError{kExitUsage,
                       "--tunnel-orientation: expected K:UX,UY,UZ:VX,VY,VZ, got '" + choice + "'"};
  }
  return {k, orientation_from(choice.substr(first + 1, second - first - 1), choice.substr(second + 1))};
}

void print_loops_json(int genus, const gm::TunnelLoops& found) {
  nlohmann::json j;
  j["genus"] = genus;
  j["minima"] = found.critical.minima;
  j["maxima"] = found.critical.maxima;
  j["saddles"] = found.critical.saddles;
  j["loops"] = nlohmann::json::array();
  for (const auto& loop : found.loops.loops)
    j["loops"].push_back({{"vertices", loop.vertices.size()},
                          {"length", loop.length},
                          {"split_saddle", loop.split_saddle},
                          {"merge_saddle", loop.merge_saddle}});
  std::cout << j.dump(2) << '\n';
}

void print_loops_text(int genus, const gm::TunnelLoops& found) {
  std::printf("genus     %d\n", genus);
  std::printf("critical  %u minima, %u maxima, %u saddles\n", found.critical.minima, found.critical.maxima,
              found.critical.saddles);
  for (std::size_t i = 0; i < found.loops.loops.size(); ++i) {
    const auto& loop = found.loops.loops[i];
    std::printf("loop %-4zu %zu vertices, length %g, saddles %u -> %u\n", i, loop.vertices.size(),
                loop.length, loop.split_saddle, loop.merge_saddle);
  }
}

}  // namespace

CLI::App* add_loops_command(CLI::App& app, LoopsCommand& command) {
  auto* loops = app.add_subcommand("loops", "Find one Jacobi loop per tunnel of a closed surface");
  loops->add_option("FILE", command.path, "Closed manifold mesh")->required();
  add_orientation_options(loops, command.up, command.view);
  loops->add_flag("--json", command.json, "Print one JSON object instead of text");
  loops->add_option("--tunnel-orientation", command.tunnel_orientations,
                    "K:UX,UY,UZ:VX,VY,VZ  replace loop K by loop K found under that up/view orientation "
                    "(a loop can go around the tunnel or around its handle); repeatable");
  loops->add_option("-o,--output", command.out,
                    "Write the refined mesh with the loops: OBJ (loops as l lines) or glTF/GLB (LINE_STRIP)");
  loops->footer(
      "Example:\n  genusmap loops fertility.off --up 0,1,0 --view 0,0,-1 -o fertility-loops.glb\n"
      "The loops are simple, pairwise disjoint, and cutting along all of them leaves a genus-0 surface.");
  return loops;
}

int run_loops(const LoopsCommand& command) {
  const gm::Orientation orientation = orientation_from(command.up, command.view);
  if (!command.out.empty()) check_output_extension(command.out);
  const gm::Mesh mesh = load_closed_surface(command.path);
  const int genus = *gm::validate_mesh(mesh).genus;
  gm::TunnelLoops found = find_loops(mesh, orientation, command.path);
  for (const std::string& text : command.tunnel_orientations) {
    const gm::HomotopyChoice choice = parse_homotopy_choice(text);
    std::optional<gm::JacobiLoops> chosen = gm::choose_loop_homotopy(mesh, found.loops, choice);
    if (!chosen)
      throw CommandError{kExitUsage, "--tunnel-orientation: there is no loop " + std::to_string(choice.loop)};
    found.loops = std::move(*chosen);
  }
  if (!command.tunnel_orientations.empty())
    if (const std::string defect = gm::independent_loops_defect(found.loops.mesh, found.loops.loops);
        !defect.empty())
      throw CommandError{kExitFailed,
                         "--tunnel-orientation: the chosen loops are not independent: " + defect};
  std::vector<std::vector<gm::Index>> polylines;
  for (const auto& loop : found.loops.loops) polylines.push_back(loop.vertices);
  if (!command.out.empty()) gm::io::write_mesh(found.loops.mesh, command.out, polylines);
  if (command.json)
    print_loops_json(genus, found);
  else
    print_loops_text(genus, found);
  return kExitOk;
}

}  // namespace genusmap::cli
