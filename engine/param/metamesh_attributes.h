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
#include <memory>
#include <vector>

#include <Eigen/Core>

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

class AttributeSurface;

/// An input's UV charts (its faces joined across every edge whose two ends carry the same values
/// on both sides), for cutting the morph's triangles along the target's seams at t = 1: a metamesh
/// face lies in one source face, but may cross the target's seams.
class SurfaceCharts {
public:
  /// \pre attributes has UV set 0 or colours.
  explicit SurfaceCharts(const SurfaceAttributes& attributes);
  ~SurfaceCharts();
  SurfaceCharts(const SurfaceCharts&) = delete;
  SurfaceCharts& operator=(const SurfaceCharts&) = delete;
  /// Values per point: 2 (UV set 0) + 4 (RGBA) as the input has them.
  int width() const;
  /// The chart of the input's face nearest p (equally near faces: the lowest index).
  /// `hint`: as TriangleTree3::closest's (a search near the last one starts there); may be null.
  Index chart_at(const Eigen::Vector3d& p, Index* hint = nullptr) const;
  /// Every chart with a face through p (within 1e-9 of the input's diagonal: a point on a seam is
  /// in the charts of both sides), ascending.
  std::vector<Index> charts_at(const Eigen::Vector3d& p, Index* hint = nullptr) const;
  /// The values chart `chart` has at p (its face nearest p among those at the input's face nearest
  /// p and their corners' faces), appended to `out`. When none is of the chart: the affine map,
  /// extended to p, of the chart's face at `anchor` (a point of the chart: a corner of the triangle
  /// being cut), else of the face nearest p.
  void values(Index chart, const Eigen::Vector3d& p, std::vector<double>& out,
              const Eigen::Vector3d* anchor = nullptr, Index* hint = nullptr) const;

private:
  std::unique_ptr<AttributeSurface> surface_;
};

}  // namespace genusmap
