#pragma once
/// Exact geometric predicates on doubles (Shewchuk, "Adaptive precision floating-point arithmetic
/// and fast robust geometric predicates", 1997): the orientation of three planar points, exact, and
/// with ties broken by Simulation of Simplicity (Edelsbrunner-Muecke). The Jacobi set of the
/// constrained silhouette (seed s.5) and the metamesh's point location decide with them.
#include "mesh.h"

namespace genusmap {

/// Sign of the orientation of points (a, b, c): +1 counter-clockwise, -1 clockwise, 0 exactly
/// collinear. Exact under the same conditions as orient2d_sos.
int orient2d_exact(const double* a, const double* b, const double* c);

/// Sign of the orientation of screen points (a, b, c): +1 counter-clockwise, -1 clockwise, never 0.
/// Exact for any doubles (the determinant is evaluated with error-free transformations) whose
/// pairwise products neither overflow nor underflow (magnitudes within 2^+-480, or zero); an exactly
/// collinear triple is decided by Simulation of Simplicity on the vertex indices ia, ib, ic (which
/// must be distinct), so the answer is consistent for every permutation of the three points.
/// a, b, c point at (x, y) pairs. Point v is perturbed by x_v >> y_v >> x_w >> y_w for v < w.
int orient2d_sos(const double* a, Index ia, const double* b, Index ib, const double* c, Index ic);

}  // namespace genusmap
