// genusmap: command-line tool. Exit codes: 0 ok, 1 failed, 2 usage error, 3 invalid input.
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include "errors.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "procedural.h"

namespace gm = genusmap;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInvalidInput = 3;

/// An error that already knows its exit code.
struct CommandError {
  int code;
  std::string message;
};

gm::io::ImportedMesh load_input(const std::string& path) {
  try {
    return gm::io::read_mesh(path);
  } catch (const gm::IoError& e) {
    throw CommandError{kExitInvalidInput, e.what()};
  }
}

void check_output_extension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (!gm::io::plugins().writer_for(ext)) {
    std::string known;
    for (const auto& e : gm::io::plugins().writer_extensions()) known += (known.empty() ? "" : ", ") + e;
    throw CommandError{kExitUsage, path + ": unknown output format '" + ext + "' (writable: " + known + ")"};
  }
}

nlohmann::json info_json(const gm::TopologyReport& r) {
  nlohmann::json j;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["components"] = r.components;
  j["boundary_loops"] = r.boundary_loops;
  j["nonmanifold_edges"] = r.nonmanifold_edges;
  j["nonmanifold_vertices"] = r.nonmanifold_vertices;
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
  if (!r.orientable)
    std::printf("orientation        not orientable\n");
  else if (r.inconsistent_edges)
    std::printf("orientation        %u edges with inconsistently oriented faces\n", r.inconsistent_edges);
  else
    std::printf("orientation        consistent\n");
  std::printf("degenerate faces   %u repeat a vertex, %u have zero area\n", r.degenerate_faces, r.zero_area_faces);
  std::printf("unreferenced       %u vertices\n", r.unreferenced_vertices);
  std::printf("welded on import   %u vertices at exactly the same position\n", in.welded_vertices);
  std::printf("euler              %lld\n", r.euler_characteristic);
  if (r.genus)
    std::printf("genus              %d\n", *r.genus);
  else
    std::printf("genus              undefined (non-manifold or non-orientable)\n");
  std::printf("closed             %s\n", yes(r.closed()));
  std::printf("manifold           %s\n", yes(r.manifold()));
  std::printf("bbox               [%g, %g, %g] .. [%g, %g, %g]\n", r.bbox_min[0], r.bbox_min[1], r.bbox_min[2],
              r.bbox_max[0], r.bbox_max[1], r.bbox_max[2]);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"genusmap: bijective maps between closed triangle meshes of any genus, and glTF morphs between them"};
  app.set_version_flag("--version", std::string("genusmap ") + GENUSMAP_VERSION);
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "Worker threads (default: all cores)")->check(CLI::PositiveNumber);

  std::string info_path;
  bool info_as_json = false;
  auto* info = app.add_subcommand("info", "Report a mesh's size, topology and defects");
  info->add_option("FILE", info_path, "Mesh file (obj, ply, stl, off, gltf, glb, fbx, dae)")->required();
  info->add_flag("--json", info_as_json, "Print one JSON object instead of text");
  info->footer(
      "Example:\n  genusmap info bunny.obj --json\n"
      "Exit 0 for any readable mesh (an open or non-manifold mesh is reported, not refused).");

  int genus = 3;
  std::optional<gm::Index> faces;
  std::string generate_out;
  auto* generate = app.add_subcommand("generate", "Write a procedural closed surface of a given genus");
  generate->add_option("--genus", genus, "Genus, 0 to 32")->check(CLI::Range(0, 32));
  generate->add_option("--faces", faces, "Approximate face count (default 20000)")->check(CLI::PositiveNumber);
  generate->add_option("-o,--output", generate_out, "Output file (obj, ply, off, gltf, glb)")->required();
  generate->footer("Example:\n  genusmap generate --genus 3 --faces 20000 -o plate3.glb");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);

  try {
    if (*info) {
      const gm::io::ImportedMesh in = load_input(info_path);
      const gm::TopologyReport report = gm::validate_mesh(in.mesh);
      if (info_as_json)
        std::cout << info_json(report).dump(2) << '\n';
      else
        print_info_text(info_path, in, report);
    } else if (*generate) {
      check_output_extension(generate_out);
      gm::Mesh mesh;
      try {
        mesh = gm::make_genus_surface(genus, faces.value_or(20000));
      } catch (const gm::InvalidInput& e) {
        throw CommandError{kExitUsage, e.what()};
      }
      gm::io::write_mesh(mesh, generate_out);
    }
  } catch (const CommandError& e) {
    std::cerr << "genusmap: error: " << e.message << '\n';
    return e.code;
  } catch (const gm::InvalidInput& e) {
    std::cerr << "genusmap: error: " << e.what() << '\n';
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "genusmap: error: " << e.what() << '\n';
    return kExitFailed;
  }
  return kExitOk;
}
