#include "saddle_pairing.h"

#include <algorithm>
#include <cassert>
#include <deque>
#include <numeric>

#include "disjoint_sets.h"

namespace genusmap {

namespace {

using detail::DisjointSets;

struct Adjacency {
  std::vector<Index> offset, arcs;
  std::span<const Index> of(Index node) const {
    return {arcs.data() + offset[node], arcs.data() + offset[node + 1]};
  }
};

Adjacency node_arcs(const ReebGraph& g) {
  Adjacency adj;
  adj.offset.assign(std::size_t(g.num_nodes()) + 1, 0);
  for (Index a = 0; a < g.num_arcs(); ++a) {
    ++adj.offset[g.arc_lower[a] + 1];
    ++adj.offset[g.arc_upper[a] + 1];
  }
  for (Index n = 0; n < g.num_nodes(); ++n) adj.offset[n + 1] += adj.offset[n];
  adj.arcs.resize(adj.offset.back());
  std::vector<Index> fill(adj.offset.begin(), adj.offset.end() - 1);
  for (Index a = 0; a < g.num_arcs(); ++a) {
    adj.arcs[fill[g.arc_lower[a]]++] = a;
    adj.arcs[fill[g.arc_upper[a]]++] = a;
  }
  return adj;
}

Index other_end(const ReebGraph& g, Index arc, Index node) {
  return g.arc_lower[arc] == node ? g.arc_upper[arc] : g.arc_lower[arc];
}

}  // namespace

std::vector<LoopPair> pair_saddles(const ReebGraph& g) {
  const Index n = g.num_nodes();
  const Adjacency adj = node_arcs(g);
  std::vector<LoopPair> pairs;
  for (Index top = 0; top < n; ++top) {
    std::vector<Index> down;  // tokens: one per down arc of the merge node
    for (Index arc : adj.of(top))
      if (g.arc_upper[arc] == top) down.push_back(arc);
    if (down.size() < 2) continue;

    // Sweep down from just below `top`, adding nodes and the arcs among added nodes; a node that
    // joins the classes of two tokens is the lowest point of the best cycle through them.
    DisjointSets sets(n);
    std::vector<char> added(n, 0);
    auto token_class = [&](std::size_t t) {
      const Index p = g.arc_lower[down[t]];
      return added[p] ? sets.find(p) : n + Index(t);
    };
    auto class_count = [&] {
      std::vector<Index> roots;
      for (std::size_t t = 0; t < down.size(); ++t) roots.push_back(token_class(t));
      std::sort(roots.begin(), roots.end());
      return std::size_t(std::unique(roots.begin(), roots.end()) - roots.begin());
    };
    for (Index x = top; x-- > 0 && class_count() > 1;) {
      // Classes touching x before it joins them: tokens sitting at x, and tokens in components
      // of x's added neighbours (below `top`).
      std::vector<std::pair<Index, std::size_t>> touched;  // (class root, a token of it)
      for (std::size_t t = 0; t < down.size(); ++t) {
        const Index p = g.arc_lower[down[t]];
        if (p == x)
          touched.emplace_back(n + Index(t), t);
        else if (added[p])
          touched.emplace_back(sets.find(p), t);
      }
      std::vector<Index> neighbour_roots;
      for (Index arc : adj.of(x)) {
        const Index y = other_end(g, arc, x);
        if (y < top && added[y]) neighbour_roots.push_back(sets.find(y));
      }
      std::vector<std::pair<Index, std::size_t>> joined;
      for (const auto& token : touched) {
        // Named copies, not a structured binding: clang 14 cannot use one inside the lambda below.
        const Index root = token.first;
        const std::size_t t = token.second;
        const Index p = g.arc_lower[down[t]];
        const bool at_x = p == x;
        const bool reached =
            std::find(neighbour_roots.begin(), neighbour_roots.end(), root) != neighbour_roots.end();
        if ((at_x || reached) &&
            std::none_of(joined.begin(), joined.end(), [&](const auto& j) { return j.first == root; }))
          joined.emplace_back(root, t);
      }
      // Branch from x up to the token's lower node inside its class, then the token's down arc.
      auto branch_to = [&](Index root, std::size_t t) {
        const Index target = g.arc_lower[down[t]];
        std::vector<Index> arcs;
        if (target != x) {
          std::vector<Index> via(n, kInvalid);
          std::vector<char> seen(n, 0);
          std::deque<Index> queue{x};
          seen[x] = 1;
          while (!queue.empty() && !seen[target]) {
            const Index u = queue.front();
            queue.pop_front();
            for (Index arc : adj.of(u)) {
              const Index w = other_end(g, arc, u);
              if (seen[w] || w >= top || !added[w] || sets.find(w) != root) continue;
              seen[w] = 1;
              via[w] = arc;
              queue.push_back(w);
            }
          }
          assert(seen[target]);
          for (Index w = target; w != x; w = other_end(g, via[w], w)) arcs.push_back(via[w]);
          std::reverse(arcs.begin(), arcs.end());
        }
        arcs.push_back(down[t]);
        return arcs;
      };
      for (std::size_t k = 1; k < joined.size(); ++k) {
        LoopPair pair;
        pair.split_node = x;
        pair.merge_node = top;
        pair.branch[0] = branch_to(joined[0].first, joined[0].second);
        pair.branch[1] = branch_to(joined[k].first, joined[k].second);
        pairs.push_back(std::move(pair));
      }
      added[x] = 1;
      for (Index arc : adj.of(x)) {
        const Index y = other_end(g, arc, x);
        if (y < top && added[y]) sets.unite(x, y);
      }
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const LoopPair& a, const LoopPair& b) {
    return std::pair(a.merge_node, a.split_node) < std::pair(b.merge_node, b.split_node);
  });
  return pairs;
}

std::vector<std::pair<Index, Index>> pair_saddles_by_matrix_reduction(const ReebGraph& g) {
  // Extended filtration of the graph (Cohen-Steiner, Edelsbrunner, Harer): the ascending lower-star
  // filtration (each node, then its arcs to lower nodes), then the cone point w, then descending
  // (each node v from the top: the cone edge w-v, then a cone triangle w-v-u for each arc v-u with
  // u above v). A loop is an ascending arc that closes a cycle, paired with the cone triangle that
  // kills it; the triangle's node is the split saddle, the arc's upper node the merge saddle.
  const Index n = g.num_nodes(), arcs = g.num_arcs();
  const Adjacency adj = node_arcs(g);
  std::vector<std::vector<Index>> columns;
  std::vector<Index> node_index(n), arc_index(arcs), cone_edge(n);
  std::vector<std::pair<int, Index>> what;  // 0 node, 1 arc, 2 cone point, 3 cone edge, 4 cone triangle
  for (Index v = 0; v < n; ++v) {
    node_index[v] = Index(columns.size());
    columns.push_back({});
    what.emplace_back(0, v);
    for (Index arc : adj.of(v))
      if (g.arc_upper[arc] == v) {
        arc_index[arc] = Index(columns.size());
        std::vector<Index> boundary = {node_index[g.arc_lower[arc]], node_index[v]};
        std::sort(boundary.begin(), boundary.end());
        columns.push_back(boundary);
        what.emplace_back(1, arc);
      }
  }
  const Index cone = Index(columns.size());
  columns.push_back({});
  what.emplace_back(2, 0);
  for (Index v = n; v-- > 0;) {
    cone_edge[v] = Index(columns.size());
    columns.push_back({node_index[v], cone});
    what.emplace_back(3, v);
    for (Index arc : adj.of(v))
      if (g.arc_lower[arc] == v) {
        std::vector<Index> boundary = {arc_index[arc], cone_edge[v], cone_edge[g.arc_upper[arc]]};
        std::sort(boundary.begin(), boundary.end());
        columns.push_back(boundary);
        what.emplace_back(4, v);
      }
  }
  std::vector<Index> column_with_low(columns.size(), kInvalid);
  std::vector<std::pair<Index, Index>> pairs;
  for (Index j = 0; j < columns.size(); ++j) {
    auto& col = columns[j];
    while (!col.empty() && column_with_low[col.back()] != kInvalid) {
      const auto& other = columns[column_with_low[col.back()]];
      std::vector<Index> sum;
      std::set_symmetric_difference(col.begin(), col.end(), other.begin(), other.end(),
                                    std::back_inserter(sum));
      col = std::move(sum);
    }
    if (col.empty()) continue;
    column_with_low[col.back()] = j;
    const auto [row_kind, row_item] = what[col.back()];
    if (row_kind == 1 && what[j].first == 4) pairs.emplace_back(what[j].second, g.arc_upper[row_item]);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace genusmap
