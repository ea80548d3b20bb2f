#include "landmark_file.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "errors.h"
#include "files.h"
#include "mesh_io.h"

namespace genusmap::io {

namespace {

std::string entry_name(std::size_t k, const char* key) {
  return "vertices[" + std::to_string(k) + "]." + key;
}

LandmarkVertex parse_vertex(const std::filesystem::path& path, const nlohmann::json& value, std::size_t k,
                            const char* key) {
  if (value.is_number_integer()) {
    if (value.get<long long>() < 0 || value.get<long long>() > std::numeric_limits<Index>::max())
      throw IoError(
          file_message(path, entry_name(k, key) + ": vertex index " + value.dump() + " is out of range"));
    return Index(value.get<long long>());
  }
  if (value.is_array() && value.size() == 3 && value[0].is_number() && value[1].is_number() &&
      value[2].is_number()) {
    const std::array<double, 3> p{value[0].get<double>(), value[1].get<double>(), value[2].get<double>()};
    for (double x : p)
      if (!std::isfinite(x))
        throw IoError(file_message(path, entry_name(k, key) + ": the point is not finite"));
    return p;
  }
  throw IoError(file_message(
      path, entry_name(k, key) + ": expected a vertex index or a point [x, y, z], got " + value.dump()));
}

Index nearest_vertex(const Mesh& mesh, const std::array<double, 3>& p) {
  const Eigen::Vector3d q(p[0], p[1], p[2]);
  Index best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (Index v = 0; v < mesh.num_vertices(); ++v) {
    const double d = (mesh.position(v) - q).squaredNorm();
    if (d < best_distance) {
      best_distance = d;
      best = v;
    }
  }
  return best;
}

/// The entries of "tunnels" or "holes": {"src": ..., "dst": ...} with a loop (hole) index or a point,
/// and optional src_corners / dst_corners.
std::vector<std::pair<TunnelRef, TunnelRef>> parse_loop_refs(const std::filesystem::path& path,
                                                             const nlohmann::json& list, const char* key,
                                                             const char* what) {
  if (!list.is_array()) throw IoError(file_message(path, std::string("'") + key + "' must be an array"));
  std::vector<std::pair<TunnelRef, TunnelRef>> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const nlohmann::json& entry = list[k];
    const std::string name = std::string(key) + "[" + std::to_string(k) + "]";
    if (!entry.is_object() || !entry.contains("src") || !entry.contains("dst"))
      throw IoError(file_message(path, name + ": expected {\"src\": ..., \"dst\": ...}"));
    std::pair<TunnelRef, TunnelRef> refs;
    for (const auto& item : entry.items()) {
      if (item.key() == "src" || item.key() == "dst") continue;
      if (item.key() != "src_corners" && item.key() != "dst_corners")
        throw IoError(file_message(
            path, name + ": unknown key '" + item.key() + "' (src, dst, src_corners, dst_corners)"));
      const nlohmann::json& value = item.value();
      std::vector<Eigen::Vector3d> corners;
      bool ok = value.is_array() && value.size() >= 2;
      for (std::size_t i = 0; ok && i < value.size(); ++i) {
        ok = value[i].is_array() && value[i].size() == 3 && value[i][0].is_number() &&
             value[i][1].is_number() && value[i][2].is_number();
        if (ok)
          corners.emplace_back(value[i][0].get<double>(), value[i][1].get<double>(),
                               value[i][2].get<double>());
        ok = ok && corners.back().allFinite();
      }
      if (!ok)
        throw IoError(file_message(
            path,
            name + "." + item.key() + ": expected two or more finite points [[x, y, z], [x, y, z], ...]"));
      (item.key() == "src_corners" ? refs.first : refs.second).corners = corners;
    }
    for (const char* side : {"src", "dst"}) {
      const nlohmann::json& value = entry[side];
      TunnelRef& ref = side[0] == 's' ? refs.first : refs.second;
      if (value.is_number_integer()) {
        if (value.get<long long>() < 0 || value.get<long long>() > std::numeric_limits<Index>::max())
          throw IoError(file_message(
              path, name + "." + side + ": " + what + " index " + value.dump() + " is out of range"));
        ref.loop = Index(value.get<long long>());
      } else if (value.is_array() && value.size() == 3 && value[0].is_number() && value[1].is_number() &&
                 value[2].is_number()) {
        const Eigen::Vector3d p(value[0].get<double>(), value[1].get<double>(), value[2].get<double>());
        if (!p.allFinite())
          throw IoError(file_message(path, name + "." + side + ": the point is not finite"));
        ref.point = p;
      } else {
        throw IoError(file_message(path, name + "." + side + ": expected a " + what +
                                             " index or a point [x, y, z], got " + value.dump()));
      }
    }
    out.push_back(refs);
  }
  return out;
}

}  // namespace

