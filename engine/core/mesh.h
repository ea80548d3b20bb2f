#pragma once
/// The flat-array mesh core: positions as three coordinate arrays, triangles as one flat index
/// array, connectivity as a corner table (Rossignac's opposite-corner representation) on flat
/// arrays. Every later stage of the pipeline works on this type.
///
/// Corner c belongs to face c / 3; its vertex is triangles()[c]. The edge opposite corner c runs
/// from vertex(next(c)) to vertex(prev(c)) in the face's counter-clockwise order. opposite(c) is the
/// corner across that edge in the neighbouring face, or kInvalid on a boundary edge.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace genusmap {

using Index = std::uint32_t;
inline constexpr Index kInvalid = ~Index{0};

class Mesh {
public:
  Mesh() = default;
  /// positions: 3 * #V packed xyz; triangles: 3 * #F vertex indices, counter-clockwise seen from
  /// outside. No validation here: call validate_mesh() / build_corner_table() for that.
  Mesh(std::span<const double> positions, std::span<const Index> triangles);

  Index num_vertices() const { return static_cast<Index>(x_.size()); }
  Index num_faces() const { return static_cast<Index>(triangles_.size() / 3); }
  Index num_corners() const { return static_cast<Index>(triangles_.size()); }

  // Geometry, structure of arrays. Moving vertices never invalidates connectivity.
  std::span<const double> x() const { return x_; }
  std::span<const double> y() const { return y_; }
  std::span<const double> z() const { return z_; }
  std::span<double> x() { return x_; }
  std::span<double> y() { return y_; }
  std::span<double> z() { return z_; }
  Eigen::Vector3d position(Index v) const { return {x_[v], y_[v], z_[v]}; }
  void set_position(Index v, const Eigen::Vector3d& p);

  std::span<const Index> triangles() const { return triangles_; }
  Index vertex(Index c) const { return triangles_[c]; }

  static Index face(Index c) { return c / 3; }
  static Index next(Index c) { return c % 3 == 2 ? c - 2 : c + 1; }
  static Index prev(Index c) { return c % 3 == 0 ? c + 2 : c - 1; }

  /// Appends without touching connectivity; the corner table is dropped and must be rebuilt.
  Index add_vertex(const Eigen::Vector3d& p);
  Index add_face(Index a, Index b, Index c);
  /// Reverses the orientation of face f; the corner table is dropped and must be rebuilt.
  void flip_face(Index f);

  // ---- Connectivity -----------------------------------------------------------------------
  /// Builds opposite corners and one corner per vertex in O(#F) (counting sort of half-edges by
  /// origin, TBB-parallel matching). Boundary edges are allowed.
  /// \throw TopologyError on an out-of-range index, a face with a repeated vertex, an edge with
  ///        more than two faces, two faces that disagree on the orientation of their shared edge,
  ///        or a vertex whose faces form more than one fan.
  void build_corner_table();
  bool has_corner_table() const { return has_corner_table_; }
  Index opposite(Index c) const { return opposite_[c]; }
  std::span<const Index> opposites() const { return opposite_; }
  /// One corner at v, or kInvalid for an unreferenced vertex. On a boundary vertex it is the
  /// first corner of the fan: the one whose edge to vertex(prev(c)) is a boundary edge, so that
  /// swing_next() from it visits every face around v.
  Index vertex_corner(Index v) const { return vertex_corner_[v]; }
  std::span<const Index> vertex_corners() const { return vertex_corner_; }

  /// The corner at the same vertex in the face across the edge vertex(c) -> vertex(next(c)),
  /// or kInvalid when that edge is a boundary edge.
  Index swing_next(Index c) const {
    const Index o = opposite_[prev(c)];
    return o == kInvalid ? kInvalid : prev(o);
  }
  /// The inverse of swing_next(): across the edge vertex(prev(c)) -> vertex(c).
  Index swing_prev(Index c) const {
    const Index o = opposite_[next(c)];
    return o == kInvalid ? kInvalid : next(o);
  }
  bool is_boundary_vertex(Index v) const;
  /// The corner of edge a -> b (the corner opposite the half-edge a -> b in its face), or kInvalid.
  Index find_half_edge(Index a, Index b) const;

  // ---- Editing (each requires and keeps a valid corner table) ------------------------------
  /// Splits the edge opposite corner c at parameter t along vertex(next(c)) -> vertex(prev(c)).
  /// The one or two faces on the edge become two each. Returns the new vertex.
  Index split_edge(Index c, double t = 0.5);
  /// Splits face f at barycentric coordinates (b0, b1, b2) of its corners into three faces.
  /// Returns the new vertex.
  Index split_face(Index f, double b0, double b1, double b2);

  struct CutResult {
    /// The loop vertices as given (faces on the left of the loop direction keep them) and their
    /// new copies (faces on the right), index for index. Each forms one boundary loop.
    std::vector<Index> left, right;
  };
  /// Cuts along a simple closed edge path v0 -> v1 -> ... -> v0 (every consecutive pair an
  /// interior edge, no vertex twice, at least 3 vertices): every loop vertex is duplicated and the
  /// faces on the right of the path take the copy, giving two boundary loops.
  /// \throw TopologyError when the path is not such a loop.
  CutResult cut_along_loop(std::span<const Index> loop);

  /// A disk that closes a boundary loop. Indices below loop size refer to loop vertices,
  /// the others to interior_positions (3 per vertex) in order.
  struct FillPatch {
    std::vector<double> interior_positions;
    std::vector<Index> triangles;
  };
  /// The simplest patch for a k-gon loop: one centre vertex at the loop's centroid and a fan.
  static FillPatch fan_patch(const Mesh& mesh, std::span<const Index> loop);
  /// Closes the boundary loop `loop` (in boundary order: the mesh has the half-edges
  /// loop[i] -> loop[i+1]) with `patch`, whose boundary must be that loop reversed.
  /// Returns the index of the first new face.
  /// \throw TopologyError when loop is not a boundary loop or the patch does not fit it.
  Index fill_boundary_loop(std::span<const Index> loop, const FillPatch& patch);

  /// Every boundary loop in boundary order (the mesh has half-edges loop[i] -> loop[i+1]),
  /// each starting at its smallest vertex index, loops sorted by that vertex.
  std::vector<std::vector<Index>> boundary_loops() const;

  /// Bytes held by the core arrays (capacity, not size), for memory budgets.
  std::size_t memory_bytes() const;

private:
  void normalize_vertex_corner(Index v);

  std::vector<double> x_, y_, z_;
  std::vector<Index> triangles_;
  std::vector<Index> opposite_;
  std::vector<Index> vertex_corner_;
  bool has_corner_table_ = false;
};

/// Checks every invariant of the core arrays: indices in range, no repeated vertex in a face,
/// opposites mutual and reversing their edge (consistent orientation), vertex corners pointing at
/// their vertex and at the start of a boundary fan, every corner reached by its vertex's fan.
/// Returns a description of each violation found (empty when the mesh is consistent).
std::vector<std::string> check_invariants(const Mesh& mesh);

}  // namespace genusmap
