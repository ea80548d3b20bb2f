#include "morph_parts.h"

#include <algorithm>
#include <map>
#include <utility>

#include "errors.h"
#include "geometry.h"

namespace genusmap::io {

namespace {

void append(MorphPart& to, const MorphPart& from) {
  const Index offset = Index(to.base.size() / 3);
  to.base.insert(to.base.end(), from.base.begin(), from.base.end());
  to.target.insert(to.target.end(), from.target.begin(), from.target.end());
  to.base_normals.insert(to.base_normals.end(), from.base_normals.begin(), from.base_normals.end());
  to.target_normals.insert(to.target_normals.end(), from.target_normals.begin(), from.target_normals.end());
  for (const Index v : from.triangles) to.triangles.push_back(offset + v);
  for (auto [a, b] :
       {std::pair{&to.uv_source, &from.uv_source}, std::pair{&to.uv_target, &from.uv_target},
        std::pair{&to.color_base, &from.color_base}, std::pair{&to.color_target, &from.color_target}})
    a->insert(a->end(), b->begin(), b->end());
}

}  // namespace

MorphAnimation merge_morph_animations(std::vector<MorphAnimation> animations) {
  MorphAnimation out;
  if (animations.empty()) return out;
  out.name = animations.front().name;
  out.times = animations.front().times;
  out.weights = animations.front().weights;
  std::map<std::pair<std::size_t, std::size_t>, MorphPart> runs;
  for (const MorphAnimation& animation : animations) {
    if (animation.times != out.times || animation.weights != out.weights)
      throw IoError("merge_morph_animations: the parts' animations have different keyframes");
    append(out.fixed, animation.fixed);
    for (const MorphPart& part : animation.parts) {
      MorphPart& run = runs[{part.first, part.last}];
      run.first = part.first;
      run.last = part.last;
      append(run, part);
    }
  }
  // Normals are given for every vertex or computed by the writer for a whole part: a concatenation
  // must not mix the two.
  auto check = [](const MorphPart& part) {
    if (part.base_normals.size() != part.base.size() || part.target_normals.size() != part.target.size())
      throw IoError("merge_morph_animations: a part without explicit normals");
  };
  check(out.fixed);
  for (auto& [key, part] : runs) {
    check(part);
    out.parts.push_back(std::move(part));
  }
  return out;
}

MorphPart vanishing_part(const Mesh& part, const Eigen::Vector3d& point, bool grows, std::size_t keyframes,
                         const VanishingAttributes& attributes) {
  MorphPart out;
  const std::vector<double> normals = vertex_normals(part);
  const bool split = !attributes.own_uv.empty() || !attributes.own_color.empty() ||
                     !attributes.other_uv.empty() || !attributes.other_color.empty();
  // Without attributes the part's own vertices; with them one vertex per face corner.
  const Index n = split ? part.num_corners() : part.num_vertices();
  auto vertex = [&](Index i) { return split ? part.triangles()[i] : i; };
  std::vector<double>& own = grows ? out.target : out.base;
  std::vector<double>& collapsed = grows ? out.base : out.target;
  for (Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = part.position(vertex(i));
    own.insert(own.end(), {p.x(), p.y(), p.z()});
    collapsed.insert(collapsed.end(), {point.x(), point.y(), point.z()});
    for (auto* array : {&out.base_normals, &out.target_normals})
      array->insert(array->end(), normals.begin() + 3 * vertex(i), normals.begin() + 3 * vertex(i) + 3);
  }
  if (split) {
    for (Index i = 0; i < n; ++i) out.triangles.push_back(i);
    // TEXCOORD_0 is the source's, TEXCOORD_1 the target's; the part's own values are the corners',
    // the other file's one value repeated.
    auto fill = [&](std::vector<double>& to, const std::vector<double>& own_values,
                    const std::vector<double>& other_values, bool own_side) {
      if (own_side)
        to = own_values;
      else
        for (Index i = 0; i < n && !other_values.empty(); ++i)
          to.insert(to.end(), other_values.begin(), other_values.end());
    };
    fill(out.uv_source, attributes.own_uv, attributes.other_uv, !grows);
    fill(out.uv_target, attributes.own_uv, attributes.other_uv, grows);
    fill(out.color_base, attributes.own_color, attributes.other_color, !grows);
    fill(out.color_target, attributes.own_color, attributes.other_color, grows);
    // Only the target has colours: from white, as the pairs' parts do.
    if (!out.color_target.empty() && out.color_base.empty())
      out.color_base.assign(out.color_target.size(), 1.0);
  } else {
    out.triangles.assign(part.triangles().begin(), part.triangles().end());
  }
  out.first = grows ? 1 : 0;
  out.last = grows ? keyframes - 1 : keyframes - 2;
  return out;
}

}  // namespace genusmap::io
