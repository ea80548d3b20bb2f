// Reader plugin for every format genusmap imports, through Assimp: the header's declared sizes
// checked first (declared_sizes.h), the import run in the helper process (import_helper.h), then an
// OBJ's vertices put back in file order and the vertices welded by exact position.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

#include "assimp_scene.h"
#include "declared_sizes.h"
#include "errors.h"
#include "files.h"
#include "gltf_loader.h"
#include "import_helper.h"
#include "mesh_io.h"
#include "weld.h"

namespace genusmap::io {

namespace {

/// Assimp's OBJ loader numbers vertices in order of first use by a face. Puts them back in the
/// order of the file's `v` lines, so vertex indices mean what they mean in the file.
/// Returns how many of the file's `v` lines repeat an earlier position, or kInvalid when the
/// order could not be restored.
Index restore_obj_vertex_order(const std::filesystem::path& path, std::vector<double>& positions,
                               std::vector<Index>& triangles) {
  const auto file = obj_file_vertices(path);
  using Key = std::tuple<float, float, float, Index>;
  std::vector<Key> sorted;
  for (Index i = 0; i < file.size(); ++i) sorted.emplace_back(file[i][0], file[i][1], file[i][2], i);
  std::sort(sorted.begin(), sorted.end());
  Index repeated = 0;
  for (std::size_t i = 1; i < sorted.size(); ++i)
    repeated += std::get<0>(sorted[i]) == std::get<0>(sorted[i - 1]) &&
                std::get<1>(sorted[i]) == std::get<1>(sorted[i - 1]) &&
                std::get<2>(sorted[i]) == std::get<2>(sorted[i - 1]);
  const Index n = static_cast<Index>(positions.size() / 3);
  std::vector<Index> file_index(n);
  for (Index v = 0; v < n; ++v) {
    const Key probe{float(positions[3 * v]), float(positions[3 * v + 1]), float(positions[3 * v + 2]), 0};
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), probe);
    if (it == sorted.end() || std::get<0>(*it) != std::get<0>(probe) ||
        std::get<1>(*it) != std::get<1>(probe) || std::get<2>(*it) != std::get<2>(probe))
      return kInvalid;  // not a plain OBJ vertex list: keep Assimp's order
    file_index[v] = std::get<3>(*it);
  }
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](Index a, Index b) { return file_index[a] < file_index[b]; });
  std::vector<double> reordered(positions.size());
  std::vector<Index> new_index(n);
  for (Index k = 0; k < n; ++k) {
    new_index[order[k]] = k;
    for (int c = 0; c < 3; ++c) reordered[3 * k + c] = positions[3 * order[k] + c];
  }
  positions = std::move(reordered);
  for (Index& v : triangles) v = new_index[v];
  return repeated;
}

bool all_finite(const std::vector<float>& values) {
  return std::all_of(values.begin(), values.end(), [](float x) { return std::isfinite(x); });
}

/// The scene's attributes per corner of its triangles, in their order (which the weld and the OBJ
/// vertex order keep). A UV or colour set with a NaN or infinite value is left out: the mesh reads
/// as it would without it. Empty when the file has no attributes.
SurfaceAttributes corner_attributes(const SceneArrays& scene) {
  SurfaceAttributes out;
  const bool uv[2] = {!scene.uv[0].empty() && all_finite(scene.uv[0]),
                      !scene.uv[1].empty() && all_finite(scene.uv[1])};
  const bool color = !scene.color.empty() && all_finite(scene.color);
  out.has_material = scene.has_material;
  out.material = scene.material;
  out.materials_dropped = scene.materials_dropped;
  if (!uv[0] && !uv[1] && !color && !scene.has_material) return SurfaceAttributes{};
  const std::size_t corners = scene.triangles.size();
  out.corner_positions.resize(3 * corners);
  for (std::size_t c = 0; c < corners; ++c)
    for (int k = 0; k < 3; ++k)
      out.corner_positions[3 * c + k] = scene.positions[3 * std::size_t(scene.triangles[c]) + k];
  for (int set = 0; set < 2; ++set) {
    if (!uv[set]) continue;
    std::vector<double>& to = out.uv[set];
    to.resize(2 * corners);
    for (std::size_t c = 0; c < corners; ++c) {
      const std::size_t v = scene.triangles[c];
      to[2 * c] = double(scene.uv[set][2 * v]);
      // Assimp gives OpenGL's v (0 at the bottom of the image, its glTF loader flips to it);
      // glTF's v is 0 at the top.
      to[2 * c + 1] = 1.0 - double(scene.uv[set][2 * v + 1]);
    }
  }
  if (color) {
    out.color.resize(4 * corners);
    for (std::size_t c = 0; c < corners; ++c)
      for (int k = 0; k < 4; ++k)
        out.color[4 * c + k] =
            std::clamp(double(scene.color[4 * std::size_t(scene.triangles[c]) + k]), 0.0, 1.0);
  }
  return out;
}

ImportedMesh read_with_assimp(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (const std::string defect = declared_size_defect(path, ext); !defect.empty())
    throw IoError(file_message(path, defect));
  if (ext == ".gltf" || ext == ".glb")
    for (const std::string& extension : gltf_extensions_used(path))
      // Assimp 5.2 reads neither: it would copy 16-bit integers as floats, or read the empty
      // fallback buffer, and return a wrong mesh rather than fail.
      if (extension == "KHR_mesh_quantization" || extension == "EXT_meshopt_compression")
        throw IoError(file_message(path, "uses " + extension +
                                             ", which the importer cannot read (write it without --quantize "
                                             "and --compress to read it back)"));
  SceneArrays scene = import_isolated(path);
  std::vector<double>& positions = scene.positions;
  std::vector<Index>& triangles = scene.triangles;
  if (triangles.empty())
    throw IoError(file_message(
        path, scene.skipped_primitives ? "has only points or lines, no triangles" : "has no faces"));

  ImportedMesh out;
  out.attributes = corner_attributes(scene);
  const Index repeated_obj_positions =
      ext == ".obj" && scene.per_corner ? restore_obj_vertex_order(path, positions, triangles) : kInvalid;

  // A file with its own vertex list may keep coincident vertices apart on purpose (a pinch); one
  // that came per corner cannot say so, and every coincident vertex is one.
  const Index merged = weld_exact_duplicates(positions, triangles, /*keep_pinches=*/!scene.per_corner);
  // Per-corner loads merge every corner; what a user wants to know is how many of the file's own
  // vertices were duplicates (for OBJ, its repeated `v` positions; for STL every corner counts).
  out.welded_vertices = repeated_obj_positions != kInvalid ? repeated_obj_positions : merged;
  out.mesh = Mesh(positions, triangles);
  return out;
}

const RegisterPlugin kAssimpReader{
    MeshReader{"assimp", {"obj", "ply", "stl", "off", "gltf", "glb", "fbx", "dae"}, read_with_assimp}};

}  // namespace

}  // namespace genusmap::io
