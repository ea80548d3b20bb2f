#pragma once
/// Spatial indices over triangles: point location in a planar triangulation (patch domains) and
/// closest points on a surface in 3-D (distances between meshes). Bounding-volume hierarchies built
/// once (TBB-parallel where it pays), queried concurrently from many tasks (const, no scratch state).
#include <array>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mesh.h"

namespace genusmap {

/// Point location among planar triangles (the faces of one patch embedding): triangle t has corners
/// uv[3t], uv[3t + 1], uv[3t + 2], counter-clockwise.
class TriangleLocator2 {
public:
  explicit TriangleLocator2(std::span<const Eigen::Vector2d> corner_uv);

  struct Hit {
    Index triangle = kInvalid;      ///< local triangle index
    Eigen::Vector3d bary{1, 0, 0};  ///< barycentric coordinates in it, each in [0, 1], sum 1
    double distance = 0;            ///< 0 when p is inside (or on) it; else the distance to it
  };
  /// The triangle containing p. Ties (p on an edge or vertex shared by several triangles) go to the
  /// lowest triangle index among those containing p with all barycentrics >= -tolerance. A point in
  /// no triangle gets the nearest one, clamped to its closest point (distance > 0), ties again to
  /// the lowest index. Barycentrics are signed areas over the triangle's area, so the tolerance is
  /// relative to each triangle's size; triangles of zero area contain nothing, clockwise ones count
  /// like counter-clockwise ones (so flipped faces show up as overlaps). An empty locator
  /// returns triangle kInvalid at infinite distance. \pre tolerance >= 0.
  Hit locate(const Eigen::Vector2d& p, double tolerance = 1e-12) const;

  /// Number of triangles whose interior contains p with every barycentric > margin (for checks:
  /// a bijective embedding gives at most 1).
  std::size_t count_strictly_containing(const Eigen::Vector2d& p, double margin) const;

  std::size_t size() const { return triangles_; }

  /// After some triangles changed: `changed` (ascending) lists every triangle whose corners are
  /// not those this locator was built with, and every triangle added since (the triangle count is
  /// now `triangles`); `changed_uv` holds their corners, 3 per entry. Every query then answers
  /// exactly as a locator built anew on all current triangles would. The unchanged triangles keep
  /// their hierarchy (cheap when few changed); the changed ones get a hierarchy of their own, which
  /// the next update replaces, so `changed` is always counted from the last full build.
  void update(std::span<const Index> changed, std::span<const Eigen::Vector2d> changed_uv,
              std::size_t triangles);

private:
  /// Lowest-index triangle with p inside among those of this hierarchy that were not replaced
  /// (triangle ids through `ids` when not empty), into `hit` when lower than its triangle.
  void find_containing(const Eigen::Vector2d& p, double tolerance, std::span<const Index> ids,
                       Hit& hit) const;
  /// Nearest such triangle, into `hit` when nearer than `best` (squared; equal: lower id).
  void find_nearest(const Eigen::Vector2d& p, std::span<const Index> ids, Hit& hit, double& best) const;
  std::size_t count_own(const Eigen::Vector2d& p, double margin) const;

  /// Flat hierarchy in depth-first order: an interior node's children are the next node and node
  /// `index`; a leaf holds the leaf slots [index, index + count).
  struct Node {
    std::array<double, 2> lo, hi;  ///< bounding box of the node's triangles
    Index index = 0;
    Index count = 0;  ///< 0 for an interior node
  };
  std::vector<Eigen::Vector2d> uv_;  // 3 corners per leaf slot, in leaf order
  std::vector<Node> nodes_;
  std::vector<Index> order_;  // leaf slot -> triangle index
  std::size_t triangles_ = 0;
  // After update(): triangles of the hierarchy above that changed (skipped there), and a hierarchy
  // of the changed and added ones with their ids (shared between copies: never modified).
  std::vector<char> replaced_;
  std::shared_ptr<const TriangleLocator2> overlay_;
  std::vector<Index> overlay_ids_;
};

/// Closest point on a set of 3-D triangles (faces of a mesh, optionally a subset).
class TriangleTree3 {
public:
  /// faces: the face indices of `mesh` to include (all faces when empty).
  explicit TriangleTree3(const Mesh& mesh, std::span<const Index> faces = {});

  struct Hit {
    Index face = kInvalid;           ///< mesh face index
    Eigen::Vector3d point{0, 0, 0};  ///< closest point
    double distance = 0;
  };
  /// Exact closest point on the included faces; equally close faces go to the lowest face index.
  /// An empty tree returns face kInvalid at infinite distance.
  Hit closest(const Eigen::Vector3d& p) const;
  /// closest(p), the same hit, started from `hint` (kInvalid, or what the previous call left in
  /// it): a query near the previous one prunes more of the tree from the start. Leaves the hit's
  /// leaf slot in `hint`.
  Hit closest(const Eigen::Vector3d& p, Index& hint) const;

private:
  /// As TriangleLocator2::Node, in 3-D.
  struct Node {
    std::array<double, 3> lo, hi;
    Index index = 0;
    Index count = 0;
  };
  std::vector<Eigen::Vector3d> corners_;  // 3 per included face, in leaf order
  std::vector<Index> face_;               // the included mesh faces, as given
  std::vector<Node> nodes_;
  std::vector<Index> order_;  // leaf slot -> position in face_
};

/// Largest distance from the sample points (3 per point) to the triangles of `tree`, computed in
/// parallel. Returns 0 for no samples.
double max_distance(std::span<const double> points, const TriangleTree3& tree);

/// Sample points of a mesh surface for one-sided Hausdorff estimates: every vertex of the listed
/// faces and, per face, its centroid and the midpoints of its edges (3 coordinates per point).
/// faces: all faces when empty. Order: the vertices ascending, then per listed face its centroid
/// followed by the midpoints of those of its edges (vertex k to k + 1) not already given by an
/// earlier listed face; so a closed mesh gives #V + #F + #E points.
std::vector<double> surface_samples(const Mesh& mesh, std::span<const Index> faces = {});

}  // namespace genusmap
