#pragma once
/// Metamesh (seed s.5, "Metamesh"): one connectivity that carries both inputs. It starts as the
/// source mesh (reduced to genus 0, cut by the silhouette, aligned with the target along the patch
/// sides); the target's cut loops are inserted as edge chains (walking each loop edge through the
/// domain triangulation and splitting what it crosses), and it is refined by edge splits until the
/// target is resolved: every target vertex and every midpoint of a metamesh edge is checked against
/// the target, and where the metamesh at t = 1 misses the target by more than the tolerance the
/// offending edge is split. Splits keep every source vertex and edge, so at t = 0 the metamesh is
/// exactly the source.
///
/// Every metamesh vertex is located in both inputs' patch domains (the same domain on both meshes,
/// bijective patch embeddings), which gives its face and barycentric coordinates on each input.
/// Points on a patch side are located by their side parameter, so both patches along a side agree.
/// How far the result lies from the inputs: metamesh_quality.h.
#include <vector>

#include <Eigen/Core>

#include "base_partition.h"
#include "mesh.h"
#include "parameterized_mesh.h"

namespace genusmap {

struct MetameshOptions {
  int max_passes = 48;        ///< refinement passes at most (0: the source connectivity unrefined)
  double tolerance = 0.0025;  ///< of the target's bounding-box diagonal
};

struct Metamesh {
  Mesh mesh;                   ///< connectivity and positions at t = 0 (on the source)
  Index source_vertices = 0;   ///< vertices 0 .. source_vertices - 1 are the source's, same positions
  std::vector<double> target;  ///< 3 per vertex: positions at t = 1 (on the target)
  std::vector<SurfacePoint> on_source, on_target;  ///< per vertex
  BasePartition partition;                         ///< the layout on the metamesh
  std::vector<Index> vertex_patch;                 ///< per vertex: home patch of its domain point
  std::vector<Eigen::Vector2d> vertex_uv;
  std::vector<char> source_scaffold_face;  ///< per face: inside a source scaffold patch
  std::vector<char> target_scaffold_face;  ///< per face: inside a target scaffold patch (the target's cut
                                           ///< loops are edge chains of the metamesh, so every face is
                                           ///< wholly inside or outside)
  /// Seams. An edge between a scaffold face and a surface face of the same input is a seam: a piece of
  /// one of that input's cut loops. Each cut loop has two copies, and the metamesh keeps the same
  /// points on both: source_twin[v] is the vertex at the same point of the other copy of v's source
  /// loop (same position at t = 0, bit for bit), target_twin[v] likewise for the target loops at
  /// t = 1; kInvalid off the seams. Welding by position at t = 0 (t = 1) closes the source's
  /// (target's) tunnels again.
  std::vector<Index> source_twin, target_twin;
  int refinement_passes = 0;  ///< passes that split something
  double max_error = 0;       ///< largest correspondence error at the checked points after the
                              ///< last pass, relative to the target's diagonal
  bool converged = false;     ///< no checked point above the tolerance
};

/// Domain point of metamesh vertex v in patch `patch` (one of the patches around it: a vertex on a
/// side or at a corner has a point in each).
Eigen::Vector2d metamesh_uv(const Metamesh& metamesh, Index v, Index patch);

/// \pre both inputs share one layout (layout_mismatch empty) and aligned sides.
Metamesh build_metamesh(const ParameterizedMesh& source, const ParameterizedMesh& target,
                        const MetameshOptions& options);

}  // namespace genusmap
