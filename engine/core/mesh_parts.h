#pragma once
/// Parts of a mesh: the pieces a game asset is modelled from (a body, its eyes, its teeth), each an
/// edge-connected set of faces. Two parts that touch at a vertex only (a handle welded to a body at
/// one point) are two parts: the shared vertex is copied into each, which changes no geometry and
/// leaves every part's own vertices manifold where the whole mesh was not.
#include <vector>

#include "mesh.h"

namespace genusmap {

struct MeshPart {
  Mesh mesh;                  ///< the part's faces (no corner table), in the whole mesh's face order
  std::vector<Index> vertex;  ///< per part vertex: its vertex in the whole mesh
  std::vector<Index> face;    ///< per part face: its face in the whole mesh
};

/// Faces joined by an edge (two faces using the same two vertices, either way round, so also
/// across a non-manifold edge or an inconsistently wound one) are in the same part. Parts are
/// numbered by their lowest face; each keeps the whole mesh's vertex order. Vertices no face
/// uses belong to no part. \pre every face index < #V.
std::vector<MeshPart> split_into_parts(const Mesh& mesh);

/// The number of parts split_into_parts() would return, without building them.
Index count_parts(const Mesh& mesh);

}  // namespace genusmap
