#pragma once
/// Which part of the source becomes which part of the target when both files have several parts
/// (mesh_parts.h). A pair is mapped and morphed as two single-part meshes are; a part left without
/// a partner shrinks to a point over the morph (a source part) or grows from one (a target part).
#include <optional>
#include <utility>
#include <vector>

#include "mesh.h"

namespace genusmap {

struct PartPair {
  Index source = 0, target = 0;
  bool automatic = true;  ///< paired by size and position, not by the landmark file
  double cost = 0;        ///< the pairing cost below (0 for a pair the file names)
};

struct PartPairing {
  std::vector<PartPair> pairs;         ///< by source part
  std::vector<Index> unpaired_source;  ///< ascending
  std::vector<Index> unpaired_target;  ///< ascending
};

/// Where a part sits in its file and how much of it it is, in the file's unit box (the bounding
/// box of all parts moved onto the origin and scaled to a unit diagonal).
struct PartShape {
  Eigen::Vector3d centroid{0, 0, 0};  ///< area-weighted, in the unit box
  double area_share = 0;              ///< the part's area over the file's
};
std::vector<PartShape> part_shapes(const std::vector<const Mesh*>& parts);

/// The cost of pairing two parts: the distance of their centroids in the unit boxes plus half the
/// absolute log ratio of their area shares (a part twice the other's share costs as much as 0.35 of
/// the unit box).
double part_pairing_cost(const PartShape& a, const PartShape& b);

/// explicit_pairs (from the landmark file): exactly these pairs (each part at most once; the caller
/// checks the indices), the others unpaired. Without them: pairs of least cost first, until one side
/// has no part left, so min(#source, #target) pairs; equal costs go to the lower indices.
PartPairing pair_parts(const std::vector<PartShape>& source, const std::vector<PartShape>& target,
                       const std::optional<std::vector<std::pair<Index, Index>>>& explicit_pairs);

/// The area-weighted centroid of a mesh's faces (the mean of its vertices when it has no area).
Eigen::Vector3d area_centroid(const Mesh& mesh);

}  // namespace genusmap
