#pragma once
/// The morph (seed s.3 and s.6): every metamesh vertex moves on a straight line from its point on
/// the source (s = 0) to its point on the target (s = 1), and the surface is clipped where the
/// patch's variational implicit function psi is negative, so the source's extra tunnels close and
/// the target's open. Faces are cut along the zero level set (marching triangles), so hole rims
/// follow psi smoothly.
///
/// psi starts from the seed's constraints (implicit_morph.h) and is fitted: wherever its sign at
/// s = 0 or s = 1 disagrees with the scaffolds (negative inside a scaffold disk of that end's
/// input, positive on its surface, zero on its cut loops), a constraint with the wanted sign is
/// added there and psi solved again. At the two ends the cut loops are zero exactly, so the clip
/// runs along the loops' edge chains: the frame at s = 0, welded by position, is the source and the
/// frame at s = 1 is the target at the metamesh's resolution.
#include <array>
#include <vector>

#include "cross_parameterization.h"
#include "implicit_morph.h"
#include "metamesh_quality.h"

namespace genusmap {

struct MorphOptions {
  int frames = 30;  ///< keyframes at s = k / (frames - 1); at least 2
  ImplicitOptions implicit;
  int max_fit_rounds = 32;     ///< psi re-solves at most while fitting its end signs
  std::size_t fit_batch = 48;  ///< constraints added per patch and round at most
};

/// A point of a frame: metamesh vertex a (lambda = 0), or the point at lambda from a to b on the
/// metamesh edge a-b (a < b). Its position is linear in s on both ends' positions.
struct FramePoint {
  Index a = kInvalid, b = kInvalid;
  double lambda = 0;
  bool operator==(const FramePoint&) const = default;
};

/// Faces shown over a run of keyframes first..last: faces whole over that run, or (first == last)
/// the faces a keyframe cuts along psi's zero set.
struct FramePart {
  std::size_t first = 0, last = 0;
  std::vector<FramePoint> points;
  std::vector<Index> triangles;  ///< 3 per face into points
  std::vector<Index> face;       ///< per triangle: the metamesh face it comes from
};

struct Morph {
  std::vector<PatchImplicit> implicits;
  int fit_rounds = 0;  ///< re-solves while fitting
  std::size_t seed_constraints = 0, fitted_constraints = 0;
  std::size_t sign_mismatches =
      0;                         ///< check points still of the wrong sign after fitting (forced at the ends)
  std::vector<double> times;     ///< s of each keyframe
  std::vector<char> fixed_face;  ///< per metamesh face: whole at every keyframe
  std::vector<Index> fixed_faces;  ///< those faces, ascending
  std::vector<FramePart> parts;    ///< by (first, last); keyframe k shows the fixed faces and every
                                   ///< part with first <= k <= last
  struct Seconds {
    double fit = 0, frames = 0;
  } seconds;
};

/// \pre map from cross_parameterize (its metamesh carries both inputs' seams).
/// \throw TopologyError when a constraint system is singular.
Morph build_morph(const CrossParameterization& map, const MorphOptions& options = {});

/// Positions of frame points at s = 0 and s = 1.
Eigen::Vector3d point_at(const Metamesh& metamesh, const FramePoint& p, double s);

/// A whole keyframe as a triangle soup (fixed faces and the clipped part), welded by exact
/// position where that keeps every vertex manifold.
struct FrameSurface {
  std::vector<double> positions;  ///< 3 per vertex
  std::vector<Index> triangles;
};
FrameSurface frame_surface(const Morph& morph, const Metamesh& metamesh, std::size_t keyframe);

/// What a user checks about a morph: its first keyframe, welded, is the source; its last the
/// target; every keyframe is a surface without non-manifold edges. Both ends are also measured as
/// metamesh_quality.h measures a frame (folded area, sliver faces, coverage both ways), and
/// start_failures() / end_failures() of `start` and `end` say which limits they miss.
struct MorphChecks {
  int start_genus = -1, end_genus = -1;  ///< -1 when that keyframe is not a closed manifold surface
  bool start_closed = false, end_closed = false;
  double start_distance = 0;  ///< sampled Hausdorff distance to the source, both ways, of its diagonal
                              ///< (start.distance())
  double end_distance = 0;    ///< to the target, likewise (end.distance())
  std::size_t nonmanifold_edges = 0;  ///< summed over all keyframes
  std::size_t boundary_edges = 0;     ///< summed over the keyframes in between
  EndQuality start;                   ///< the first keyframe against the source
  EndQuality end;                     ///< the last keyframe against the target
};
/// The keyframes in between are validated while both ends are measured, side by side.
MorphChecks check_morph(const Morph& morph, const Metamesh& metamesh, const Mesh& source, const Mesh& target);

/// Unit vertex normals of the metamesh at s = 0 and s = 1 (3 per vertex each): area-weighted over
/// the faces on that end's surface (off its scaffold), summed over seam twins so that a welded
/// loop is smooth; a vertex with no such face gets the normal of all its faces.
std::array<std::vector<double>, 2> end_normals(const Metamesh& metamesh);

}  // namespace genusmap
