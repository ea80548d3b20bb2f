#pragma once
/// One input prepared for the map (seed s.5): reduced to genus 0, its constrained silhouette, its
/// base partition and its patch embeddings, and the two ways of naming a point on it. A surface
/// point is a face and barycentric coordinates; a domain point is a patch of the common layout and
/// its uv there (on a side also the side parameter, at a base corner the corner). Both inputs share
/// one layout and bijective patch embeddings, so a domain point names a point on each of them: that
/// is the correspondence the metamesh and the map are built on.
///
/// Points on a patch side are located by their side parameter, so both patches along a side agree.
#include <array>
#include <vector>

#include <Eigen/Core>

#include "base_partition.h"
#include "genus_reduction.h"
#include "mesh.h"
#include "patch_embedding.h"
#include "silhouette.h"
#include "spatial_index.h"

namespace genusmap {

/// A point on a mesh: a face and the barycentric coordinates of its three corners (sum 1).
struct SurfacePoint {
  Index face = kInvalid;
  std::array<double, 3> bary{1, 0, 0};
};

Eigen::Vector3d surface_position(const Mesh& mesh, const SurfacePoint& point);

/// A point of the common domain: a patch and its uv there; for a point on a side also the side and
/// its parameter, for a base corner the corner (then uv is the corner's point in `patch`).
struct DomainPoint {
  Index patch = kInvalid;
  Eigen::Vector2d uv{0, 0};
  Index side = kInvalid;
  double param = 0;
  Index corner = kInvalid;
};

/// One input prepared for the map: reduced to genus 0, silhouette traced, partitioned, its sides
/// aligned with the other input's (same side parameters on both), embedded, with a point locator
/// per patch domain.
struct ParameterizedMesh {
  GenusReduction reduction;  ///< mesh, scaffold tables
  ConstrainedSilhouette silhouette;
  BasePartition partition;
  MeshEmbedding embedding;
  std::vector<TriangleLocator2> locators;  ///< per patch, over embedding.patches[p].corner_uv
  Index input_vertices = 0;                ///< vertices 0 .. input_vertices - 1 are the input's
  const Mesh& mesh() const { return reduction.mesh; }
};

/// Builds the per-patch locators of `m` from its embedding.
void build_locators(ParameterizedMesh& m);

/// Domain point of vertex v of `m`, and of a point on its surface.
DomainPoint domain_point(const ParameterizedMesh& m, Index v);
DomainPoint domain_point(const ParameterizedMesh& m, const SurfacePoint& p);
/// The point of `m` at a domain point: by side parameter on a side, exactly at a corner, else by
/// planar point location in the patch.
SurfacePoint locate(const ParameterizedMesh& m, const DomainPoint& d);

}  // namespace genusmap
