#pragma once
// What the fuzz targets do with one input, as plain functions: the libFuzzer entry points in
// fuzz_import.cpp and fuzz_loops.cpp call them, and tests/fuzz_regression_test.cpp feeds the saved
// inputs of fuzz/regressions/ through the very same code. Each returns an empty string, or the
// invariant the input broke (the fuzz targets abort on it). Refusals at genusmap's boundary
// (IoError, InvalidInput, TopologyError) are the expected outcome for most inputs, not failures.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "errors.h"
#include "jacobi_loops.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "orientation.h"
#include "procedural.h"
#include "weld.h"

namespace genusmap::fuzz {

/// The reader extensions the import target chooses from with the input's first byte.
inline constexpr std::array<const char*, 8> kImportExtensions = {"obj", "off",  "ply", "stl",
                                                                 "glb", "gltf", "fbx", "dae"};

/// The largest mesh the loop target hands to the loop search: small meshes keep it fast.
inline constexpr Index kMaxLoopFaces = 2000;

inline void write_bytes(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

/// An error a user reads must be one line that names the file.
inline std::string message_defect(const std::filesystem::path& file, const char* what) {
  const std::string message = what;
  if (message.rfind(file.string() + ": ", 0) != 0)
    return "error does not start with the file name: " + message;
  if (message.find('\n') != std::string::npos || message.find('\r') != std::string::npos)
    return "error is not one line: " + message;
  if (message.size() <= file.string().size() + 2) return "error names no defect: " + message;
  return {};
}

/// What `load_closed_surface` in tools/genusmap.cpp does after reading: orient a consistently
/// orientable closed manifold, refuse anything else with closed_surface_defect(), drop unreferenced
/// vertices, build the corner table. Empty `defect` and a mesh with its corner table on success;
/// `broken` is set when validation accepted a mesh the corner table then refused.
struct ClosedSurface {
  Mesh mesh;
  std::string defect, broken;
  int genus = 0;
};

inline ClosedSurface prepare_closed_surface(Mesh mesh) {
  ClosedSurface out;
  TopologyReport report = validate_mesh(mesh);
  if (report.orientable && report.inconsistent_edges && report.manifold() && report.closed()) {
    orient_consistently(mesh);
    report = validate_mesh(mesh);
    if (report.inconsistent_edges) out.broken = "orient_consistently left inconsistent edges";
  }
  out.defect = closed_surface_defect(report);
  if (!out.defect.empty()) return out;
  if (!report.genus) {
    out.broken = "an accepted closed surface has no genus";
    return out;
  }
  out.genus = *report.genus;
  if (report.unreferenced_vertices) {
    std::vector<double> positions;
    for (Index v = 0; v < mesh.num_vertices(); ++v)
      positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
    std::vector<Index> triangles(mesh.triangles().begin(), mesh.triangles().end());
    remove_unreferenced_vertices(positions, triangles);
    mesh = Mesh(positions, triangles);
  }
  try {
    mesh.build_corner_table();
  } catch (const TopologyError& e) {
    out.broken = std::string("validation accepted a mesh the corner table refuses: ") + e.what();
    return out;
  }
  out.mesh = std::move(mesh);
  return out;
}

/// Import, validation and `info`: data[0] picks the extension, the rest is the file, written into
/// `folder`. Checks the reader's contract (indices in range, finite coordinates, errors of one
/// line naming the file) and that validation and the corner table agree.
inline std::string import_one(std::span<const std::uint8_t> data, const std::filesystem::path& folder) {
  if (data.empty()) return {};
  const std::filesystem::path file =
      folder / (std::string("input.") + kImportExtensions[data[0] % kImportExtensions.size()]);
  write_bytes(file, data.subspan(1));
  io::ImportedMesh imported;
  try {
    imported = io::read_mesh(file);
  } catch (const IoError& e) {
    return message_defect(file, e.what());
  }
  const Mesh& mesh = imported.mesh;
  const Index nv = mesh.num_vertices();
  for (const Index v : mesh.triangles())
    if (v >= nv) return "read_mesh returned a face index out of range";
  for (Index v = 0; v < nv; ++v)
    if (!std::isfinite(mesh.x()[v]) || !std::isfinite(mesh.y()[v]) || !std::isfinite(mesh.z()[v]))
      return "read_mesh returned a non-finite coordinate";
  if (mesh.num_faces() == 0) return "read_mesh returned a mesh without faces";

  // `genusmap info`: the report of any readable mesh.
  const TopologyReport report = validate_mesh(mesh);
  if (report.vertices != nv || report.faces != mesh.num_faces()) return "validate_mesh miscounts";
  if (report.unreferenced_vertices > nv || report.boundary_edges > report.edges)
    return "validate_mesh counts are inconsistent";
  for (int k = 0; k < 3; ++k)
    if (!(report.bbox_min[k] <= report.bbox_max[k])) return "validate_mesh gives an empty bounding box";

  // `genusmap loops`, `map`, `morph`: the closed-surface gate.
  return prepare_closed_surface(mesh).broken;
}

/// The input's bytes in order, zeros past its end. (Each read is its own statement wherever the
/// order matters: the order of evaluation of function arguments differs between compilers, and a
/// saved input must decode the same under GCC's tests as under clang's fuzzer.)
class ByteReader {
public:
  explicit ByteReader(std::span<const std::uint8_t> data) : data_(data) {}
  bool empty() const { return at_ >= data_.size(); }
  std::uint8_t byte() { return at_ < data_.size() ? data_[at_++] : 0; }
  std::int8_t signed_byte() { return static_cast<std::int8_t>(byte()); }
  std::uint16_t word() {
    const std::uint16_t low = byte();
    return std::uint16_t(low | byte() << 8);
  }
  Eigen::Vector3d signed_vector() {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = signed_byte();
    return v;
  }

private:
  std::span<const std::uint8_t> data_;
  std::size_t at_ = 0;
};

struct LoopInput {
  Mesh mesh;
  Orientation orientation;
  bool valid_orientation = true;
  bool write_output = false;
};

/// Flips the edge opposite corner k of face f when that keeps the surface a closed manifold
/// (the faces a b c and b a d become a d c and d b c; c != d and no edge c d yet).
inline void flip_edge(std::vector<Index>& t, Index f, int k) {
  const Index nf = Index(t.size() / 3);
  const Index c = t[3 * f + k], a = t[3 * f + (k + 1) % 3], b = t[3 * f + (k + 2) % 3];
  Index g = kInvalid, d = kInvalid;
  for (Index h = 0; h < nf && g == kInvalid; ++h)
    for (int j = 0; j < 3; ++j)
      if (h != f && t[3 * h + j] == b && t[3 * h + (j + 1) % 3] == a) g = h, d = t[3 * h + (j + 2) % 3];
  if (g == kInvalid || c == d) return;
  for (Index h = 0; h < nf; ++h)
    for (int j = 0; j < 3; ++j) {
      const Index p = t[3 * h + j], q = t[3 * h + (j + 1) % 3];
      if ((p == c && q == d) || (p == d && q == c)) return;
    }
  const Index first[3] = {a, d, c}, second[3] = {d, b, c};
  std::copy(first, first + 3, t.begin() + 3 * f);
  std::copy(second, second + 3, t.begin() + 3 * g);
}

/// Reads the input as a small closed mesh: a procedural sphere, torus or genus-g plate whose
/// vertices are then moved, snapped onto one another or flattened, whose edges are flipped and
/// faces reversed, seen from a screen orientation taken from the input; or, for one shape byte in
/// four, a raw triangle soup of up to 16 vertices.
inline LoopInput decode_loop_input(std::span<const std::uint8_t> data) {
  ByteReader in(data);
  LoopInput out;
  const std::uint8_t shape = in.byte();
  const std::uint8_t a = in.byte(), b = in.byte();
  const std::uint8_t flags = in.byte();
  out.write_output = flags & 1;
  std::vector<double> p;
  std::vector<Index> t;
  if (shape % 4 == 3) {
    const Index nv = 4 + a % 13;
    for (Index v = 0; v < 3 * nv; ++v) p.push_back(in.signed_byte() / 16.0);
    const Index nf = std::min<Index>(64, 4 + b % 61);
    for (Index k = 0; k < 3 * nf; ++k) t.push_back(in.byte() % nv);
  } else {
    Mesh base = shape % 4 == 0   ? make_sphere(a % 3)
                : shape % 4 == 1 ? make_torus(1.0, 0.2 + 0.6 * (b % 8) / 8.0, 3 + a % 12, 3 + b % 12)
                                 : make_genus_surface(1 + a % 3, 250 * (2 + a % 3));
    for (Index v = 0; v < base.num_vertices(); ++v)
      p.insert(p.end(), {base.x()[v], base.y()[v], base.z()[v]});
    t.assign(base.triangles().begin(), base.triangles().end());
  }
  const Index nv = Index(p.size() / 3), nf = Index(t.size() / 3);

  const Eigen::Vector3d up = in.signed_vector();
  const Eigen::Vector3d view = in.signed_vector();
  if (up.isZero() && view.isZero()) {
    out.orientation = Orientation::standard();
  } else {
    try {
      out.orientation = Orientation::from_up_view(up, view);
    } catch (const InvalidInput&) {
      out.valid_orientation = false;  // the tool refuses such options as a usage error
    }
  }

  // Edits, four bytes each, at most 64.
  for (int op = 0; op < 64 && !in.empty(); ++op) {
    const std::uint8_t kind = in.byte();
    const Index v = in.word() % nv;
    const std::uint8_t arg = in.byte();
    switch (kind % 6) {
      case 0:  // move a vertex by up to a quarter of the shape's size along one axis
        p[3 * v + arg % 3] += (static_cast<std::int8_t>(arg) / 4) / 128.0;
        break;
      case 1: {  // put a vertex exactly on another one (zero-length edges, coincident vertices)
        const Index w = (v + 1 + arg) % nv;
        std::copy(p.begin() + 3 * w, p.begin() + 3 * w + 3, p.begin() + 3 * v);
        break;
      }
      case 2:
        flip_edge(t, v % nf, arg % 3);
        break;
      case 3:  // reverse a face (the closed-surface gate re-orients consistently orientable input)
        std::swap(t[3 * (v % nf) + 1], t[3 * (v % nf) + 2]);
        break;
      case 4:  // flatten the whole shape along one axis, or scale it to tiny or huge sizes
        for (Index u = 0; u < nv; ++u)
          p[3 * u + arg % 3] *= arg < 128 ? 0.0 : std::ldexp(1.0, (arg % 64) - 32);
        break;
      default:  // move a vertex to the midpoint of two others (collinear corners)
        for (int k = 0; k < 3; ++k)
          p[3 * v + k] = 0.5 * (p[3 * ((v + arg) % nv) + k] + p[3 * ((v + 2 * arg + 1) % nv) + k]);
        break;
    }
  }
  out.mesh = Mesh(p, t);
  return out;
}

/// The loop search of `genusmap loops` on a small mesh from the bytes, and the invariants of its
/// result: one loop per tunnel, each a closed edge path of simple vertices, pairwise disjoint,
/// cutting along all of them leaves one genus-0 surface; the input's vertices unmoved.
/// `folder` takes the `-o` output when the input asks for it.
inline std::string loops_one(std::span<const std::uint8_t> data, const std::filesystem::path& folder) {
  LoopInput input = decode_loop_input(data);
  if (!input.valid_orientation) return {};
  ClosedSurface surface = prepare_closed_surface(std::move(input.mesh));
  if (!surface.broken.empty()) return surface.broken;
  if (!surface.defect.empty() || surface.mesh.num_faces() > kMaxLoopFaces) return {};
  const Mesh& mesh = surface.mesh;
  const int genus = surface.genus;

  TunnelLoops found;
  try {
    found = find_tunnel_loops(mesh, input.orientation);
  } catch (const InvalidInput&) {
    return {};
  } catch (const TopologyError&) {
    return {};
  }
  const JacobiLoops& result = found.loops;
  const Mesh& refined = result.mesh;
  if (found.critical.minima != 1 || found.critical.maxima != 1 || found.critical.saddles != Index(2 * genus))
    return "the Morse function's critical points are not 1 minimum, 1 maximum and 2g saddles";
  if (int(result.loops.size()) != genus)
    return std::to_string(result.loops.size()) + " loops on a surface of genus " + std::to_string(genus);
  if (result.input_vertices != mesh.num_vertices() || refined.num_vertices() < mesh.num_vertices())
    return "the refined mesh lost input vertices";
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    if (refined.x()[v] != mesh.x()[v] || refined.y()[v] != mesh.y()[v] || refined.z()[v] != mesh.z()[v])
      return "input vertex " + std::to_string(v) + " moved";
  if (result.origin_face.size() != refined.num_faces()) return "origin_face does not have one entry per face";
  for (const Index f : result.origin_face)
    if (f >= mesh.num_faces()) return "origin_face out of range";
  if (!refined.has_corner_table()) return "the refined mesh has no corner table";
  const TopologyReport report = validate_mesh(refined);
  if (!closed_surface_defect(report).empty() || report.genus != genus)
    return "the refined mesh is not a closed surface of the input's genus: " + closed_surface_defect(report);

  std::set<Index> used;
  for (std::size_t l = 0; l < result.loops.size(); ++l) {
    const auto& loop = result.loops[l].vertices;
    if (loop.size() < 3) return "loop " + std::to_string(l) + " has fewer than 3 vertices";
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Index x = loop[i], y = loop[(i + 1) % loop.size()];
      if (x >= refined.num_vertices()) return "loop " + std::to_string(l) + " has a vertex out of range";
      if (!used.insert(x).second) return "loop " + std::to_string(l) + " reuses vertex " + std::to_string(x);
      if (refined.find_half_edge(x, y) == kInvalid && refined.find_half_edge(y, x) == kInvalid)
        return "loop " + std::to_string(l) + " steps across a non-edge";
    }
  }
  if (const std::string defect = independent_loops_defect(refined, result.loops); !defect.empty())
    return "the loops are not independent: " + defect;

  if (input.write_output) {
    // `genusmap loops -o out.obj`: the refined mesh with the loops as `l` lines, read back.
    std::vector<std::vector<Index>> polylines;
    for (const auto& loop : result.loops) polylines.push_back(loop.vertices);
    const std::filesystem::path out = folder / "loops.obj";
    try {
      io::write_mesh(refined, out, polylines);
      const io::ImportedMesh back = io::read_mesh(out);
      // Coincident vertices weld on reading, so only the face count must survive.
      if (back.mesh.num_faces() != refined.num_faces()) return "the written loops OBJ does not read back";
    } catch (const IoError& e) {
      return std::string("writing or reading the loops OBJ failed: ") + e.what();
    }
  }
  return {};
}

}  // namespace genusmap::fuzz
