#pragma once
/// The closed-surface gate: the seed's pipeline (s.5) works on a closed, orientable 2-manifold of
/// one component, and this is what `genusmap loops`, `map` and `morph` make of a mesh they have
/// read before the loop search sees it. What changes no geometry is repaired (face orientation,
/// vertices no face uses); anything else is refused with one sentence.
#include "errors.h"
#include "mesh.h"

namespace genusmap {

/// A mesh the closed-surface gate refuses. what() is closed_surface_defect()'s one sentence ("is
/// not closed: 3 boundary edges in 1 open boundary loop"), for a message that names the file.
class SurfaceDefect : public InvalidInput {
public:
  using InvalidInput::InvalidInput;
};

/// Drops the vertices no face uses, keeping the others' order, and renumbers the faces; the mesh
/// is rebuilt from its arrays (without a corner table). A mesh without such vertices is left as it
/// is. Returns the number dropped. \pre every face index < #V.
Index drop_unreferenced_vertices(Mesh& mesh);

/// Returns `mesh` as the pipeline's input: closed, manifold, consistently oriented, one component,
/// finite coordinates, no unreferenced vertex, corner table built. Faces are flipped
/// (orient_consistently) when inconsistent orientation is all that is wrong with a closed manifold.
/// \throw SurfaceDefect naming what else is wrong (closed_surface_defect()).
/// allow_holes: an open surface passes too (boundary loops are left to the pipeline's hole disks).
Mesh prepare_closed_surface(Mesh mesh, bool allow_holes = false);

}  // namespace genusmap