LandmarkFile read_landmark_file(const std::filesystem::path& path) {
  if (!std::ifstream(path, std::ios::binary) || std::filesystem::is_directory(path))
    throw IoError(file_message(path, "cannot read the landmark file"));
  const std::string text = file_bytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // A syntax error, and also a number too large for a double (out_of_range, not parse_error).
    throw IoError(file_message(path, std::string("not valid JSON: ") + e.what()));
  }
  if (!j.is_object()) throw IoError(file_message(path, "a landmark file is a JSON object"));
  for (const auto& item : j.items())
    if (item.key() != "vertices" && item.key() != "tunnels" && item.key() != "holes" &&
        item.key() != "parts" && item.key() != "silhouette")
      throw IoError(file_message(
          path, "unknown key '" + item.key() + "' (vertices, tunnels, holes, parts, silhouette)"));
  if (j.contains("silhouette") && j["silhouette"] != true)
    throw IoError(file_message(path,
                               "only partitions with the constrained silhouette are supported: 'silhouette' "
                               "must be true or absent"));
  LandmarkFile out;
  out.path = path;
  if (j.contains("tunnels"))
    for (const auto& [source, target] : parse_loop_refs(path, j["tunnels"], "tunnels", "loop"))
      out.tunnels.push_back({source, target});
  if (j.contains("holes")) {
    out.holes.emplace();
    for (const auto& [source, target] : parse_loop_refs(path, j["holes"], "holes", "hole"))
      out.holes->push_back({source, target});
  }
  if (j.contains("parts")) {
    const nlohmann::json& list = j["parts"];
    if (!list.is_array()) throw IoError(file_message(path, "'parts' must be an array"));
    out.parts.emplace();
    for (std::size_t k = 0; k < list.size(); ++k) {
      const nlohmann::json& entry = list[k];
      const std::string name = "parts[" + std::to_string(k) + "]";
      if (!entry.is_object() || entry.size() != 2 || !entry.contains("src") || !entry.contains("dst"))
        throw IoError(file_message(path, name + ": expected {\"src\": part index, \"dst\": part index}"));
      std::array<Index, 2> ids{};
      for (int side = 0; side < 2; ++side) {
        const nlohmann::json& value = entry[side == 0 ? "src" : "dst"];
        if (!value.is_number_integer() || value.get<long long>() < 0 ||
            value.get<long long>() > std::numeric_limits<Index>::max())
          throw IoError(file_message(path, name + "." + (side == 0 ? "src" : "dst") +
                                               ": expected a part index, got " + value.dump()));
        ids[side] = Index(value.get<long long>());
      }
      out.parts->emplace_back(ids[0], ids[1]);
    }
  }
  if (!j.contains("vertices")) return out;
  if (!j["vertices"].is_array()) throw IoError(file_message(path, "'vertices' must be an array"));
  for (std::size_t k = 0; k < j["vertices"].size(); ++k) {
    const nlohmann::json& entry = j["vertices"][k];
    if (!entry.is_object() || !entry.contains("src") || !entry.contains("dst"))
      throw IoError(
          file_message(path, "vertices[" + std::to_string(k) + "]: expected {\"src\": ..., \"dst\": ...}"));
    for (const auto& item : entry.items())
      if (item.key() != "src" && item.key() != "dst" && item.key() != "on_silhouette")
        throw IoError(file_message(path, "vertices[" + std::to_string(k) + "]: unknown key '" + item.key() +
                                             "' (src, dst, on_silhouette)"));
    if (entry.contains("on_silhouette") && !entry["on_silhouette"].is_boolean())
      throw IoError(
          file_message(path, "vertices[" + std::to_string(k) + "].on_silhouette: expected true or false"));
    out.vertices.push_back(
        {parse_vertex(path, entry["src"], k, "src"), parse_vertex(path, entry["dst"], k, "dst")});
    out.on_silhouette.push_back(entry.value("on_silhouette", false));
  }
  return out;
}

std::vector<LandmarkPair> resolve_landmarks(const LandmarkFile& file, const Mesh& source,
                                            const Mesh& target) {
  std::vector<LandmarkPair> out;
  for (std::size_t k = 0; k < file.vertices.size(); ++k) {
    Index ids[2];
    for (int side = 0; side < 2; ++side) {
      const Mesh& mesh = side == 0 ? source : target;
      const LandmarkVertex& v = file.vertices[k][side];
      if (const Index* index = std::get_if<Index>(&v)) {
        if (*index >= mesh.num_vertices())
          throw IoError(file_message(file.path, entry_name(k, side == 0 ? "src" : "dst") + ": vertex " +
                                                    std::to_string(*index) + " is out of range (the " +
                                                    (side == 0 ? "source" : "target") + " has " +
                                                    std::to_string(mesh.num_vertices()) + " vertices)"));
        ids[side] = *index;
      } else {
        ids[side] = nearest_vertex(mesh, std::get<std::array<double, 3>>(v));
      }
    }
    out.push_back({ids[0], ids[1]});
  }
  return out;
}

}  // namespace genusmap::io
