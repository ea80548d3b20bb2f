#include "reeb_graph.h"

#include <algorithm>
#include <cassert>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "disjoint_sets.h"

namespace genusmap {

namespace {

using detail::DisjointSets;

/// Number of components of the lower link of v (0 for a minimum); `full` when the link is all lower.
Index lower_link_components(const Mesh& mesh, std::span<const Index> rank, Index v, bool& full) {
  const Index start = mesh.vertex_corner(v);
  Index components = 0, lower = 0, size = 0;
  bool previous_lower = false, first_lower = false;
  Index c = start;
  do {
    const bool is_lower = rank[mesh.vertex(Mesh::next(c))] < rank[v];
    if (size == 0) first_lower = is_lower;
    if (is_lower && (size == 0 || !previous_lower)) ++components;
    lower += is_lower;
    previous_lower = is_lower;
    ++size;
    c = mesh.swing_next(c);
  } while (c != start && c != kInvalid);
  // The link is a cycle: a lower run that wraps around was counted twice.
  if (components > 1 && first_lower && previous_lower) --components;
  full = lower == size;
  return components;
}

}  // namespace

Index ReebGraph::down_degree(Index node) const {
  return static_cast<Index>(std::count(arc_upper.begin(), arc_upper.end(), node));
}
Index ReebGraph::up_degree(Index node) const {
  return static_cast<Index>(std::count(arc_lower.begin(), arc_lower.end(), node));
}

std::vector<Index> critical_vertices(const Mesh& mesh, std::span<const Index> rank) {
  assert(mesh.has_corner_table());
  const Index nv = mesh.num_vertices();
  std::vector<char> critical(nv, 0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nv, 2048), [&](const tbb::blocked_range<Index>& r) {
    for (Index v = r.begin(); v != r.end(); ++v) {
      if (mesh.vertex_corner(v) == kInvalid) continue;
      bool full = false;
      const Index components = lower_link_components(mesh, rank, v, full);
      critical[v] = components != 1 || full;
    }
  });
  std::vector<Index> out;
  for (Index v = 0; v < nv; ++v)
    if (critical[v]) out.push_back(v);
  std::sort(out.begin(), out.end(), [&](Index a, Index b) { return rank[a] < rank[b]; });
  return out;
}

