#pragma once
/// Uniform subdivision of triangle meshes with OpenSubdiv (`genusmap refine`, `morph --subdiv`).
///
/// The refined vertices are fixed linear combinations of the input vertices (OpenSubdiv's
/// Far::TopologyRefiner, uniform, with the values carried level by level by Far::PrimvarRefiner).
/// Building a Subdivision once and applying it to several vertex arrays refines them consistently:
/// the morph's shape at weight 0 and at weight 1 go through the same weights, so the refined morph
/// target is refine(target) - refine(base), as subdivision is linear in the positions.
///
/// Face counts: Loop splits every triangle into 4 per level (4^N triangles). Catmull-Clark and
/// bilinear first split a triangle into 3 quads, then every quad into 4; each quad is written as two
/// triangles, so a triangle becomes 6 * 4^(N-1) triangles.
///
/// Face-varying channels carry values that belong to face corners rather than vertices (texture
/// coordinates, which differ on the two sides of a UV seam): the topology is the vertices', and a
/// channel's values are refined with OpenSubdiv's face-varying rules, so a seam stays a seam.
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "mesh.h"

namespace genusmap {

enum class SubdivisionScheme { loop, catmark, bilinear };

/// "loop", "catmark" or "bilinear". \throw InvalidInput on another name.
SubdivisionScheme subdivision_scheme(std::string_view name);
const char* to_string(SubdivisionScheme scheme);

struct SubdivisionOptions {
  int level = 1;  ///< 1..kMaxSubdivisionLevel
  SubdivisionScheme scheme = SubdivisionScheme::loop;
  /// Boundary vertices become infinitely sharp corners and boundary edges stay straight: the
  /// boundary is split into 2^N equal pieces and keeps its points bit for bit. Two open parts that
  /// share a boundary (the parts of a morph animation) then stay watertight after refinement. Off,
  /// boundaries are smoothed as creases (OpenSubdiv's "edge only" boundary rule).
  bool pin_boundary = true;
  /// How face-varying channels are interpolated (OpenSubdiv's Sdc::Options::FVarLinearInterpolation):
  /// `linear_boundaries` smooths them inside a chart like the positions and keeps every channel
  /// boundary (a seam, the open boundary) and its corners piecewise linear; `linear_all` is linear
  /// everywhere (every refined value is the barycentric blend of its coarse triangle's corners).
  enum class FaceVarying { linear_boundaries, linear_all } face_varying = FaceVarying::linear_boundaries;
};

/// One face-varying channel of a triangle mesh: `values` distinct values, and the value of every
/// triangle corner (3 per triangle, in the triangles' order). Corners of one vertex with the same
/// value share it; where two triangles meet with different values at a vertex, the channel has a
/// seam there. \pre a value belongs to the corners of one vertex only.
struct FaceVaryingChannel {
  Index values = 0;
  std::span<const Index> corner_values;
};

inline constexpr int kMaxSubdivisionLevel = 6;

/// The refined topology, and the refinement of per-vertex values through it.
class Subdivision {
public:
  Index input_vertices() const { return input_vertices_; }
  Index output_vertices() const { return output_vertices_; }
  /// Refined triangles, 3 per face, oriented as the input.
  std::span<const Index> triangles() const { return triangles_; }

  /// Refines per-vertex values, `width` per vertex (3 for positions, 6 for two shapes at once):
  /// #input x width in, #output x width out. Every value is summed in a fixed order, so the result
  /// does not depend on threads; one call is serial (callers run parts in parallel), and calls may
  /// run concurrently. \throw InvalidInput on a size mismatch.
  std::vector<double> apply(std::span<const double> values, int width = 3) const;

  int face_varying_channels() const { return int(channel_values_.size()); }
  /// The refined channel's value count and its value at every refined triangle corner (3 per face,
  /// the corners of triangles()).
  Index output_values(int channel) const { return channel_values_.at(std::size_t(channel)); }
  std::span<const Index> corner_values(int channel) const {
    return channel_corners_.at(std::size_t(channel));
  }
  /// Refines a face-varying channel's values, `width` per value: #values x width in (the channel's
  /// input values), output_values(channel) x width out. Serial and deterministic as apply().
  /// \throw InvalidInput on a size mismatch or a channel out of range.
  std::vector<double> apply_face_varying(int channel, std::span<const double> values, int width) const;

  struct Refiner;  ///< OpenSubdiv's refiner, kept out of this header

private:
  friend Subdivision build_subdivision(std::span<const Index>, Index, const SubdivisionOptions&,
                                       std::span<const FaceVaryingChannel>);
  Index input_vertices_ = 0, output_vertices_ = 0;
  std::shared_ptr<const Refiner> refiner_;
  std::vector<Index> triangles_;
  std::vector<Index> input_values_, channel_values_;  // per channel: value counts in and out
  std::vector<std::vector<Index>> channel_corners_;   // per channel: 3 per refined triangle
};

/// \throw InvalidInput when the level is out of range, an index is out of range, a vertex is used
///        by no triangle, the refined mesh would not fit 32-bit indices, or OpenSubdiv rejects the
///        topology (its message is passed on); when a channel has a corner count other than the
///        triangles', a value out of range, a value used by no corner or by corners of two vertices.
Subdivision build_subdivision(std::span<const Index> triangles, Index vertex_count,
                              const SubdivisionOptions& options,
                              std::span<const FaceVaryingChannel> channels = {});

/// The refined mesh. Same exceptions as build_subdivision().
Mesh subdivide(const Mesh& mesh, const SubdivisionOptions& options);

}  // namespace genusmap
