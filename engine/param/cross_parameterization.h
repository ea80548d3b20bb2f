#pragma once
/// The cross-parameterization of two closed meshes of any genus (seed s.5): tunnel loops and genus
/// reduction on both, constrained silhouettes, the common base partition, aligned patch sides,
/// bijective patch embeddings, the metamesh and the map in both directions. What a user reads about
/// a result's quality: measure_metamesh(result.metamesh, result.source, result.target).
#include <optional>
#include <string>
#include <vector>

#include "embedding_optimization.h"
#include "jacobi_loops.h"
#include "landmarks.h"
#include "metamesh.h"
#include "metamesh_quality.h"
#include "orientation.h"
#include "parameterized_mesh.h"

namespace genusmap {

struct CrossParameterizationOptions {
  Orientation source_orientation = Orientation::standard();
  Orientation target_orientation = Orientation::standard();
  MetameshOptions metamesh;
  /// Landmark vertex pairs: base corners of both partitions (after the tunnels'), mapped exactly.
  std::vector<LandmarkPair> landmarks;
  /// Landmark tunnels: mapped loop onto loop and kept open through the morph.
  std::vector<LandmarkTunnel> tunnels;
  /// Landmark holes: mapped rim onto rim and kept open through the morph. Absent: the holes of the
  /// two meshes are paired by position where that is unambiguous (pair_holes_by_position); a list
  /// (also an empty one): exactly those.
  std::optional<std::vector<LandmarkHole>> holes;
  /// Silhouette landmarks: vertex pairs the constrained silhouette passes through on both meshes
  /// (base corners 4, 5, ...; each must fall between the same two silhouette corners, in the same
  /// order, on both).
  std::vector<LandmarkPair> silhouette_landmarks;
  /// After the landmarks: merge adjacent patches where the union is a disk and every corner stays
  /// one (merge_landmark_patches), to lower the constraint distortion.
  bool merge_patches = true;
  /// After the Tutte solve, lower each patch embedding's symmetric Dirichlet energy with its
  /// boundary fixed (optimize_embedding); off: the Tutte embeddings as they are.
  bool optimize_embeddings = true;
  EmbeddingOptimizationOptions embedding_optimization;
  /// Then move the target's interior domain points to lower the composite map's distortion
  /// (optimize_composite); needs optimize_embeddings.
  bool optimize_composite = true;
  CompositeOptimizationOptions composite_optimization;
};

struct CrossParameterization {
  ParameterizedMesh source, target;
  std::vector<JacobiLoop> source_loops, target_loops;  ///< as traced (vertex ids of the loop stage's mesh)
  int source_genus = 0, target_genus = 0;
  int source_holes = 0, target_holes = 0;  ///< boundary loops, each closed by a hole disk
  /// The landmark vertex pairs as given; pair k is base corner 4 + S + 4 T + k of both partitions
  /// (S silhouette landmarks, T landmark tunnels), unless it is a pair of silhouette corners.
  std::vector<LandmarkPair> landmarks;
  /// The landmark tunnels as loop indices of source_loops and target_loops.
  std::vector<TunnelPair> tunnels;
  /// The landmark holes as boundary loop indices, from the landmark file or paired automatically
  /// (HolePair::automatic), and per hole of either mesh left unpaired one line saying why.
  std::vector<HolePair> holes;
  std::vector<std::string> unpaired_holes;
  /// The silhouette landmarks as given; pair i is base corner 4 + i.
  std::vector<LandmarkPair> silhouette_landmarks;
  std::size_t merged_sides = 0;     ///< sides removed by merging patches (0 without landmarks)
  CompositeOptimization composite;  ///< the composite map's optimisation, per patch (empty when off)
  Metamesh metamesh;
  /// The map in both directions: per vertex of source.mesh(), its image on target.mesh(), and the
  /// reverse. Input vertex v is vertex v of the prepared mesh.
  std::vector<SurfacePoint> source_to_target, target_to_source;
  /// Wall times: per input (loops, reduction, silhouette + partition; the two inputs run in
  /// parallel), then the joint stages.
  struct Seconds {
    double source_loops = 0, source_reduction = 0, source_silhouette = 0;
    double target_loops = 0, target_reduction = 0, target_silhouette = 0;
    double prepare = 0, landmarks = 0, align = 0, embedding = 0, metamesh = 0, map = 0, total = 0;
    /// Inside `embedding`: the distortion optimisation, the slower of the two meshes (they run in
    /// parallel), and the composite map's optimisation after it.
    double embedding_optimization = 0, composite_optimization = 0;
  } seconds;
};

/// An open mesh has each boundary loop closed by a hole disk first (close_holes()), a scaffold patch
/// of its own (ScaffoldPatch::hole) that the morph never shows while that mesh is on screen.
/// \pre both meshes manifold, one component, corner tables built.
/// \throw LandmarkError for landmarks that cannot be honoured (see landmarks.h).
/// \throw TopologyError when a stage fails (the message names the mesh: "source: ..." / "target: ...").
CrossParameterization cross_parameterize(const Mesh& source, const Mesh& target,
                                         const CrossParameterizationOptions& options = {});

}  // namespace genusmap