ReebGraph build_reeb_graph(const Mesh& mesh, std::span<const Index> rank) {
  assert(mesh.has_corner_table());
  ReebGraph graph;
  graph.node_vertex = critical_vertices(mesh, rank);
  const Index m = graph.num_nodes();
  assert(m >= 2);
  for (Index v : graph.node_vertex) graph.node_rank.push_back(rank[v]);
  const auto& levels = graph.node_rank;  // sorted critical ranks c_0 < ... < c_{m-1}

  // Band b is the open rank interval (c_b, c_{b+1}). An element spanning ranks (lo, hi) meets
  // bands first_band(lo) .. last_band(hi).
  auto first_band = [&](Index lo) {
    return Index(std::upper_bound(levels.begin(), levels.end(), lo) - levels.begin()) - 1;
  };
  auto last_band = [&](Index hi) {
    return Index(std::lower_bound(levels.begin(), levels.end(), hi) - levels.begin()) - 1;
  };

  const Index nf = mesh.num_faces();
  const auto tri = mesh.triangles();
  std::vector<Index> face_first_band(nf), piece_offset(std::size_t(nf) + 1, 0);
  tbb::parallel_for(tbb::blocked_range<Index>(0, nf, 4096), [&](const tbb::blocked_range<Index>& r) {
    for (Index f = r.begin(); f != r.end(); ++f) {
      const Index r0 = rank[tri[3 * f]], r1 = rank[tri[3 * f + 1]], r2 = rank[tri[3 * f + 2]];
      const Index lo = std::min({r0, r1, r2}), hi = std::max({r0, r1, r2});
      face_first_band[f] = first_band(lo);
      piece_offset[f + 1] = last_band(hi) - face_first_band[f] + 1;
    }
  });
  for (Index f = 0; f < nf; ++f) piece_offset[f + 1] += piece_offset[f];
  const Index pieces = piece_offset[nf];
  auto piece = [&](Index f, Index band) { return piece_offset[f] + (band - face_first_band[f]); };

  // Level-set points: every (edge, interior critical level) crossing, plus one per critical vertex.
  // Edges are named by their smaller corner.
  const Index nc = mesh.num_corners();
  std::vector<Index> crossing_offset(std::size_t(nc) + 1, 0);
  for (Index c = 0; c < nc; ++c) {
    const Index o = mesh.opposite(c);
    if (o < c) continue;
    const Index ra = rank[mesh.vertex(Mesh::next(c))], rb = rank[mesh.vertex(Mesh::prev(c))];
    const Index lo = std::min(ra, rb), hi = std::max(ra, rb);
    crossing_offset[c + 1] = last_band(hi) - first_band(lo);  // levels strictly inside (lo, hi)
  }
  for (Index c = 0; c < nc; ++c) crossing_offset[c + 1] += crossing_offset[c];
  const Index crossings = crossing_offset[nc];
  auto edge_of = [&](Index c) { return std::min(c, mesh.opposite(c)); };
  // Crossing of edge (corner e) at level j: levels first_band(lo)+1 .. last_band(hi).
  auto crossing = [&](Index e, Index level) {
    const Index ra = rank[mesh.vertex(Mesh::next(e))], rb = rank[mesh.vertex(Mesh::prev(e))];
    return crossing_offset[e] + (level - first_band(std::min(ra, rb)) - 1);
  };
  auto level_vertex = [&](Index level) { return crossings + level; };

  DisjointSets level_sets(std::size_t(crossings) + m);
  DisjointSets piece_sets(pieces);
  for (Index f = 0; f < nf; ++f) {
    // The face's corners by increasing rank.
    Index k[3] = {3 * f, 3 * f + 1, 3 * f + 2};
    std::sort(k, k + 3, [&](Index a, Index b) { return rank[tri[a]] < rank[tri[b]]; });
    const Index r0 = rank[tri[k[0]]], r1 = rank[tri[k[1]]], r2 = rank[tri[k[2]]];
    // Edges by their end corners: the edge between corners x and y is opposite the third corner.
    auto edge_between = [&](Index x, Index y) { return edge_of(3 * f + (3 - x % 3 - y % 3)); };
    const Index long_edge = edge_between(k[0], k[2]);
    for (Index level = first_band(r0) + 1; level <= last_band(r2); ++level) {
      const Index c = levels[level];
      Index other;
      if (c < r1)
        other = crossing(edge_between(k[0], k[1]), level);
      else if (c > r1)
        other = crossing(edge_between(k[1], k[2]), level);
      else
        other = level_vertex(level);  // the middle vertex is this level's critical vertex
      level_sets.unite(crossing(long_edge, level), other);
    }
    // Pieces of neighbouring faces in the bands their shared edge meets.
    for (Index corner = 3 * f; corner < 3 * f + 3; ++corner) {
      const Index o = mesh.opposite(corner);
      if (o < corner) continue;
      const Index ra = rank[mesh.vertex(Mesh::next(corner))], rb = rank[mesh.vertex(Mesh::prev(corner))];
      const Index g = Mesh::face(o);
      for (Index band = first_band(std::min(ra, rb)); band <= last_band(std::max(ra, rb)); ++band)
        piece_sets.unite(piece(f, band), piece(g, band));
    }
  }
  // Continuations: a crossing away from the critical vertex's component joins the pieces below and
  // above it into one arc.
  for (Index e = 0; e < nc; ++e) {
    if (crossing_offset[e + 1] == crossing_offset[e]) continue;
    const Index ra = rank[mesh.vertex(Mesh::next(e))], rb = rank[mesh.vertex(Mesh::prev(e))];
    const Index f = Mesh::face(e);
    for (Index level = first_band(std::min(ra, rb)) + 1; level <= last_band(std::max(ra, rb)); ++level)
      if (level_sets.find(crossing(e, level)) != level_sets.find(level_vertex(level)))
        piece_sets.unite(piece(f, level - 1), piece(f, level));
  }

  // Arcs, numbered in order of first appearance (face order, then band order).
  std::vector<Index> arc_of_root(pieces, kInvalid);
  std::vector<Index> lowest_band, highest_band;
  graph.face_arc_offset.assign(std::size_t(nf) + 1, 0);
  for (Index f = 0; f < nf; ++f) {
    for (Index p = piece_offset[f]; p < piece_offset[f + 1]; ++p) {
      const Index band = face_first_band[f] + (p - piece_offset[f]);
      const Index root = piece_sets.find(p);
      if (arc_of_root[root] == kInvalid) {
        arc_of_root[root] = static_cast<Index>(lowest_band.size());
        lowest_band.push_back(band);
        highest_band.push_back(band);
      }
      const Index arc = arc_of_root[root];
      lowest_band[arc] = std::min(lowest_band[arc], band);
      highest_band[arc] = std::max(highest_band[arc], band);
      if (graph.face_arcs.size() == graph.face_arc_offset[f] || graph.face_arcs.back() != arc) {
        // Arcs of one face are few; keep each once.
        const auto begin = graph.face_arcs.begin() + graph.face_arc_offset[f];
        if (std::find(begin, graph.face_arcs.end(), arc) == graph.face_arcs.end())
          graph.face_arcs.push_back(arc);
      }
    }
    graph.face_arc_offset[f + 1] = static_cast<Index>(graph.face_arcs.size());
  }
  for (std::size_t a = 0; a < lowest_band.size(); ++a) {
    graph.arc_lower.push_back(lowest_band[a]);
    graph.arc_upper.push_back(highest_band[a] + 1);
  }
  return graph;
}

}  // namespace genusmap
