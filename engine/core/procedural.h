#pragma once
/// Procedural closed surfaces: the project's own default data and test fixtures.
/// All three are deterministic: the same arguments give byte-identical arrays whatever the
/// number of TBB threads.
#include "mesh.h"
#include "surface_attributes.h"

namespace genusmap {

/// Icosphere of radius 1 centred at the origin: the icosahedron with every edge halved and pushed
/// onto the sphere, `subdivisions` times. Exactly 20 * 4^subdivisions faces and
/// 10 * 4^subdivisions + 2 shared vertices; closed, genus 0, counter-clockwise seen from outside.
/// \throw InvalidInput unless 0 <= subdivisions <= 10.
Mesh make_sphere(int subdivisions);

/// Torus around the z axis, major radius R, minor radius r, nu x nv quads split in two:
/// exactly 2 * nu * nv faces and nu * nv vertices (vertex i * nv + j at angle 2 pi i / nu about z
/// and 2 pi j / nv about the tube), genus 1, counter-clockwise seen from outside.
/// \throw InvalidInput unless nu >= 3, nv >= 3, R > r > 0 and 6 * nu * nv fits an Index.
Mesh make_torus(double R, double r, Index nu, Index nv);

/// A smooth closed orientable surface of the given genus with about `faces` faces (within 10% of
/// the request; 6% in practice): a gently bent, rounded plate with `genus` round holes in a
/// near-square grid. The plate lies across the x-y plane, longest along x, then y, so the holes
/// face a viewer looking along -z; it is centred at the origin with a largest extent of 2. The
/// surface is tangent-continuous (flat faces meeting half-round walls and rim) and the mesh is
/// structured, with every vertex on the surface: no triangle angle below 15 degrees, no vertex
/// valence above 8, one component, closed, manifold, consistently oriented outward. The holes are
/// moved slightly off the grid so that no two holes of a row (column) share a height along y (x).
/// \throw InvalidInput unless 0 <= genus <= 32 and 250 * (genus + 1) <= faces <= 100'000'000.
Mesh make_genus_surface(int genus, Index faces);

/// `mesh` with `holes` round holes cut into it, an open surface as a scan or a modelled asset with
/// an opening has them: hole k is the faces whose centroid lies within radius * (bounding-box
/// diagonal) of the vertex farthest along direction k of +x, -x, +y, -y, +z, -z (the lowest index
/// on a tie), grown where needed so that every rim is a simple loop (no vertex joins two fans).
/// Vertices no face keeps are dropped; the others keep their order. Holes that meet are one.
/// \throw InvalidInput unless 0 <= holes <= 6 and 0 < radius <= 0.25.
Mesh cut_holes(const Mesh& mesh, int holes, double radius = 0.05);

/// `mesh` with `parts - 1` icospheres beside it, a file of several parts as a modelled asset with
/// separate pieces (eyes, buttons) is: sphere k (from 0) has radius (0.08 + 0.03 k) * the largest
/// extent of the mesh's bounding box, its centre 1.5 radii above the box along +y, the spheres
/// spread evenly along x over the box's middle half (centred when there is one). Each sphere has
/// the subdivision level whose face count is nearest 4% of the mesh's (at least 2, at most 6).
/// The mesh's own vertices and faces come first, unchanged.
/// \throw InvalidInput unless 1 <= parts <= 8 and the mesh has a vertex.
Mesh add_parts(const Mesh& mesh, int parts);

/// Generated attributes for any mesh, as a textured asset has them: UV set 0 by box projection
/// into a 3 x 2 atlas (each face goes to the slot of its normal's dominant axis and sign, and is
/// projected onto that axis' plane, scaled by the bounding box into the slot with a 2% margin), so
/// there are real UV seams where neighbouring faces take different slots; with `colors`, RGBA per
/// corner from the position (red, green, blue = x, y, z scaled to [0, 1] over the bounding box,
/// alpha 1). No material. \pre mesh non-empty.
SurfaceAttributes box_projected_attributes(const Mesh& mesh, bool colors = false);

}  // namespace genusmap
