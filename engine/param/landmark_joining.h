#pragma once
/// What landmark vertices and landmark tunnels share (seed s.5, "Base Partitioning"; see
/// landmarks.h): a base corner inside a patch is joined to the layout by two new sides, traced as
/// face paths through the patch and refined into edge paths, which split the patch in two; and a
/// choice of corners is tried on copies of both meshes, kept only when the two layouts still agree.
#include <array>
#include <cstddef>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "landmarks.h"
#include "mesh.h"
#include "parameterized_mesh.h"

namespace genusmap::detail {

/// The length of a path that cannot be traced.
constexpr double kUnreachable = std::numeric_limits<double>::infinity();

/// "landmark k", as messages name landmark k (numbered from 0 in the order given).
std::string landmark_name(std::size_t k);

/// The faces around vertex v, in swing order (empty for an isolated vertex).
std::vector<Index> faces_around(const Mesh& mesh, Index v);

/// One mesh of the pair while landmarks are inserted.
struct Layout {
  ParameterizedMesh* m;
  const char* role;  // "source" / "target"

  const Mesh& mesh() const { return m->reduction.mesh; }
  BasePartition& partition() const { return m->partition; }
  bool usable(Index f, Index patch) const {
    return m->partition.face_patch[f] == patch && !m->reduction.scaffold_face[f];
  }
};

/// Where a path may go: faces of `patch` off every scaffold, minus `blocked` faces, never across
/// the edge `blocked_edge`.
struct Region {
  const Layout& layout;
  Index patch;
  const std::vector<char>* blocked = nullptr;
  std::pair<Index, Index> blocked_edge{kInvalid, kInvalid};

  bool open(Index f) const { return layout.usable(f, patch) && !(blocked && (*blocked)[f]); }
  bool crossable(Index c) const {
    const Mesh& mesh = layout.mesh();
    const Index o = mesh.opposite(c);
    if (o == kInvalid || !open(Mesh::face(o))) return false;
    const Index u = mesh.vertex(Mesh::next(c)), w = mesh.vertex(Mesh::prev(c));
    return !((u == blocked_edge.first && w == blocked_edge.second) ||
             (u == blocked_edge.second && w == blocked_edge.first));
  }
  std::vector<Index> open_faces_around(Index v) const {
    std::vector<Index> out;
    for (Index f : faces_around(layout.mesh(), v))
      if (open(f)) out.push_back(f);
    return out;
  }
};

/// Centroid-to-centroid distance from the faces around `from` to every corner of the patch (the
/// nearest of its open faces); the ranking of corner choices.
std::vector<double> corner_distances(const Region& region, Index from, const std::vector<Index>& corners);

/// Appends side `from` -> `to` along an edge path (parameters by arc length) and records its inner
/// vertices in the per-vertex tables.
void add_side(const Mesh& mesh, BasePartition& partition, Index from, Index to,
              const std::vector<Index>& path);

/// Joins the layout across `patch`: a new side from1 -> corner a and a new side from2 -> corner b,
/// traced through the patch (the second avoiding the first), after which the patch is split in two
/// (the half left of the side towards a keeps the index). from1 and from2 are the vertices of base
/// corners corner1 and corner2 (the same vertex for a landmark vertex; a hole's two corners for a
/// landmark tunnel). False when the paths cannot be traced or do not split the patch.
bool join(const Layout& layout, Index patch, Index from1, Index corner1, Index a, Index from2, Index corner2,
          Index b);

/// With the constrained silhouette, both vertices of a pair must lie in the same region.
/// \throw LandmarkError naming the first pair that does not.
void check_regions(const std::array<Layout, 2>& layouts, std::span<const LandmarkPair> pairs);

/// Tries a choice on copies of both meshes, the two side by side, so that a discarded choice
/// leaves both meshes as they were. `change(copy, side)` applies it to the copy of mesh `side`
/// (0: source, 1: target) and says whether it succeeded there; `consistent(trial)`, asked only
/// when it succeeded on both, says whether the two copies still agree. An accepted choice moves the
/// copies into the meshes. Returns whether it was accepted.
bool try_on_copies(const std::array<Layout, 2>& layouts,
                   const std::function<bool(const Layout&, std::size_t)>& change,
                   const std::function<bool(const std::array<Layout, 2>&)>& consistent);

}  // namespace genusmap::detail
