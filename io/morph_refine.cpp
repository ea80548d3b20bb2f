#include "morph_refine.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <string>

#include <tbb/parallel_for.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "errors.h"
#include "parallel_tasks.h"

namespace genusmap::io {

namespace {

bool has_attributes(const MorphPart& part) {
  return !part.uv_source.empty() || !part.uv_target.empty() || !part.color_base.empty() ||
         !part.color_target.empty();
}

/// \throw InvalidInput when an attribute array does not have its width per vertex.
void check_attributes(const MorphPart& part) {
  const std::size_t n = part.base.size() / 3;
  auto check = [&](const std::vector<double>& values, std::size_t width, const char* name) {
    if (!values.empty() && values.size() != width * n)
      throw InvalidInput(std::string("refine: a part's ") + name + " has " + std::to_string(values.size()) +
                         " values for " + std::to_string(n) + " vertices");
  };
  check(part.target, 3, "target");
  check(part.base_normals, 3, "base normals");
  check(part.target_normals, 3, "target normals");
  check(part.uv_source, 2, "source UVs");
  check(part.uv_target, 2, "target UVs");
  check(part.color_base, 4, "colours");
  check(part.color_target, 4, "target colours");
  if (part.color_base.empty() && !part.color_target.empty())
    throw InvalidInput("refine: a part has target colours without base colours");
}

/// One face-varying channel of a part: the attribute arrays it carries side by side (each `width`
/// per vertex), `width` values in all.
struct Attribute {
  std::vector<const std::vector<double>*> arrays;
  std::vector<std::vector<double>*> outputs;  ///< the refined part's arrays, parallel to `arrays`
  std::vector<int> widths;
  int width = 0;
};

/// A part with UVs or colours. Its vertices are split where an input has a seam (one per side, same
/// positions and normals); refining them as they are would cut the surface open there. So: weld
/// them into one vertex per (positions, normals) for the topology and the positions, carry every
/// attribute as a face-varying channel (a seam stays a seam in that channel), then split the refined
/// vertices again, one per distinct attribute value.
MorphPart refine_part_with_attributes(const MorphPart& part, const SubdivisionOptions& options) {
  check_attributes(part);
  MorphPart out;
  out.first = part.first;
  out.last = part.last;
  const std::size_t n = part.base.size() / 3;
  // Weld, numbered in vertex order: a part without split vertices keeps its numbering.
  std::vector<Index> welded(n);
  std::vector<Index> representative;
  {
    std::map<std::array<double, 12>, Index> ids;
    for (std::size_t v = 0; v < n; ++v) {
      std::array<double, 12> key{};
      for (int k = 0; k < 3; ++k) {
        key[k] = part.base[3 * v + k];
        key[3 + k] = part.target[3 * v + k];
        if (!part.base_normals.empty()) key[6 + k] = part.base_normals[3 * v + k];
        if (!part.target_normals.empty()) key[9 + k] = part.target_normals[3 * v + k];
      }
      const auto [it, inserted] = ids.emplace(key, Index(representative.size()));
      if (inserted) representative.push_back(Index(v));
      welded[v] = it->second;
    }
  }
  std::vector<Index> triangles(part.triangles.size());
  for (std::size_t c = 0; c < triangles.size(); ++c) {
    if (part.triangles[c] >= n)
      throw InvalidInput("refine: a part's vertex index " + std::to_string(part.triangles[c]) +
                         " is out of range (" + std::to_string(n) + " vertices)");
    triangles[c] = welded[part.triangles[c]];
  }

  // The channels: each UV set on its own (their seams differ), the colours at both ends together.
  std::vector<Attribute> attributes;
  if (!part.uv_source.empty()) attributes.push_back({{&part.uv_source}, {&out.uv_source}, {2}, 2});
  if (!part.uv_target.empty()) attributes.push_back({{&part.uv_target}, {&out.uv_target}, {2}, 2});
  if (!part.color_base.empty()) {
    Attribute colors{{&part.color_base}, {&out.color_base}, {4}, 4};
    if (!part.color_target.empty()) {
      colors.arrays.push_back(&part.color_target);
      colors.outputs.push_back(&out.color_target);
      colors.widths.push_back(4);
      colors.width = 8;
    }
    attributes.push_back(colors);
  }
  // A channel's values: one per (welded vertex, distinct value), numbered in corner order.
  std::vector<std::vector<Index>> corner_values(attributes.size());
  std::vector<std::vector<double>> values(attributes.size());
  std::vector<FaceVaryingChannel> channels(attributes.size());
  for (std::size_t a = 0; a < attributes.size(); ++a) {
    const Attribute& attribute = attributes[a];
    std::map<std::pair<Index, std::vector<double>>, Index> ids;
    std::vector<double> value(std::size_t(attribute.width));
    corner_values[a].resize(triangles.size());
    for (std::size_t c = 0; c < triangles.size(); ++c) {
      const std::size_t v = part.triangles[c];
      std::size_t at = 0;
      for (std::size_t i = 0; i < attribute.arrays.size(); ++i) {
        const std::size_t w = std::size_t(attribute.widths[i]);
        std::copy_n(attribute.arrays[i]->begin() + std::ptrdiff_t(w * v), w,
                    value.begin() + std::ptrdiff_t(at));
        at += w;
      }
      const auto [it, inserted] = ids.emplace(std::make_pair(triangles[c], value), Index(ids.size()));
      if (inserted) values[a].insert(values[a].end(), value.begin(), value.end());
      corner_values[a][c] = it->second;
    }
    channels[a] = {Index(ids.size()), corner_values[a]};
  }

  const Subdivision s = build_subdivision(triangles, Index(representative.size()), options, channels);
  const std::size_t welded_count = representative.size();
  std::vector<double> shapes(6 * welded_count);
  for (std::size_t w = 0; w < welded_count; ++w)
    for (int k = 0; k < 3; ++k) {
      shapes[6 * w + k] = part.base[3 * std::size_t(representative[w]) + k];
      shapes[6 * w + 3 + k] = part.target[3 * std::size_t(representative[w]) + k];
    }
  const std::vector<double> refined = s.apply(shapes, 6);
  std::vector<std::vector<double>> refined_values(attributes.size());
  for (std::size_t a = 0; a < attributes.size(); ++a)
    refined_values[a] = s.apply_face_varying(int(a), values[a], attributes[a].width);

  // Split again: refined vertex r keeps number r for the value its first corner has (corner order);
  // each further distinct value is a new vertex after all of them, in corner order.
  const std::span<const Index> refined_triangles = s.triangles();
  const std::size_t m = s.output_vertices();
  int total_width = 0;
  for (const Attribute& attribute : attributes) total_width += attribute.width;
  auto corner_value = [&](std::size_t c) {
    std::vector<double> value;
    value.reserve(std::size_t(total_width));
    for (std::size_t a = 0; a < attributes.size(); ++a) {
      const std::size_t w = std::size_t(attributes[a].width);
      const auto first = refined_values[a].begin() + std::ptrdiff_t(w * s.corner_values(int(a))[c]);
      value.insert(value.end(), first, first + std::ptrdiff_t(w));
    }
    return value;
  };
  std::vector<std::vector<double>> vertex_values(m);  // the attribute values of every output vertex
  std::vector<Index> vertex_of;                       // the refined vertex of each output vertex
  std::vector<Index> next_copy;                       // the next output vertex of the same refined one
  vertex_of.resize(m);
  std::iota(vertex_of.begin(), vertex_of.end(), Index(0));
  next_copy.assign(m, kInvalid);
  std::vector<char> seen(m, 0);
  std::vector<Index> out_triangles(refined_triangles.size());
  for (std::size_t c = 0; c < refined_triangles.size(); ++c) {
    const Index r = refined_triangles[c];
    std::vector<double> value = corner_value(c);
    if (!seen[r]) {
      seen[r] = 1;
      vertex_values[r] = std::move(value);
      out_triangles[c] = r;
      continue;
    }
    Index copy = r;
    while (vertex_values[copy] != value && next_copy[copy] != kInvalid) copy = next_copy[copy];
    if (vertex_values[copy] != value) {
      const Index added = Index(vertex_values.size());
      next_copy[copy] = added;
      next_copy.push_back(kInvalid);
      vertex_of.push_back(r);
      vertex_values.push_back(std::move(value));
      copy = added;
    }
    out_triangles[c] = copy;
  }

  out.triangles = std::move(out_triangles);
  const std::size_t count = vertex_of.size();
  out.base.resize(3 * count);
  out.target.resize(3 * count);
  for (std::size_t v = 0; v < count; ++v) {
    const std::size_t r = vertex_of[v];
    for (int k = 0; k < 3; ++k) {
      out.base[3 * v + k] = refined[6 * r + k];
      out.target[3 * v + k] = refined[6 * r + 3 + k];
    }
    std::size_t at = 0;
    for (const Attribute& attribute : attributes)
      for (std::size_t i = 0; i < attribute.outputs.size(); ++i) {
        const std::size_t w = std::size_t(attribute.widths[i]);
        const auto first = vertex_values[v].begin() + std::ptrdiff_t(at);
        attribute.outputs[i]->insert(attribute.outputs[i]->end(), first, first + std::ptrdiff_t(w));
        at += w;
      }
  }
  return out;
}

MorphPart refine_part(const MorphPart& part, const SubdivisionOptions& options) {
  if (has_attributes(part) && !part.triangles.empty()) return refine_part_with_attributes(part, options);
  MorphPart out;
  out.first = part.first;
  out.last = part.last;
  if (part.triangles.empty()) return out;
  const Subdivision s = build_subdivision(part.triangles, Index(part.base.size() / 3), options);
  // Both shapes in one pass, as 6 values per vertex.
  const std::size_t n = part.base.size() / 3;
  std::vector<double> shapes(6 * n);
  for (std::size_t v = 0; v < n; ++v)
    for (int k = 0; k < 3; ++k) {
      shapes[6 * v + k] = part.base[3 * v + k];
      shapes[6 * v + 3 + k] = part.target[3 * v + k];
    }
  const std::vector<double> refined = s.apply(shapes, 6);
  const std::size_t m = refined.size() / 6;
  out.base.resize(3 * m);
  out.target.resize(3 * m);
  for (std::size_t v = 0; v < m; ++v)
    for (int k = 0; k < 3; ++k) {
      out.base[3 * v + k] = refined[6 * v + k];
      out.target[3 * v + k] = refined[6 * v + 3 + k];
    }
  out.triangles.assign(s.triangles().begin(), s.triangles().end());
  return out;
}

/// Area-weighted unit normals at both ends for every part, summed over all the parts' vertices that
/// share both end positions exactly. A vertex without area around it gets (0, 0, 1).
void shared_normals(std::vector<MorphPart*>& parts) {
  struct Corner {
    std::array<double, 6> key;  // base xyz, target xyz
    std::uint32_t part;
    Index vertex;
  };
  std::vector<Corner> vertices;
  for (std::uint32_t p = 0; p < parts.size(); ++p)
    for (Index v = 0; v < parts[p]->base.size() / 3; ++v) {
      const double* b = &parts[p]->base[3 * std::size_t(v)];
      const double* t = &parts[p]->target[3 * std::size_t(v)];
      vertices.push_back({{b[0], b[1], b[2], t[0], t[1], t[2]}, p, v});
    }
  // Sorted by position, ties by (part, vertex): the sums run in the same order on every run.
  std::sort(vertices.begin(), vertices.end(), [](const Corner& a, const Corner& b) {
    return std::tie(a.key, a.part, a.vertex) < std::tie(b.key, b.part, b.vertex);
  });
  std::vector<std::vector<Index>> group(parts.size());
  for (std::uint32_t p = 0; p < parts.size(); ++p) group[p].assign(parts[p]->base.size() / 3, 0);
  Index groups = 0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (i > 0 && vertices[i].key != vertices[i - 1].key) ++groups;
    group[vertices[i].part][vertices[i].vertex] = groups;
  }
  if (!vertices.empty()) ++groups;

