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

  struct Refiner;  ///< OpenSubdiv's refiner, kept out of this header

private:
  friend Subdivision build_subdivision(std::span<const Index>, Index, const SubdivisionOptions&);
  Index input_vertices_ = 0, output_vertices_ = 0;
  std::shared_ptr<const Refiner> refiner_;
  std::vector<Index> triangles_;
};

/// \throw InvalidInput when the level is out of range, an index is out of range, a vertex is used
///        by no triangle, the refined mesh would not fit 32-bit indices, or OpenSubdiv rejects the
///        topology (its message is passed on).
Subdivision build_subdivision(std::span<const Index> triangles, Index vertex_count,
                              const SubdivisionOptions& options);

/// The refined mesh. Same exceptions as build_subdivision().
Mesh subdivide(const Mesh& mesh, const SubdivisionOptions& options);

}  // namespace genusmap
