#pragma once
/// OpenSubdiv refinement of a morph animation (`genusmap refine` on a morph GLB, `morph --subdiv`).
///
/// Every part (the fixed one and each keyframe run's) is refined with the same scheme and level;
/// its shape at weight 0 and at weight 1 go through the same stencils, so the refined morph target
/// is refine(target) - refine(base). Part boundaries are pinned (SubdivisionOptions::pin_boundary):
/// where two parts meet, both refine the shared boundary into the same points, so the surface stays
/// watertight at every keyframe. Normals are recomputed from the refined shapes, area-weighted over
/// every part that has a vertex at the same place (at both ends), so shading does not break at the
/// seams between parts. Keyframes, times, weights, materials and the name are kept.
///
/// A part with UVs or colours (MorphPart::uv_source, ...) has its seam vertices split, one per side.
/// It is refined on its welded topology (one vertex per base and target position and normals), so
/// the seam changes nothing in the geometry: the positions are those of the same part without
/// attributes. Every attribute is a face-varying channel (each UV set its own, the colours at both
/// ends together), refined with SubdivisionOptions::face_varying: by default smooth inside a chart
/// and linear along seams and part boundaries, so each side of a seam keeps the linear blend of its
/// coarse UVs. The refined vertices are split again per distinct attribute value (vertex r of the
/// refined topology keeps number r, further copies follow), so the layout contract holds. A part
/// without attributes is refined exactly as before.
#include "morph_animation.h"
#include "subdivision.h"

namespace genusmap::io {

/// TBB-parallel over parts; the result does not depend on the number of threads.
/// \throw InvalidInput when a part cannot be refined (see build_subdivision()) or an attribute
///        array does not have its width per vertex (target colours need base colours).
MorphAnimation refine_morph_animation(const MorphAnimation& animation, const SubdivisionOptions& options);

}  // namespace genusmap::io
