#include "weld.h"

#include <algorithm>
#include <numeric>
#include <tuple>

#include <tbb/parallel_sort.h>

namespace genusmap {

namespace {

/// True when the faces around welded vertex v (given by its corners) form one fan: its link is a
/// single path or cycle. A weld that would pinch two sheets together (two distinct vertices of the
/// file that merely touch) fails this and is undone.
bool single_fan(Index v, std::span<const Index> corners, std::span<const Index> tri,
                std::span<const Index> representative) {
  std::vector<std::pair<Index, Index>> link;
  for (Index c : corners) {
    const Index a = representative[tri[Mesh::next(c)]], b = representative[tri[Mesh::prev(c)]];
    if (a == v || b == v) return false;  // the weld would collapse this face
    link.emplace_back(a, b);
  }
  std::vector<Index> ends;
  for (auto [a, b] : link) ends.insert(ends.end(), {a, b});
  std::sort(ends.begin(), ends.end());
  for (std::size_t i = 2; i < ends.size(); ++i)
    if (ends[i] == ends[i - 2]) return false;  // a link vertex shared by more than two faces
  // Connectivity of the link graph, by repeated relaxation (links are short).
  ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
  std::vector<Index> component(ends.size());
  std::iota(component.begin(), component.end(), Index{0});
  auto slot = [&](Index w) { return Index(std::lower_bound(ends.begin(), ends.end(), w) - ends.begin()); };
  for (bool changed = true; changed;) {
    changed = false;
    for (auto [a, b] : link) {
      Index& ca = component[slot(a)];
      Index& cb = component[slot(b)];
      if (ca != cb) {
        ca = cb = std::min(ca, cb);
        changed = true;
      }
    }
  }
  return std::all_of(component.begin(), component.end(), [&](Index c) { return c == component[0]; });
}

}  // namespace

Index weld_exact_duplicates(std::vector<double>& positions, std::vector<Index>& triangles,
                            bool keep_pinches) {
  const Index n = static_cast<Index>(positions.size() / 3);
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  const auto key = [&](Index i) {
    return std::make_tuple(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2], i);
  };
  // The index in the key makes the order total, so the parallel sort is deterministic.
  tbb::parallel_sort(order.begin(), order.end(), [&](Index a, Index b) { return key(a) < key(b); });

  std::vector<Index> representative(n);
  bool any_merged = false;
  for (Index k = 0; k < n; ++k) {
    const Index i = order[k];
    const bool same_as_previous = k > 0 && positions[3 * i] == positions[3 * order[k - 1]] &&
                                  positions[3 * i + 1] == positions[3 * order[k - 1] + 1] &&
                                  positions[3 * i + 2] == positions[3 * order[k - 1] + 2];
    representative[i] = same_as_previous ? representative[order[k - 1]] : i;
    any_merged = any_merged || same_as_previous;
  }

  if (any_merged && keep_pinches) {
    // Corners of merged vertices, grouped by their representative.
    std::vector<std::pair<Index, Index>> merged_corners;
    std::vector<char> merged(n, 0);
    for (Index i = 0; i < n; ++i)
      if (representative[i] != i) merged[representative[i]] = 1;
    for (Index c = 0; c < triangles.size(); ++c)
      if (merged[representative[triangles[c]]]) merged_corners.emplace_back(representative[triangles[c]], c);
    std::sort(merged_corners.begin(), merged_corners.end());
    std::vector<Index> undo;
    for (std::size_t s = 0; s < merged_corners.size();) {
      std::size_t e = s;
      std::vector<Index> corners;
      while (e < merged_corners.size() && merged_corners[e].first == merged_corners[s].first)
        corners.push_back(merged_corners[e++].second);
      if (!single_fan(merged_corners[s].first, corners, triangles, representative))
        undo.push_back(merged_corners[s].first);
      s = e;
    }
    std::sort(undo.begin(), undo.end());
    for (Index i = 0; i < n; ++i)
      if (std::binary_search(undo.begin(), undo.end(), representative[i])) representative[i] = i;
  }

  std::vector<Index> new_index(n, kInvalid);
  Index kept = 0;
  for (Index i = 0; i < n; ++i) {
    if (representative[i] != i) continue;
    new_index[i] = kept;
    for (int c = 0; c < 3; ++c) positions[3 * kept + c] = positions[3 * i + c];
    ++kept;
  }
  positions.resize(3 * std::size_t(kept));
  for (Index& v : triangles) v = new_index[representative[v]];
  return n - kept;
}

Index remove_unreferenced_vertices(std::vector<double>& positions, std::vector<Index>& triangles) {
  const Index n = static_cast<Index>(positions.size() / 3);
  std::vector<Index> new_index(n, kInvalid);
  for (Index v : triangles) new_index[v] = 0;
  Index kept = 0;
  for (Index v = 0; v < n; ++v) {
    if (new_index[v] == kInvalid) continue;
    new_index[v] = kept;
    for (int c = 0; c < 3; ++c) positions[3 * kept + c] = positions[3 * v + c];
    ++kept;
  }
  positions.resize(3 * std::size_t(kept));
  for (Index& v : triangles) v = new_index[v];
  return n - kept;
}

}  // namespace genusmap
