#pragma once
/// Landmark vertices in the base partition (seed s.5, "Base Partitioning"): a pair of vertices,
/// one on each mesh, that the map must take exactly onto each other. Each pair becomes a base
/// corner of both partitions, joined to the layout by a consistent pair of paths on each mesh.
///
/// How a pair is inserted (genusmap's construction; the seed triangulates all landmarks at once):
/// the landmark lies inside the same patch P on both meshes (with the constrained silhouette, the
/// same region, front or back). It is joined by two new sides to two distinct corners a and b of
/// P, which splits P into two disks on both meshes. The paths are face paths (Dijkstra between face
/// centroids inside P, crossing no side and entering no scaffold face, so no non-landmark loop is
/// split between patches) turned into edge paths by splitting the crossed edges at their midpoints,
/// robust on coarse meshes. Pairs are inserted greedily, shortest combined length of the four paths
/// first; a choice of corners after which some landmark still to be inserted would lie in different
/// halves on the two meshes is discarded and the next choice tried. Every patch stays a disk with
/// at least three corners, and the two layouts stay identical patch for patch, side for side.
///
/// Landmark tunnels (kept open through the morph) are not implemented yet: see the README.
#include <span>
#include <string>
#include <vector>

#include "errors.h"
#include "metamesh.h"

namespace genusmap {

/// A landmark vertex pair: vertex ids of the input meshes (the same ids in the prepared meshes).
struct LandmarkPair {
  Index source = kInvalid, target = kInvalid;
};

/// A landmark configuration genusmap cannot honour: a vertex out of range or used twice, a pair in
/// different regions on the two meshes, a pair that cannot be joined consistently. The message
/// names the landmark ("landmark 3: ...", numbered from 0 in the order given).
class LandmarkError : public InvalidInput {
public:
  using InvalidInput::InvalidInput;
};

/// Adds every pair as a base corner of both partitions (corners 4, 5, ... in the order given). A
/// pair of silhouette corners with the same label (x_min, y_max, x_max, y_min) is kept as it is: it
/// already maps exactly.
/// \pre `source` and `target` hold the genus-reduced meshes with their silhouette partitions (same
/// layout), corner tables built, no embedding yet. \throw LandmarkError.
void add_landmark_vertices(ParameterizedMesh& source, ParameterizedMesh& target, std::span<const LandmarkPair> pairs);

}  // namespace genusmap
