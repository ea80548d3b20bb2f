#include "morph_scene.h"

#include <tbb/parallel_for.h>

namespace genusmap::io {

namespace {

/// Appends a frame point's positions and normals at both ends to a part; returns its index.
class PartBuilder {
public:
  PartBuilder(MorphPart& part, const Metamesh& metamesh, const std::array<std::vector<double>, 2>& normals)
      : part_(part), m_(metamesh), normals_(normals) {}

  Index add(const FramePoint& p) {
    const Eigen::Vector3d base = point_at(m_, p, 0), target = point_at(m_, p, 1);
    part_.base.insert(part_.base.end(), {base.x(), base.y(), base.z()});
    part_.target.insert(part_.target.end(), {target.x(), target.y(), target.z()});
    for (int end = 0; end < 2; ++end) {
      const double* na = &normals_[end][3 * std::size_t(p.a)];
      Eigen::Vector3d n(na[0], na[1], na[2]);
      if (p.b != kInvalid) {
        const double* nb = &normals_[end][3 * std::size_t(p.b)];
        n = (1 - p.lambda) * n + p.lambda * Eigen::Vector3d(nb[0], nb[1], nb[2]);
        n = n.squaredNorm() > 0 ? n.normalized() : Eigen::Vector3d(0, 0, 1);
      }
      auto& out = end ? part_.target_normals : part_.base_normals;
      out.insert(out.end(), {n.x(), n.y(), n.z()});
    }
    return Index(part_.base.size() / 3 - 1);
  }

private:
  MorphPart& part_;
  const Metamesh& m_;
  const std::array<std::vector<double>, 2>& normals_;
};

}  // namespace

MorphAnimation morph_animation(const Morph& morph, const Metamesh& metamesh, double duration,
                               const std::string& name, const MetameshAttributes* /*attributes*/) {
  MorphAnimation animation;
  animation.name = name;
  const auto normals = end_normals(metamesh);
  {
    PartBuilder builder(animation.fixed, metamesh, normals);
    std::vector<Index> index(metamesh.mesh.num_vertices(), kInvalid);
    for (const Index f : morph.fixed_faces)
      for (int c = 0; c < 3; ++c) {
        const Index v = metamesh.mesh.vertex(3 * f + c);
        if (index[v] == kInvalid) index[v] = builder.add({v, kInvalid, 0});
        animation.fixed.triangles.push_back(index[v]);
      }
  }
  animation.parts.resize(morph.parts.size());
  tbb::parallel_for(std::size_t(0), morph.parts.size(), [&](std::size_t i) {
    const FramePart& part = morph.parts[i];
    MorphPart& out = animation.parts[i];
    PartBuilder builder(out, metamesh, normals);
    for (const FramePoint& p : part.points) builder.add(p);
    out.triangles = part.triangles;
    out.first = part.first;
    out.last = part.last;
  });
  const std::size_t n = morph.times.size();
  for (std::size_t k = 0; k < n; ++k) {
    animation.times.push_back(morph.times[k] * duration);
    animation.weights.push_back(morph.times[k]);
  }
  return animation;
}

}  // namespace genusmap::io
