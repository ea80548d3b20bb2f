#pragma once
/// Procedural closed surfaces: the project's own default data and test fixtures.
#include "mesh.h"

namespace genusmap {

/// Icosphere of radius 1: 20 * 4^subdivisions faces.
Mesh make_sphere(int subdivisions);

/// Torus around the z axis, major radius R, minor radius r, nu x nv quads split in two:
/// exactly 2 * nu * nv faces. \pre nu >= 3, nv >= 3, R > r > 0.
Mesh make_torus(double R, double r, Index nu, Index nv);

/// A smooth closed orientable surface of the given genus (0..32) with about `faces` faces.
Mesh make_genus_surface(int genus, Index faces);

}  // namespace genusmap
