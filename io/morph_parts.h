#pragma once
/// One animation for files of several parts (mesh_parts.h): the animations of every part pair,
/// laid side by side, and the parts without a partner, which shrink to a point over the morph or
/// grow from one.
#include <vector>

#include "mesh.h"
#include "morph_animation.h"

namespace genusmap::io {

/// The animations side by side: the fixed parts concatenated into one, and the parts shown over
/// the same keyframes first..last concatenated into one part each (ordered by first, then last), so
/// the file has one node per run of keyframes as a single pair's file has.
/// \pre every animation has the same times and weights and none has attributes.
/// \throw IoError when the times or weights differ.
MorphAnimation merge_morph_animations(std::vector<MorphAnimation> animations);

/// A part without a partner as a part of the animation: `grows` false (a source part), its own
/// shape at weight 0, every vertex at `point` at weight 1, shown at keyframes 0 .. keyframes - 2
/// (hidden at the end, where it has collapsed); `grows` true (a target part), the reverse, shown
/// at keyframes 1 .. keyframes - 1. Its normals are its own at both weights. \pre keyframes >= 2.
MorphPart vanishing_part(const Mesh& part, const Eigen::Vector3d& point, bool grows, std::size_t keyframes);

}  // namespace genusmap::io
