#pragma once
/// The landmark file of `genusmap map/morph --landmarks FILE.json` and of a batch job's
/// `landmarks` key:
///
///     {"vertices": [{"src": 17, "dst": [0.1, 0.5, 0.2]}, ...],
///      "tunnels": [{"src": 0, "dst": [0.0, 1.2, 0.3]}, ...],
///      "holes": [{"src": 1, "dst": 0}, ...], "parts": [{"src": 0, "dst": 2}, ...],
///      "silhouette": true}
///
/// A vertex is an index into the input file's vertex list (counted from 0) or a 3-D point, snapped
/// to the nearest vertex of that mesh; `"on_silhouette": true` makes a pair a silhouette landmark
/// (the constrained silhouette passes through both vertices). A tunnel is a loop index (as `genusmap loops
/// --json` numbers them) or a 3-D point, which takes the nearest loop (within 10% of the mesh's bounding-box
/// diagonal); `src_corners` / `dst_corners` ([[x, y, z], [x, y, z], ...], optional) choose the
/// tunnel's landmark vertices (two or more, as many on both meshes, in the same order round the
/// tunnel), snapped to the nearest loop vertex. A hole is named the same way: a boundary loop index
/// (as `genusmap info --json` lists them under `holes`) or a point, which takes the nearest rim, with
/// optional corners snapped to rim vertices; `"holes": []` turns the automatic pairing of holes off.
/// A part (a file of several parts, mesh_parts.h) is named by its index as `genusmap info --json`
/// lists them under `parts`; "parts" pairs exactly those, every other part shrinks or grows.
/// `silhouette` must be absent or true (partitions without the
/// constrained silhouette are not implemented); the file is refused otherwise, as it is for unknown keys.
#include <array>
#include <filesystem>
#include <optional>
#include <utility>
#include <variant>
#include <vector>

#include "landmarks.h"
#include "mesh.h"

namespace genusmap::io {

/// A vertex named by index or by a point.
using LandmarkVertex = std::variant<Index, std::array<double, 3>>;

struct LandmarkFile {
  std::filesystem::path path;
  std::vector<std::array<LandmarkVertex, 2>> vertices;  ///< {src, dst} per pair, in file order
  std::vector<char> on_silhouette;                      ///< per pair: the silhouette passes through it
  std::vector<LandmarkTunnel> tunnels;                  ///< in file order
  /// "holes", in file order; absent: holes are paired by position (CrossParameterizationOptions::holes)
  std::optional<std::vector<LandmarkHole>> holes;
  /// "parts" {src, dst} part indices, in file order; absent: parts are paired by size and position
  std::optional<std::vector<std::pair<Index, Index>>> parts;
};

/// \throw IoError naming the file and the defect (unreadable, not JSON, wrong schema).
LandmarkFile read_landmark_file(const std::filesystem::path& path);

/// The pairs as vertex ids of the two meshes: points snapped to the nearest vertex (ties to the
/// lower index). \throw IoError naming the file and landmark for an index out of range.
std::vector<LandmarkPair> resolve_landmarks(const LandmarkFile& file, const Mesh& source, const Mesh& target);

}  // namespace genusmap::io
