#pragma once
/// The engine's morph laid out for the animated glTF writer: the faces that are whole at every
/// keyframe in one part, each run of keyframes' faces (whole over the run, or cut at one keyframe) in their
/// own part, all sharing one morph target (source shape at weight 0, target shape at weight 1).
#include "metamesh_attributes.h"
#include "morph.h"
#include "morph_animation.h"

namespace genusmap::io {

/// duration: seconds from the first keyframe to the last (keyframe k at k / (N - 1) of it).
/// attributes: both inputs' attributes on the metamesh (transfer_attributes); when present, a
/// part's vertex where they differ between the faces around it is split per side. target_charts:
/// the target's charts (when it has UVs or colours): triangles crossing the target's seams at t = 1
/// are cut along them, so every corner reads the target's values on its own side.
MorphAnimation morph_animation(const Morph& morph, const Metamesh& metamesh, double duration,
                               const std::string& name = "morph",
                               const MetameshAttributes* attributes = nullptr,
                               const SurfaceCharts* target_charts = nullptr);

/// The whole metamesh as one part with both inputs' attributes, for `map`'s file: every face, a
/// vertex split per side where the attributes differ around it, and with target_charts the faces
/// crossing the target's seams at t = 1 cut along them (as morph_animation() does for its parts).
MorphPart metamesh_part(const Metamesh& metamesh, const MetameshAttributes& attributes,
                        const SurfaceCharts* target_charts = nullptr);

}  // namespace genusmap::io
