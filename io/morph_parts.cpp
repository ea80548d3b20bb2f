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

MorphPart vanishing_part(const Mesh& part, const Eigen::Vector3d& point, bool grows, std::size_t keyframes) {
  MorphPart out;
  std::vector<double> own;
  for (Index v = 0; v < part.num_vertices(); ++v) {
    const Eigen::Vector3d p = part.position(v);
    own.insert(own.end(), {p.x(), p.y(), p.z()});
  }
  std::vector<double> collapsed;
  for (Index v = 0; v < part.num_vertices(); ++v) collapsed.insert(collapsed.end(), {point.x(), point.y(), point.z()});
  const std::vector<double> normals = vertex_normals(part);
  out.base = grows ? collapsed : own;
  out.target = grows ? own : collapsed;
  out.base_normals = normals;
  out.target_normals = normals;
  out.triangles.assign(part.triangles().begin(), part.triangles().end());
  out.first = grows ? 1 : 0;
  out.last = grows ? keyframes - 1 : keyframes - 2;
  return out;
}

}  // namespace genusmap::io
