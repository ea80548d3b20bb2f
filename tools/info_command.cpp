// `genusmap info`: what validate_mesh() finds in any readable mesh, as text or JSON.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "mesh_validation.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

nlohmann::json info_json(const gm::TopologyReport& r) {
  nlohmann::json j;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["components"] = r.components;
  j["boundary_loops"] = r.boundary_loops;
  j["nonmanifold_edges"] = r.nonmanifold_edges;
  j["nonmanifold_vertices"] = r.nonmanifold_vertices;
  j["duplicate_faces"] = r.duplicate_faces;
  j["closed"] = r.closed();
  j["manifold"] = r.manifold();
  j["genus"] = r.genus ? nlohmann::json(*r.genus) : nlohmann::json(nullptr);
  j["bbox_min"] = r.bbox_min;
  j["bbox_max"] = r.bbox_max;
  return j;
}

void print_info_text(const std::string& path, const gm::io::ImportedMesh& in, const gm::TopologyReport& r) {
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::printf("file               %s\n", path.c_str());
  std::printf("vertices           %u\n", r.vertices);
  std::printf("faces              %u\n", r.faces);
  std::printf("edges              %u\n", r.edges);
  std::printf("components         %u\n", r.components);
  std::printf("boundary loops     %u (%u boundary edges)\n", r.boundary_loops, r.boundary_edges);
  std::printf("non-manifold       %u edges, %u vertices\n", r.nonmanifold_edges, r.nonmanifold_vertices);
  if (r.duplicate_faces) std::printf("duplicate faces    %u\n", r.duplicate_faces);
  if (!r.orientable)
    std::printf("orientation        not orientable\n");
  else if (r.inconsistent_edges)
    std::printf("orientation        %u edges with inconsistently oriented faces\n", r.inconsistent_edges);
  else
    std::printf("orientation        consistent\n");
  std::printf("degenerate faces   %u repeat a vertex, %u have zero area\n", r.degenerate_faces,
              r.zero_area_faces);
  std::printf("unreferenced       %u vertices\n", r.unreferenced_vertices);
  std::printf("welded on import   %u vertices at exactly the same position\n", in.welded_vertices);
  std::printf("euler              %lld\n", r.euler_characteristic);
  if (r.genus)
    std::printf("genus              %d\n", *r.genus);
  else
    std::printf("genus              undefined (non-manifold or non-orientable)\n");
  std::printf("closed             %s\n", yes(r.closed()));
  std::printf("manifold           %s\n", yes(r.manifold()));
  std::printf("bbox               [%g, %g, %g] .. [%g, %g, %g]\n", r.bbox_min[0], r.bbox_min[1],
              r.bbox_min[2], r.bbox_max[0], r.bbox_max[1], r.bbox_max[2]);
}

}  // namespace

CLI::App* add_info_command(CLI::App& app, InfoCommand& command) {
  auto* info = app.add_subcommand("info", "Report a mesh's size, topology and defects");
  info->add_option("FILE", command.path, "Mesh file (obj, ply, stl, off, gltf, glb, fbx, dae)")->required();
  info->add_flag("--json", command.json, "Print one JSON object instead of text");
  info->footer(
      "Example:\n  genusmap info bunny.obj --json\n"
      "Exit 0 for any readable mesh (an open or non-manifold mesh is reported, not refused).");
  return info;
}

int run_info(const InfoCommand& command) {
  const gm::io::ImportedMesh in = load_input(command.path);
  const gm::TopologyReport report = gm::validate_mesh(in.mesh);
  if (command.json)
    std::cout << info_json(report).dump(2) << '\n';
  else
    print_info_text(command.path, in, report);
  return kExitOk;
}

}  // namespace genusmap::cli
