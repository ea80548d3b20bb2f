#pragma once
/// Both inputs' attributes on the metamesh (seed s.4: the metamesh "contains attribute information
/// for M and M'"): per metamesh face corner, the source's UVs and colours where the corner is at
/// t = 0 and the target's where it is at t = 1.
///
/// Carried by position, per face. A metamesh face lies inside one face of the source as the file
/// gave it (metamesh.h: cells), so the source's attributes at its corners are that face's,
/// interpolated by barycentric coordinates: exact at the source's vertices, and on a source seam
/// each side's faces read their own side's values. At t = 1 the corners lie on the target but the
/// face may cross the target's faces; every corner reads the target where it is, on the side of
/// any target seam that the face's centroid is on (the corner's own target face when it is in the
/// centroid's UV chart, else a face of that chart touching the point, else the centroid face's
/// affine map extended to the point). Scaffold faces (not on their input) read the input's nearest
/// point the same way.
#include <vector>

#include "metamesh.h"
#include "surface_attributes.h"

namespace genusmap {

/// Per metamesh face corner (corner c of the metamesh's corner table); an array is empty when its
/// input has no such attribute.
struct MetameshAttributes {
  std::vector<double> uv_source;     ///< 2 per corner: the source's UV set 0
  std::vector<double> uv_target;     ///< 2 per corner: the target's UV set 0
  std::vector<double> color_source;  ///< 4 per corner: the source's RGBA
  std::vector<double> color_target;  ///< 4 per corner: the target's RGBA
  bool empty() const {
    return uv_source.empty() && uv_target.empty() && color_source.empty() && color_target.empty();
  }
};

/// The attributes of `source` (the file of the map's source) and `target` on `metamesh`. Either may
/// be empty. Deterministic: the same result on any number of threads.
MetameshAttributes transfer_attributes(const Metamesh& metamesh, const SurfaceAttributes& source,
                                       const SurfaceAttributes& target);

}  // namespace genusmap
