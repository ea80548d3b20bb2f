#pragma once
// What the fuzz targets do with one input, as plain functions: the libFuzzer entry points in
// fuzz_import.cpp, fuzz_loops.cpp, fuzz_landmark_file.cpp and fuzz_morph_gltf.cpp call them, and
// tests/fuzz_regression_test.cpp feeds the saved inputs of fuzz/regressions/ through the very same code. Each
// returns an empty string, or the invariant the input broke (the fuzz targets abort on it). Refusals at
// genusmap's boundary (IoError, InvalidInput, TopologyError) are the expected outcome for most inputs, not
// failures.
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

#include <optional>

#include "errors.h"
#include "gltf_morph_animation_reader.h"
#include "gltf_morph_animation_writer.h"
#include "jacobi_loops.h"
#include "landmark_file.h"
#include "mesh.h"
#include "mesh_io.h"
#include "mesh_validation.h"
#include "morph_refine.h"
#include "orientation.h"
#include "procedural.h"
#include "subdivision.h"
#include "weld.h"

namespace genusmap::fuzz {

/// The reader extensions the import target chooses from with the input's first byte.
inline constexpr std::array<const char*, 8> kImportExtensions = {"obj", "off",  "ply", "stl",
                                                                 "glb", "gltf", "fbx", "dae"};

/// The largest mesh the loop target hands to the loop search: small meshes keep it fast.
inline constexpr Index kMaxLoopFaces = 2000;

/// The largest morph (faces over all parts) the morph glTF target refines before writing it back.
inline constexpr std::size_t kMaxRefineFaces = 2000;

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

// ---- Landmark files ----------------------------------------------------------------------------

/// The meshes a landmark file's pairs are resolved on: a tetrahedron (the source) and a sphere of
/// 42 vertices (the target), so that some indices fit one mesh and not the other.
inline const Mesh& landmark_mesh(int side) {
  static const Mesh source(std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1},
                           std::vector<Index>{0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3});
  static const Mesh target = make_sphere(1);
  return side == 0 ? source : target;
}

/// `map --landmarks FILE` up to the engine: the bytes are the file, read as a landmark file and its
/// pairs resolved on landmark_mesh(0) and (1). Checks the reader's contract (errors of one line
/// naming the file; one silhouette flag per pair; finite points; two or more finite corners; a
/// tunnel named by a loop index or by a point, not both) and the resolved vertices: in range, the
/// given index, or a vertex nearest to the given point.
inline std::string landmark_file_one(std::span<const std::uint8_t> data,
                                     const std::filesystem::path& folder) {
  const std::filesystem::path file = folder / "landmarks.json";
  write_bytes(file, data);
  io::LandmarkFile landmarks;
  try {
    landmarks = io::read_landmark_file(file);
  } catch (const IoError& e) {
    return message_defect(file, e.what());
  }
  if (landmarks.on_silhouette.size() != landmarks.vertices.size())
    return "read_landmark_file gave not one silhouette flag per pair";
  for (const LandmarkTunnel& tunnel : landmarks.tunnels)
    for (const TunnelRef* ref : {&tunnel.source, &tunnel.target}) {
      if (ref->point && ref->loop != kInvalid) return "a tunnel is named by a loop and by a point";
      if (ref->point && !ref->point->allFinite())
        return "read_landmark_file gave a tunnel point that is not finite";
      if (ref->corners && ref->corners->size() < 2)
        return "read_landmark_file gave fewer than 2 tunnel corners";
      if (ref->corners)
        for (const Eigen::Vector3d& corner : *ref->corners)
          if (!corner.allFinite()) return "read_landmark_file gave a tunnel corner that is not finite";
    }

  std::vector<LandmarkPair> pairs;
  try {
    pairs = io::resolve_landmarks(landmarks, landmark_mesh(0), landmark_mesh(1));
  } catch (const IoError& e) {
    return message_defect(file, e.what());
  }
  if (pairs.size() != landmarks.vertices.size()) return "resolve_landmarks gave not one pair per entry";
  for (std::size_t k = 0; k < pairs.size(); ++k)
    for (int side = 0; side < 2; ++side) {
      const Mesh& mesh = landmark_mesh(side);
      const Index v = side == 0 ? pairs[k].source : pairs[k].target;
      if (v >= mesh.num_vertices()) return "resolve_landmarks gave a vertex out of range";
      const io::LandmarkVertex& named = landmarks.vertices[k][side];
      if (const Index* index = std::get_if<Index>(&named)) {
        if (v != *index) return "resolve_landmarks moved a vertex given by index";
        continue;
      }
      const auto& p = std::get<std::array<double, 3>>(named);
      const Eigen::Vector3d q(p[0], p[1], p[2]);
      for (Index u = 0; u < mesh.num_vertices(); ++u)
        if ((mesh.position(u) - q).squaredNorm() < (mesh.position(v) - q).squaredNorm())
          return "resolve_landmarks snapped a point to a vertex that is not the nearest";
    }
  return {};
}

// ---- Morph glTF --------------------------------------------------------------------------------