  for (int end = 0; end < 2; ++end) {
    std::vector<Eigen::Vector3d> sum(groups, Eigen::Vector3d::Zero());
    for (std::uint32_t p = 0; p < parts.size(); ++p) {
      const std::vector<double>& x = end ? parts[p]->target : parts[p]->base;
      const std::vector<Index>& t = parts[p]->triangles;
      auto at = [&](Index v) {
        return Eigen::Vector3d(x[3 * std::size_t(v)], x[3 * std::size_t(v) + 1], x[3 * std::size_t(v) + 2]);
      };
      for (std::size_t f = 0; f + 2 < t.size(); f += 3) {
        const Eigen::Vector3d n = (at(t[f + 1]) - at(t[f])).cross(at(t[f + 2]) - at(t[f]));  // twice the area
        for (int k = 0; k < 3; ++k) sum[group[p][t[f + k]]] += n;
      }
    }
    for (std::uint32_t p = 0; p < parts.size(); ++p) {
      std::vector<double>& normals = end ? parts[p]->target_normals : parts[p]->base_normals;
      normals.resize(parts[p]->base.size());
      for (Index v = 0; v < group[p].size(); ++v) {
        const Eigen::Vector3d& s = sum[group[p][v]];
        const double length = s.norm();
        const Eigen::Vector3d n =
            length > 0 && std::isfinite(length) ? Eigen::Vector3d(s / length) : Eigen::Vector3d::UnitZ();
        for (int k = 0; k < 3; ++k) normals[3 * std::size_t(v) + k] = n[k];
      }
    }
  }
}

}  // namespace

MorphAnimation refine_morph_animation(const MorphAnimation& animation, const SubdivisionOptions& options) {
  MorphAnimation out;
  out.name = animation.name;
  out.times = animation.times;
  out.weights = animation.weights;
  out.materials = animation.materials;
  out.parts.resize(animation.parts.size());
  SubdivisionOptions pinned = options;
  pinned.pin_boundary = true;
  detail::run_tasks(animation.parts.size() + 1, [&](std::size_t i) {
    if (i == 0)
      out.fixed = refine_part(animation.fixed, pinned);
    else
      out.parts[i - 1] = refine_part(animation.parts[i - 1], pinned);
  });
  std::vector<MorphPart*> parts{&out.fixed};
  for (MorphPart& part : out.parts) parts.push_back(&part);
  shared_normals(parts);
  return out;
}

}  // namespace genusmap::io
