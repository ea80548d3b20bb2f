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
/// \pre every animation has the same times and weights.
/// \throw IoError when the times or weights differ (attribute sets that differ between parts the
///        writer refuses).
MorphAnimation merge_morph_animations(std::vector<MorphAnimation> animations);

/// What a part without a partner carries of both files' attributes (the sets the parts of the
/// pairs have, morph_animation()): its own per face corner, and the other file's at the point it
/// collapses to (one value for every corner). An empty set: the file has none.
struct VanishingAttributes {
  std::vector<double> own_uv, own_color;      ///< 2 / 4 per face corner of the part
  std::vector<double> other_uv, other_color;  ///< 2 / 4: the other file's values at the point
};

/// A part without a partner as a part of the animation: `grows` false (a source part), its own
/// shape at weight 0, every vertex at `point` at weight 1, shown at keyframes 0 .. keyframes - 2
/// (hidden at the end, where it has collapsed); `grows` true (a target part), the reverse, shown
/// at keyframes 1 .. keyframes - 1. Its normals are its own at both weights. With attributes, one
/// vertex per face corner: TEXCOORD_0 the source's UV, TEXCOORD_1 the target's, COLOR_0 the
/// source's colour (white when only the target has colours) morphing to the target's.
/// \pre keyframes >= 2.
MorphPart vanishing_part(const Mesh& part, const Eigen::Vector3d& point, bool grows, std::size_t keyframes,
                         const VanishingAttributes& attributes = {});

}  // namespace genusmap::io
