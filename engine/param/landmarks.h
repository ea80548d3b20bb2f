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
/// Landmark tunnels (seed s.5): a tunnel loop of each mesh that the map takes onto each other and
/// the morph keeps open. The loop is cut and filled like the others, but each of its two scaffold
/// disks becomes a base patch of its own (never shown) with two corners, the loop vertices highest
/// and lowest on screen, and two sides along the loop; the sides of one copy are the twins of the
/// other's (same points, same parameters). The copies are paired between the meshes by region
/// (front or back). The region around a disk is then an annulus; it is cut into two disks by two new
/// sides from the hole's corners to two distinct corners of the region, traced and checked exactly
/// as a landmark vertex's.
///
/// Sources: landmark_tunnels.cpp, landmark_vertices.cpp, landmark_merging.cpp (merging base
/// patches), and landmark_joining.* for what tunnels and vertices share (joining a corner to the
/// layout, trying a choice on copies of both meshes).
#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "errors.h"
#include "genus_reduction.h"
#include "mesh.h"
#include "orientation.h"
#include "parameterized_mesh.h"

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

/// A landmark tunnel named on one mesh: a tunnel loop index (as `genusmap loops` numbers them) or a
/// point, which takes the nearest loop.
struct TunnelRef {
  Index loop = kInvalid;
  std::optional<Eigen::Vector3d> point;
  /// The tunnel's landmark vertices on this mesh (two or more), as points snapped to the nearest
  /// vertex of the loop; corner i of the other mesh maps onto corner i, so both lists must run the
  /// same way round the tunnel. By default two: the loop vertices highest and lowest on screen.
  std::optional<std::vector<Eigen::Vector3d>> corners;
};

struct LandmarkTunnel {
  TunnelRef source, target;
};

/// A landmark hole (issue: open inputs): a boundary loop of each mesh that the map takes rim onto
/// rim and the morph keeps open. Named as a tunnel is (TunnelRef), `loop` being the index of the
/// boundary loop as `genusmap info --json` lists them under `holes` (the order of
/// ScaffoldPatch::hole), a point taking the nearest rim; corners snap to rim vertices.
struct LandmarkHole {
  TunnelRef source, target;
};

/// A landmark hole as boundary loop indices of the two meshes.
struct HolePair {
  Index source = kInvalid, target = kInvalid;
  std::optional<std::vector<Eigen::Vector3d>> source_corners, target_corners;  ///< as in TunnelRef
  bool automatic = false;  ///< paired by pair_holes_by_position, not by the landmark file
  double distance = 0;     ///< automatic: the rims' distance in the unit boxes (rim_distance)
};

/// What the automatic pairing of holes decided: the pairs, and per hole left open why.
struct HolePairing {
  std::vector<HolePair> pairs;
  std::vector<std::string> unpaired;  ///< one line per hole of either mesh not paired
};

/// Rims closer than this (symmetric mean distance, of the unit box's diagonal) may be paired.
constexpr double kHolePairingDistance = 0.1;

/// Distance between rim a of `source` and rim b of `target` after both bounding boxes are moved
/// and scaled onto the unit-diagonal box at the origin: the larger of the two mean distances
/// from one rim's vertices to the other rim's polygon.
double rim_distance(const GenusReduction& source, Index a, const GenusReduction& target, Index b);

/// Holes paired without landmarks: rim a of the source with rim b of the target when each is the
/// other's nearest (rim_distance), within kHolePairingDistance, and unambiguous: every other rim
/// of either is at least twice as far and 0.02 farther. \pre both genus-reduced.
HolePairing pair_holes_by_position(const GenusReduction& source, const GenusReduction& target);

/// Boundary loop indices of landmark holes: a point takes the rim nearest to it. 	hrow
/// LandmarkError ("landmark hole k: ...") for an index out of range, a point farther than
/// kTunnelPointTolerance of the diagonal from every rim, or a rim named twice.
std::vector<HolePair> resolve_landmark_holes(std::span<const LandmarkHole> holes,
                                             const GenusReduction& source, const GenusReduction& target);

/// A landmark tunnel as loop indices of the two meshes.
struct TunnelPair {
  Index source = kInvalid, target = kInvalid;
  std::optional<std::vector<Eigen::Vector3d>> source_corners, target_corners;  ///< as in TunnelRef
};

/// A tunnel point must lie within this fraction of its mesh's bounding-box diagonal of a loop.
constexpr double kTunnelPointTolerance = 0.1;

/// Loop indices of the tunnels: a point takes the loop nearest to it (distance to the loop's
/// polygon). \pre `source` and `target` genus-reduced (their scaffold patches give the loops).
/// \throw LandmarkError ("landmark tunnel k: ...") for an index out of range, a point farther than
/// the tolerance from every loop, or a loop named twice.
std::vector<TunnelPair> resolve_landmark_tunnels(std::span<const LandmarkTunnel> tunnels,
                                                 const GenusReduction& source, const GenusReduction& target);

/// Makes every landmark tunnel part of both partitions (see above): per tunnel and copy role its m
/// corners (appended in tunnel, role, corner order), m sides along the loop and one patch; then
/// every landmark hole likewise with its one disk (the hole disk of close_holes(), which becomes a
/// tunnel patch: never shown, the rim a chain of sides on both meshes, so rim maps onto rim). The
/// disks of both meshes must lie in the same region. Vertex landmarks still to come (`pending`)
/// are kept in the same patch on both meshes.
/// \pre both silhouette-partitioned (same layout), no landmark vertex yet. \throw LandmarkError.
void add_landmark_tunnels(ParameterizedMesh& source, ParameterizedMesh& target,
                          std::span<const TunnelPair> tunnels, std::span<const HolePair> holes,
                          const Orientation& source_orientation, const Orientation& target_orientation,
                          std::span<const LandmarkPair> pending);

/// Adds every pair as a base corner of both partitions (the next corners, in the order given). A
/// pair of silhouette corners with the same label (x_min, y_max, x_max, y_min) is kept as it is: it
/// already maps exactly.
/// \pre `source` and `target` hold the genus-reduced meshes with their silhouette partitions (same
/// layout), corner tables built, no embedding yet. \throw LandmarkError.
void add_landmark_vertices(ParameterizedMesh& source, ParameterizedMesh& target,
                           std::span<const LandmarkPair> pairs);

/// Merges adjacent patches of both partitions where allowed (seed s.5: the base triangles are
/// merged into larger disks to reduce the constraint distortion): a side is removed when it is not
/// one of the first `fixed_sides` (the constrained silhouette's), not on a landmark tunnel's loop
/// or disk, has two different patches on its sides that share no other side and no other corner
/// (so their union is a disk), and leaves each of its end corners with two sides or more (every
/// corner stays a corner, so every landmark still maps exactly). Longest sides (both meshes'
/// lengths summed) first; the two layouts stay identical. Returns the number of sides removed.
/// \pre the same layout on both, corner tables built, no embedding yet.
std::size_t merge_landmark_patches(ParameterizedMesh& source, ParameterizedMesh& target,
                                   std::size_t fixed_sides);

}  // namespace genusmap
