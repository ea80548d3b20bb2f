// `genusmap info`: what validate_mesh() finds in any readable mesh, as text or JSON.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "mesh_parts.h"
#include "mesh_validation.h"

namespace gm = genusmap;

namespace genusmap::cli {

namespace {

/// The texture a material names, as a user reads it: the path, or "embedded"; empty without one.
std::string texture_of(const gm::SurfaceMaterial& m) {
  if (!m.texture_bytes.empty()) return "embedded";
  return m.texture_path;
}

bool texture_exists(const gm::SurfaceMaterial& m) {
  if (!m.texture_bytes.empty()) return true;
  std::error_code ignored;
  return !m.texture_path.empty() && std::filesystem::is_regular_file(m.texture_path, ignored);
}

int uv_sets(const gm::SurfaceAttributes& a) { return int(a.has_uv(0)) + int(a.has_uv(1)); }

/// A string from the file on one line of text output (names and paths are the file's bytes).
std::string printable(std::string text) {
  for (char& c : text)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
  return text;
}

/// Only for files with attributes, so that the report of every other file reads as it always has.
void add_attributes(nlohmann::json& j, const gm::SurfaceAttributes& a) {
  if (a.empty()) return;
  j["uv_sets"] = uv_sets(a);
  j["vertex_colors"] = a.has_color();
  if (!a.has_material) return;
  nlohmann::json m;
  m["name"] = a.material.name;
  m["base_color"] = a.material.base_color;
  if (a.material.has_texture()) {
    m["texture"] = texture_of(a.material);
    m["texture_exists"] = texture_exists(a.material);
    m["texture_uv_set"] = a.material.texture_uv_set;
    if (!a.material.texture_mime.empty()) m["texture_mime"] = a.material.texture_mime;
  } else {
    m["texture"] = nullptr;
  }
  m["materials_dropped"] = a.materials_dropped;
  j["material"] = m;
}

void print_attributes(const gm::SurfaceAttributes& a) {
  if (a.empty()) return;
  std::printf("uv sets            %d\n", uv_sets(a));
  std::printf("vertex colours     %s\n", a.has_color() ? "yes" : "no");
  if (!a.has_material) return;
  const gm::SurfaceMaterial& m = a.material;
  std::printf("material           '%s', base colour [%g, %g, %g, %g]\n", printable(m.name).c_str(),
              m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]);
  if (!m.texture_bytes.empty())
    std::printf("texture            embedded (%s, %zu bytes), UV set %d\n", m.texture_mime.c_str(),
                m.texture_bytes.size(), m.texture_uv_set);
  else if (!m.texture_path.empty())
    std::printf("texture            %s%s, UV set %d\n", printable(m.texture_path).c_str(),
                texture_exists(m) ? "" : " (missing)", m.texture_uv_set);
  else
    std::printf("texture            none\n");
  if (a.materials_dropped) std::printf("other materials    %zu (not carried)\n", a.materials_dropped);
}

/// The file's parts as `morph` splits it (split_into_parts(): faces joined by edges; a vertex two
/// parts share belongs to both), each validated on its own, and per face its part.
struct Parts {
  std::vector<gm::TopologyReport> reports;
  std::vector<gm::Index> part_of_face;
};

Parts file_parts(const gm::Mesh& mesh) {
  Parts out;
  out.part_of_face.assign(mesh.num_faces(), 0);
  std::vector<gm::MeshPart> parts = gm::split_into_parts(mesh);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    for (const gm::Index f : parts[i].face) out.part_of_face[f] = gm::Index(i);
    out.reports.push_back(gm::validate_mesh(parts[i].mesh));
  }
  return out;
}

nlohmann::json info_json(const gm::TopologyReport& r, const Parts& parts) {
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
  j["orientable"] = r.orientable;
  j["inconsistent_edges"] = r.inconsistent_edges;
  // Each boundary loop (a hole's rim), numbered as a landmark file's "holes" name them.
  j["holes"] = nlohmann::json::array();
  for (const gm::BoundaryLoop& loop : r.loops)
    j["holes"].push_back({{"edges", loop.edges},
                          {"vertices", loop.vertices},
                          {"length", loop.length},
                          {"point", loop.point},
                          {"part", parts.part_of_face[loop.face]}});
  // Each part, numbered as a landmark file's "parts" name them and as `morph` pairs them.
  j["parts"] = nlohmann::json::array();
  for (const gm::TopologyReport& p : parts.reports)
    j["parts"].push_back({{"vertices", p.vertices - p.unreferenced_vertices},
                          {"faces", p.faces},
                          {"boundary_loops", p.boundary_loops},
                          {"genus", p.genus ? nlohmann::json(*p.genus) : nlohmann::json(nullptr)}});
  j["bbox_min"] = r.bbox_min;
  j["bbox_max"] = r.bbox_max;
  return j;
}

void print_info_text(const std::string& path, const gm::io::ImportedMesh& in, const gm::TopologyReport& r,
                     const Parts& parts) {
  auto yes = [](bool b) { return b ? "yes" : "no"; };
  std::printf("file               %s\n", path.c_str());
  std::printf("vertices           %u\n", r.vertices);
  std::printf("faces              %u\n", r.faces);
  std::printf("edges              %u\n", r.edges);
  std::printf("components         %u\n", r.components);
  if (parts.reports.size() != r.components)
    std::printf(
        "parts              %zu (faces joined by edges: what morph pairs; a vertex two share is in both)\n",
        parts.reports.size());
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
  print_attributes(in.attributes);
  std::printf("euler              %lld\n", r.euler_characteristic);
  if (r.genus)
    std::printf("genus              %d\n", *r.genus);
  else
    std::printf("genus              undefined (non-manifold or non-orientable)\n");
  // Holes and parts one line each, the first ten (the JSON has them all).
  constexpr std::size_t kListed = 10;
  for (std::size_t i = 0; i < r.loops.size() && i < kListed; ++i) {
    const gm::BoundaryLoop& h = r.loops[i];
    std::printf("hole %-13zu %u edges, %u vertices, length %g, at [%g, %g, %g], part %u\n", i, h.edges,
                h.vertices, h.length, h.point[0], h.point[1], h.point[2], parts.part_of_face[h.face]);
  }
  if (r.loops.size() > kListed)
    std::printf("                   ... %zu holes more\n", r.loops.size() - kListed);
  for (std::size_t i = 0; parts.reports.size() > 1 && i < parts.reports.size() && i < kListed; ++i) {
    const gm::TopologyReport& p = parts.reports[i];
    std::printf("part %-13zu %u vertices, %u faces, %u boundary loops, genus %s\n", i,
                p.vertices - p.unreferenced_vertices, p.faces, p.boundary_loops,
                p.genus ? std::to_string(*p.genus).c_str() : "undefined");
  }
  if (parts.reports.size() > kListed)
    std::printf("                   ... %zu parts more\n", parts.reports.size() - kListed);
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
  const Parts parts = file_parts(in.mesh);
  if (command.json) {
    nlohmann::json j = info_json(report, parts);
    add_attributes(j, in.attributes);
    // A name or path from the file need not be UTF-8.
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  } else {
    print_info_text(command.path, in, report, parts);
  }
  return kExitOk;
}

}  // namespace genusmap::cli
