#pragma once
/// What a user reads about a metamesh (seed s.5, the map's quality): how far it lies from each input
/// at its two ends (Hausdorff distance by sampling) and how much each patch's faces are distorted
/// between the two ends (symmetric Dirichlet energy).
#include <cstddef>
#include <vector>

#include "metamesh.h"
#include "parameterized_mesh.h"

namespace genusmap {

/// What a user reads about a metamesh. Distances relative to the target's (resp. source's) diagonal.
struct MetameshQuality {
  double source_distance = 0;  ///< t = 0 against the source, both ways (max of the two)
  double target_to_metamesh =
      0;  ///< every sampled point of the target's own surface to the metamesh at t = 1
  double metamesh_to_target =
      0;  ///< sampled points of the metamesh at t = 1 off the target's scaffold, to the target
  struct Patch {
    double dirichlet_mean = 0, dirichlet_max = 0;  ///< symmetric Dirichlet energy, area-weighted mean and max
    std::size_t degenerate = 0;  ///< needle faces at t = 0 or t = 1 (area <= 1e-10 x longest edge^2),
                                 ///< not in mean or max: their energy only says they collapsed
  };
  std::vector<Patch> patches;  ///< per patch, faces off both scaffolds, target scaled to the source's area
};

MetameshQuality measure_metamesh(const Metamesh& metamesh, const ParameterizedMesh& source,
                                 const ParameterizedMesh& target);

}  // namespace genusmap
