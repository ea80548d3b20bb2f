#pragma once
/// OpenSubdiv refinement of a morph animation (`genusmap refine` on a morph GLB, `morph --subdiv`).
///
/// Every part (the fixed one and each keyframe run's) is refined with the same scheme and level;
/// its shape at weight 0 and at weight 1 go through the same stencils, so the refined morph target
/// is refine(target) - refine(base). Part boundaries are pinned (SubdivisionOptions::pin_boundary):
/// where two parts meet, both refine the shared boundary into the same points, so the surface stays
/// watertight at every keyframe. Normals are recomputed from the refined shapes, area-weighted over
/// every part that has a vertex at the same place (at both ends), so shading does not break at the
/// seams between parts. Keyframes, times, weights and the name are kept.
#include "morph_animation.h"
#include "subdivision.h"

namespace genusmap::io {

/// TBB-parallel over parts; the result does not depend on the number of threads.
/// \throw InvalidInput when a part cannot be refined (see build_subdivision()).
MorphAnimation refine_morph_animation(const MorphAnimation& animation, const SubdivisionOptions& options);

}  // namespace genusmap::io