/// What read_morph_animation_gltf() promises of an animation it returns, or empty: one weight per
/// keyframe, base and target positions 3 per vertex and as many, no normals, whole triangles with
/// indices in range, keyframe runs inside the keyframes.
inline std::string morph_animation_defect(const io::MorphAnimation& animation) {
  const std::size_t keys = animation.times.size();
  if (keys == 0 || animation.weights.size() != keys) return "not one weight per keyframe";
  std::vector<const io::MorphPart*> parts{&animation.fixed};
  for (const io::MorphPart& part : animation.parts) parts.push_back(&part);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const io::MorphPart& part = *parts[i];
    const std::string name = i == 0 ? "the fixed part" : "part " + std::to_string(i - 1);
    if (part.base.size() % 3 || part.target.size() != part.base.size())
      return name + " has positions not 3 per vertex, or base and target differ in number";
    if (!part.base_normals.empty() || !part.target_normals.empty()) return name + " has normals";
    if (part.triangles.size() % 3) return name + " has a triangle that is not whole";
    for (const Index v : part.triangles)
      if (v >= part.base.size() / 3) return name + " has a vertex index out of range";
    if (i > 0 && (part.first > part.last || part.last >= keys)) return name + " has keyframes out of range";
  }
  return {};
}

/// `genusmap refine IN OUT` on a glTF morph: the bytes are the file (a GLB by its magic, else glTF
/// JSON), read back as a morph animation, refined once (Loop, pinned boundaries) when it has at
/// most kMaxRefineFaces faces, and written again in the same format. Checks the reader's contract
/// (errors of one line naming the file, morph_animation_defect()), that refinement refuses only
/// with InvalidInput, that the writer takes whatever the reader accepted, and that what it writes
/// reads back with the same keyframes, triangles and float base positions.
inline std::string morph_gltf_one(std::span<const std::uint8_t> data, const std::filesystem::path& folder) {
  const bool binary = data.size() >= 4 && std::memcmp(data.data(), "glTF", 4) == 0;
  const std::string ext = binary ? ".glb" : ".gltf";
  const std::filesystem::path file = folder / ("input" + ext);
  write_bytes(file, data);
  std::optional<io::MorphAnimation> animation;
  try {
    animation = io::read_morph_animation_gltf(file);
  } catch (const IoError& e) {
    return message_defect(file, e.what());
  }
  if (!animation) return {};  // a static glTF: `refine` reads it as a mesh (fuzz_import's part)
  if (const std::string defect = morph_animation_defect(*animation); !defect.empty())
    return "read_morph_animation_gltf: " + defect;

  std::size_t faces = animation->fixed.triangles.size() / 3;
  for (const io::MorphPart& part : animation->parts) faces += part.triangles.size() / 3;
  if (faces <= kMaxRefineFaces) {
    try {
      *animation = io::refine_morph_animation(*animation, {1, SubdivisionScheme::loop, true});
    } catch (const InvalidInput&) {
      return {};  // the tool names the file and the defect
    }
  }

  // The reader refuses what the writer would (a defect of the input, not of the file written).
  const std::filesystem::path out = folder / ("output" + ext);
  try {
    io::write_morph_animation_gltf(*animation, out);
  } catch (const IoError& e) {
    return std::string("the writer refuses a morph the reader accepted: ") + e.what();
  }
  std::optional<io::MorphAnimation> back;
  try {
    back = io::read_morph_animation_gltf(out);
  } catch (const IoError& e) {
    return std::string("the written morph does not read back: ") + e.what();
  }
  if (!back) return "the written morph reads back as a static glTF";
  if (back->times.size() != animation->times.size()) return "the written morph has other keyframes";
  for (std::size_t k = 0; k < back->times.size(); ++k)
    if (back->times[k] != double(float(animation->times[k])) ||
        back->weights[k] != double(float(animation->weights[k])))
      return "the written morph has other keyframe times or weights";
  // Parts without triangles get no node.
  std::vector<const io::MorphPart*> written, read{&back->fixed};
  if (!animation->fixed.triangles.empty()) written.push_back(&animation->fixed);
  for (const io::MorphPart& part : animation->parts)
    if (!part.triangles.empty()) written.push_back(&part);
  if (back->fixed.triangles.empty()) read.clear();
  for (const io::MorphPart& part : back->parts) read.push_back(&part);
  if (read.size() != written.size()) return "the written morph reads back with another number of parts";
  for (std::size_t i = 0; i < read.size(); ++i) {
    if (read[i]->triangles != written[i]->triangles) return "a written part reads back with other triangles";
    if (read[i] != &back->fixed && (read[i]->first != written[i]->first || read[i]->last != written[i]->last))
      return "a written part reads back with other keyframes";
    if (read[i]->base.size() != written[i]->base.size())
      return "a written part reads back with other vertices";
    for (std::size_t c = 0; c < read[i]->base.size(); ++c)
      if (read[i]->base[c] != double(float(written[i]->base[c])))
        return "a written part reads back with other base positions";
  }
  return {};
}

}  // namespace genusmap::fuzz
