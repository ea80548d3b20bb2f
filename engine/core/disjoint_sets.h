#pragma once
/// Internal: union-find with path halving. A union keeps the smaller index as the root, so the
/// result depends only on the set of unions, never on their order or on thread scheduling.
#include <algorithm>
#include <numeric>
#include <vector>

#include "mesh.h"

namespace genusmap::detail {

class DisjointSets {
public:
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), Index{0}); }
  Index find(Index a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
  }
  /// Returns true when a and b were in different sets.
  bool unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent_[std::max(a, b)] = std::min(a, b);
    return true;
  }

private:
  std::vector<Index> parent_;
};

}  // namespace genusmap::detail
