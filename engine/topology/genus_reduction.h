#pragma once
/// Genus reduction (seed s.5): cut along Jacobi loops, close each of the two holes a cut makes with
/// a scaffold patch, and record which part of the result is scaffold. An open input's own boundary
/// loops are closed the same way before the loop search (close_holes): hole disks, scaffold patches
/// of one side each.
#include <span>
#include <vector>

#include "mesh.h"

namespace genusmap {

/// One scaffold patch: a disk of concentric rings closing one side of a cut loop.
struct ScaffoldPatch {
  Index loop = kInvalid;    ///< index of the loop in the input list; kInvalid for a hole disk
  Index side = 0;           ///< 0: faces left of the loop kept the original vertices; 1: the copies
  Index centre = kInvalid;  ///< the centre vertex (the negative constraint of the implicit morph)
  Index first_face = 0;     ///< the patch's faces are first_face .. first_face + face_count - 1
  Index face_count = 0;
  std::vector<Index> boundary;  ///< the cut loop's vertices on this side, in boundary order: the input's
                                ///< faces hold boundary[j] -> boundary[j + 1], the patch the reverse
                                ///< (as cut: a landmark loop's copies are later refined along their
                                ///< base sides, which then hold the full list)
  bool landmark = false;        ///< a landmark tunnel's disk: a base patch of its own, kept open (never
                                ///< shown, never closed by the morph)
  Index hole = kInvalid;        ///< a hole disk: the index of the input's boundary loop it closes
                                ///< (close_holes()); it has no twin, and is never shown while its
                                ///< mesh is the one on screen
};

/// One boundary loop of an open input closed by a disk built as a scaffold patch is.
struct HoleDisk {
  std::vector<Index> boundary;  ///< the loop in boundary order: the input's faces hold
                                ///< boundary[j] -> boundary[j + 1], the disk the reverse
  Index centre = kInvalid;      ///< the disk's centre vertex
  Index first_face = 0;         ///< the disk's faces: first_face .. first_face + face_count - 1
  Index face_count = 0;
  double length = 0;  ///< of the boundary loop
};

struct ClosedHoles {
  Mesh mesh;                    ///< closed, manifold; corner table built
  std::vector<HoleDisk> holes;  ///< numbered as validate_mesh() (and `genusmap info`) number the input's
                                ///< boundary loops: by their first boundary edge in face order
  Index input_vertices = 0, input_faces = 0;  ///< the input's vertices and faces come first, unchanged
  std::vector<char> hole_face;                ///< #F of mesh: 1 for the disks' faces
};

/// Every boundary loop of `mesh` closed by a disk of concentric rings with interior positions from
/// the same Laplace solve as a scaffold patch (see reduce_genus()). The input's vertices and faces
/// keep their indices and positions; each disk's interior vertices and faces follow, disk by disk.
/// A closed mesh comes back as it is, with no hole. Deterministic whatever the number of threads.
/// \pre corner table built, manifold.
ClosedHoles close_holes(const Mesh& mesh);

struct GenusReduction {
  Mesh mesh;                           ///< closed, manifold, genus g - k; corner table built
  std::vector<ScaffoldPatch> patches;  ///< 2 per loop: patches[2i] and patches[2i+1] close loop i;
                                       ///< then one per hole disk
  std::vector<char> scaffold_face;     ///< #F of `mesh`: 1 for scaffold faces
  std::vector<char> scaffold_vertex;   ///< #V of `mesh`: 1 for interior scaffold vertices
  std::vector<Index> original_vertex;  ///< #V of `mesh`: the input vertex it copies, or kInvalid (scaffold)
};

/// loops: simple closed edge paths of `mesh` (vertex lists, v0 -> v1 -> ... -> v0), pairwise
/// vertex-disjoint and together non-separating. Input vertex positions are kept exactly.
///
/// Scaffold: a loop of n vertices gets R = max(1, round(n / 2 pi)) rings, the loop itself and
/// then rings of about n (R - r) / R vertices, closed by the centre: about n^2 / (2 pi) faces
/// (a fan for n < 10). Interior positions solve a sparse Laplace equation with the loop fixed
/// and positive weights (the cotangent weights of the rings laid out on the unit disk, floored),
/// so a patch stays in its loop's convex hull, and for a round loop no angle is below 28
/// degrees. The two patches of a loop coincide: same interior positions, opposite orientation.
///
/// Layout of the result: vertices 0..#V-1 are the input's; then the copies of each loop in turn,
/// in loop order; then each patch's interior vertices, ring by ring inward, its centre last. Faces
/// 0..#F-1 are the input's (same order; those right of a loop refer to the copies), then each
/// patch's faces in patch order. patches[2i].boundary is loops[i] as given; patches[2i+1].boundary
/// is the copies of loops[i][0], loops[i][n-1], ..., loops[i][1]. Deterministic whatever the
/// number of threads.
/// Hole disks (`holes`, on `mesh`: faces, rims and centres of close_holes(), still valid after the
/// loop search when its paths avoided the disks) become scaffold patches too, after the loops'
/// 2 k: one patch each (side 0, `hole` its index), their faces scaffold, their interior vertices
/// scaffold vertices.
/// \pre corner table built. \throw TopologyError when the mesh has a boundary edge, a loop is not
/// a simple closed edge path, two loops share a vertex, a loop touches a hole disk, or cutting the
/// loops separates the mesh (the message names the first loop whose cut, after those before it,
/// splits it).
GenusReduction reduce_genus(const Mesh& mesh, std::span<const std::vector<Index>> loops,
                            std::span<const HoleDisk> holes = {});

}  // namespace genusmap
