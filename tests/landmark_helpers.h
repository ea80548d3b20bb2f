#pragma once
// Shared by the landmark tests: shared meshes, vertex neighbourhoods, landmark placement from a
// landmark-free map.
#include <algorithm>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "cross_parameterization.h"
#include "mesh_io.h"
#include "test_helpers.h"

namespace genusmap::test {

inline Mesh load(const std::string& name) {
  Mesh mesh = io::read_mesh(shared_meshes() / name).mesh;
  mesh.build_corner_table();
  return mesh;
}

/// Sides beyond the first `fixed_sides` (the silhouette's) that merge_landmark_patches could still
/// remove, counted without its code: not a landmark tunnel's, not bordering a tunnel disk, both end
/// corners on three sides or more, and patches on its two sides that share no other side and no
/// other corner.
inline std::size_t removable_sides(const BasePartition& p, std::size_t fixed_sides) {
  std::vector<std::size_t> degree(p.corner_vertex.size(), 0);
  for (const BaseSide& side : p.sides) ++degree[side.from], ++degree[side.to];
  std::vector<std::vector<Index>> around(p.sides.size());  // from the patches' own side lists
  for (Index q = 0; q < p.patches.size(); ++q)
    for (Index s : p.patches[q].sides) around[s].push_back(q);
  std::size_t removable = 0;
  for (Index s = Index(fixed_sides); s < p.sides.size(); ++s) {
    if (around[s].size() != 2) continue;  // base_partition_defect reports it
    const BasePatch &a = p.patches[around[s][0]], &b = p.patches[around[s][1]];
    std::size_t shared_sides = 0, shared_corners = 0;
    for (Index t : a.sides) shared_sides += std::find(b.sides.begin(), b.sides.end(), t) != b.sides.end();
    for (Index c : a.corners)
      shared_corners += std::find(b.corners.begin(), b.corners.end(), c) != b.corners.end();
    removable += p.twin_of_side(s) == kInvalid && !p.is_tunnel_patch(around[s][0]) &&
                 !p.is_tunnel_patch(around[s][1]) && degree[p.sides[s].from] >= 3 &&
                 degree[p.sides[s].to] >= 3 && shared_sides == 1 && shared_corners == 2;
  }
  return removable;
}

/// The layout after merge_landmark_patches: every corner on two sides or more, patches = sides -
/// corners + 2 (disks on the genus-reduced sphere), and no side left that could still go.
inline void require_merged_layout(const ParameterizedMesh& m, std::size_t fixed_sides) {
  const BasePartition& p = m.partition;
  std::vector<std::size_t> degree(p.corner_vertex.size(), 0);
  for (const BaseSide& side : p.sides) ++degree[side.from], ++degree[side.to];
  CHECK(*std::min_element(degree.begin(), degree.end()) >= 2);
  CHECK(p.patches.size() + p.corner_vertex.size() == p.sides.size() + 2);
  CHECK(removable_sides(p, fixed_sides) == 0);
}

/// The faces around vertex v.
inline std::vector<Index> faces_at(const Mesh& mesh, Index v) {
  std::vector<Index> out;
  const Index start = mesh.vertex_corner(v);
  Index c = start;
  do {
    out.push_back(Mesh::face(c));
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
  return out;
}

/// The input vertex of `m` furthest along each direction (in the bounding box scaled to
/// [-1, 1]^3) among those strictly inside base patch `patch` of the landmark-free partition (0:
/// front, 1: back) and off every cut loop: landmarks at corresponding places of two shapes, in the
/// same region of both.
inline std::vector<Index> extreme_vertices(const ParameterizedMesh& m,
                                           const std::vector<Eigen::Vector3d>& directions, Index patch) {
  const Mesh& mesh = m.mesh();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (Index v = 0; v < m.input_vertices; ++v) {
    lo = lo.cwiseMin(mesh.position(v));
    hi = hi.cwiseMax(mesh.position(v));
  }
  const Eigen::Vector3d centre = (lo + hi) / 2, half = (hi - lo) / 2;
  std::vector<Index> out;
  for (const Eigen::Vector3d& d : directions) {
    Index best = kInvalid;
    double best_value = -std::numeric_limits<double>::infinity();
    for (Index v = 0; v < m.input_vertices; ++v) {
      if (m.partition.vertex_corner[v] != kInvalid || m.partition.vertex_side[v] != kInvalid) continue;
      const auto faces = faces_at(mesh, v);
      if (std::any_of(faces.begin(), faces.end(), [&](Index f) {
            return m.partition.face_patch[f] != patch || m.reduction.scaffold_face[f];
          }))
        continue;
      const double value = d.dot((mesh.position(v) - centre).cwiseQuotient(half));
      if (value > best_value && std::find(out.begin(), out.end(), v) == out.end())
        best_value = value, best = v;
    }
    REQUIRE(best != kInvalid);
    out.push_back(best);
  }
  return out;
}

/// Input vertices of `m` off every loop and scaffold, not a silhouette corner, furthest along each
/// screen direction (default view: screen x, y = x, y): where the silhouette passes on both shapes.
inline std::vector<Index> screen_extremes(const ParameterizedMesh& m,
                                          const std::vector<Eigen::Vector2d>& directions) {
  std::vector<Index> out;
  for (const Eigen::Vector2d& d : directions) {
    Index best = kInvalid;
    for (Index v = 0; v < m.input_vertices; ++v) {
      if (m.partition.vertex_corner[v] != kInvalid) continue;
      const auto faces = faces_at(m.mesh(), v);
      if (std::any_of(faces.begin(), faces.end(), [&](Index f) { return m.reduction.scaffold_face[f] != 0; }))
        continue;
      const double value = d.dot(m.mesh().position(v).head<2>());
      if (best == kInvalid || value > d.dot(m.mesh().position(best).head<2>())) best = v;
    }
    REQUIRE(best != kInvalid);
    out.push_back(best);
  }
  return out;
}

/// The landmark-free map of a pair of shared meshes, made once per pair: it tells the regions and
/// the loops. It sees both meshes under the standard orientation, so the CLI runs that use the
/// landmarks found on it pass --align none (kAlignNone): an automatic alignment would view DST
/// another way and put the landmarks in other regions.
inline const std::string kAlignNone = " --align none";

inline const CrossParameterization& plain_map(const std::string& from, const std::string& to) {
  static std::map<std::pair<std::string, std::string>, CrossParameterization> plain_maps;
  auto it = plain_maps.find({from, to});
  if (it == plain_maps.end())
    it = plain_maps.emplace(std::pair{from, to}, cross_parameterize(load(from), load(to))).first;
  return it->second;
}

/// `genusmap morph SOURCE TARGET --frames N --landmarks FILE` on 1 and 2 threads: the same bytes,
/// validator-clean. Returns them; with `json`, each run's report goes to the callback.
template <class Report>
std::string require_same_landmark_morph(const std::filesystem::path& folder, const std::string& source,
                                        const std::string& target, int frames,
                                        const std::filesystem::path& landmarks, Report&& report) {
  std::string first;
  for (const int threads : {1, 2}) {
    const auto out = folder / ("morph-" + std::to_string(threads) + ".glb");
    const ToolRun morph =
        run_tool("--threads " + std::to_string(threads) + " morph " + source + " " + target + kAlignNone +
                 " --frames " + std::to_string(frames) + " --landmarks " + landmarks.string() + " -o " +
                 out.string() + " --json -");
    INFO(morph.err);
    REQUIRE(wrote_outputs(morph));
    report(morph.out);
    const std::string bytes = read_text(out);
    if (threads == 1) first = bytes;
    CHECK(bytes == first);
  }
  CHECK(validate_gltf({folder / "morph-1.glb"}).exit_code == 0);
  return first;
}

/// A batch job with `landmarks` (relative to the manifest) gives `expected`, the command's bytes.
inline void require_batch_bytes(const std::filesystem::path& folder, const std::string& source,
                                const std::string& target, int frames, const std::string& landmarks_name,
                                const std::string& expected) {
  write_text(folder / "manifest.json", R"({"jobs": [{"src": ")" + source + R"(", "dst": ")" + target +
                                           R"(", "out": "batch.glb", "frames": )" + std::to_string(frames) +
                                           R"(, "align": "none", "landmarks": ")" + landmarks_name +
                                           R"("}]})");
  const ToolRun batch = run_tool("batch " + (folder / "manifest.json").string());
  INFO(batch.err << batch.out);
  REQUIRE(batch_wrote_outputs(batch));
  CHECK(read_text(folder / "batch.glb") == expected);
}

/// `map` and `morph` of SOURCE TARGET with landmark file `text` refuse it: exit 3, one line naming
/// the file and holding `keyword`, no output.
inline void require_landmarks_refused(const std::filesystem::path& folder, const std::string& name,
                                      const std::string& text, const std::string& source,
                                      const std::string& target, const std::string& keyword) {
  INFO(name);
  const auto path = folder / name;
  write_text(path, text);
  for (const std::string command : {"map", "morph"}) {
    const auto out = folder / "out.glb";
    const ToolRun run = run_tool(command + " " + source + " " + target + kAlignNone + " --landmarks " +
                                 path.string() + " -o " + out.string());
    INFO(command << ": " << run.err);
    CHECK(run.exit_code == 3);
    CHECK(std::count(run.err.begin(), run.err.end(), '\n') == 1);
    CHECK_THAT(run.err, Catch::StartsWith("genusmap: error: " + path.string() + ": "));
    CHECK_THAT(run.err, Catch::Contains(keyword));
    CHECK(!std::filesystem::exists(out));
  }
}

}  // namespace genusmap::test
