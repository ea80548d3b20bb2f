#include "sparse_cholesky.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cassert>
#include <cstddef>
#include <utility>

namespace genusmap::numeric {

namespace {

/// Parts this small are not split further: one dense front, numbered in BFS order (a band).
constexpr std::size_t kDissectionLeaf = 32;

class NestedDissection {
public:
  /// A graph as CSR without self loops.
  NestedDissection(std::span<const int> start, std::span<const int> neighbour)
      : start_(start), neighbour_(neighbour), part_(start.size() - 1, 0), level_(start.size() - 1, -1) {}

  DissectionTree run() && {
    const Index n = Index(part_.size());
    std::vector<Index> all(n);
    for (Index v = 0; v < n; ++v) all[v] = v;
    tree_.order.reserve(n);
    dissect(std::move(all), 0);
    return std::move(tree_);
  }

private:
  /// BFS from `root` inside part `id`: queue_ in visiting order, level_ set for those vertices
  /// (reset_levels() clears them). Returns the number of levels.
  int bfs(Index root, int id) {
    queue_.clear();
    queue_.push_back(root);
    level_[root] = 0;
    for (std::size_t head = 0; head < queue_.size(); ++head) {
      const Index v = queue_[head];
      for (int e = start_[v]; e < start_[v + 1]; ++e) {
        const Index w = Index(neighbour_[e]);
        if (part_[w] == id && level_[w] < 0) {
          level_[w] = level_[v] + 1;
          queue_.push_back(w);
        }
      }
    }
    return level_[queue_.back()] + 1;
  }
  void reset_levels() {
    for (const Index v : queue_) level_[v] = -1;
  }
  int fresh_part(std::span<const Index> vertices) {
    const int id = next_id_++;
    for (const Index v : vertices) part_[v] = id;
    return id;
  }
  int make_node(std::span<const Index> vertices) {
    DissectionTree::Node node;
    node.begin = int(tree_.order.size());
    tree_.order.insert(tree_.order.end(), vertices.begin(), vertices.end());
    node.end = int(tree_.order.size());
    tree_.nodes.push_back(node);
    return int(tree_.nodes.size() - 1);
  }

  /// Numbers `vertices` (all in part id); returns the roots of the subtrees it made.
  std::vector<int> dissect(std::vector<Index> vertices, int id) {
    if (vertices.empty()) return {};
    if (vertices.size() <= kDissectionLeaf) return {make_node(vertices)};
    bfs(vertices.front(), id);
    if (queue_.size() < vertices.size()) {
      // Disconnected: split into all components at once (no chain of recursions).
      std::vector<std::vector<Index>> components{queue_};
      std::vector<Index> reached = queue_;
      for (const Index v : vertices)
        if (level_[v] < 0) {
          bfs(v, id);
          components.push_back(queue_);
          reached.insert(reached.end(), queue_.begin(), queue_.end());
        }
      for (const Index v : reached) level_[v] = -1;
      std::vector<int> roots;
      for (auto& component : components) {
        const int sub = fresh_part(component);
        for (const int r : dissect(std::move(component), sub)) roots.push_back(r);
      }
      return roots;
    }
    // Two sweeps: the last vertex reached from anywhere is nearly peripheral.
    const Index far = queue_.back();
    reset_levels();
    const int levels = bfs(far, id);
    // The smallest level with between 35% and 65% of the part before it, else the level holding
    // the middle vertex.
    std::vector<std::size_t> count(levels, 0);
    for (const Index v : queue_) ++count[level_[v]];
    int separator = -1, median = 0;
    std::size_t before = 0;
    for (int l = 0; l < levels; ++l) {
      const double share = double(before) / double(vertices.size());
      if (share >= 0.35 && share <= 0.65 && (separator < 0 || count[l] < count[separator])) separator = l;
      if (2 * before <= vertices.size()) median = l;
      before += count[l];
    }
    if (separator < 0) separator = median;
    assert(separator > 0);  // level 0 is the root alone, and the part has more than one vertex
    std::vector<Index> below, above, middle;
    for (const Index v : queue_) {
      const int l = level_[v];
      (l < separator ? below : l > separator ? above : middle).push_back(v);
    }
    reset_levels();
    const int a = fresh_part(below), b = fresh_part(above);
    fresh_part(middle);
    std::vector<int> children = dissect(std::move(below), a);
    for (const int r : dissect(std::move(above), b)) children.push_back(r);
    const int node = make_node(middle);
    for (const int child : children) tree_.nodes[child].parent = node;
    return {node};
  }

  std::span<const int> start_, neighbour_;
  std::vector<int> part_;   // part id of each vertex
  std::vector<int> level_;  // BFS level inside the current part, -1 outside
  std::vector<Index> queue_;
  DissectionTree tree_;
  int next_id_ = 1;
};

}  // namespace

DissectionTree nested_dissection(std::span<const int> start, std::span<const int> neighbour) {
  return NestedDissection(start, neighbour).run();
}

bool MultifrontalCholesky::factorize(const SparseRows& a, const DissectionTree& tree) {
  const int m = int(a.row_start.size() - 1);
  tree_ = &tree;
  const std::size_t count = tree.nodes.size();
  coupled_.assign(count, {});
  panel_.assign(count, {});
  std::vector<int> children(count, 0);
  for (const auto& node : tree.nodes)
    if (node.parent >= 0) ++children[node.parent];
  std::vector<int> front_index(m, -1);
  std::vector<Eigen::MatrixXd> updates;  // Schur complements waiting for their parent (a stack)
  std::vector<std::vector<int>> update_rows;
  for (std::size_t n = 0; n < count; ++n) {
    const auto& node = tree.nodes[n];
    const int s = node.end - node.begin;
    // B: positions after the node coupled to its rows or to its children's fronts.
    std::vector<int>& coupled = coupled_[n];
    for (int r = node.begin; r < node.end; ++r)
      for (int e = a.row_start[r]; e < a.row_start[r + 1]; ++e)
        if (a.column[e] >= node.end) coupled.push_back(a.column[e]);
    const std::size_t first_child = updates.size() - children[n];
    for (std::size_t c = first_child; c < updates.size(); ++c)
      for (const int row : update_rows[c])
        if (row >= node.end) coupled.push_back(row);
    std::sort(coupled.begin(), coupled.end());
    coupled.erase(std::unique(coupled.begin(), coupled.end()), coupled.end());
    const int b = int(coupled.size());
    for (int i = 0; i < s; ++i) front_index[node.begin + i] = i;
    for (int i = 0; i < b; ++i) front_index[coupled[i]] = s + i;

    // Lower triangle of the front: the node's rows of A, then the children's updates.
    Eigen::MatrixXd front = Eigen::MatrixXd::Zero(s + b, s + b);
    for (int r = node.begin; r < node.end; ++r)
      for (int e = a.row_start[r]; e < a.row_start[r + 1]; ++e)
        if (a.column[e] >= r) front(front_index[a.column[e]], r - node.begin) += a.value[e];
    for (std::size_t c = first_child; c < updates.size(); ++c) {
      const std::vector<int>& rows = update_rows[c];
      assert(std::all_of(rows.begin(), rows.end(), [&](int row) { return front_index[row] >= 0; }));
      const Eigen::MatrixXd& update = updates[c];
      for (std::size_t j = 0; j < rows.size(); ++j) {
        const int fj = front_index[rows[j]];
        for (std::size_t i = j; i < rows.size(); ++i) front(front_index[rows[i]], fj) += update(i, j);
      }
    }
    updates.resize(first_child);
    update_rows.resize(first_child);

    auto f11 = front.topLeftCorner(s, s);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(f11);
    if (llt.info() != Eigen::Success) return false;
    auto f21 = front.bottomLeftCorner(b, s);
    f11.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(f21);
    if (node.parent >= 0) {  // pushed even when empty: the parent pops one per child
      Eigen::MatrixXd schur = front.bottomRightCorner(b, b);
      schur.selfadjointView<Eigen::Lower>().rankUpdate(f21, -1.0);
      updates.push_back(std::move(schur));
      update_rows.push_back(coupled);
    }
    panel_[n] = front.leftCols(s);
    for (int i = node.begin; i < node.end; ++i) front_index[i] = -1;
    for (const int row : coupled) front_index[row] = -1;
  }
  return true;
}

void MultifrontalCholesky::solve(Eigen::MatrixX2d& x) const {
  const DissectionTree& tree = *tree_;
  Eigen::MatrixX2d coupled;
  for (std::size_t n = 0; n < tree.nodes.size(); ++n) {  // L y = b
    const auto& node = tree.nodes[n];
    const int s = node.end - node.begin;
    const Eigen::MatrixXd& panel = panel_[n];
    auto own = x.middleRows(node.begin, s);
    panel.topRows(s).triangularView<Eigen::Lower>().solveInPlace(own);
    if (coupled_[n].empty()) continue;
    coupled.noalias() = panel.bottomRows(panel.rows() - s) * own;
    for (std::size_t i = 0; i < coupled_[n].size(); ++i) x.row(coupled_[n][i]) -= coupled.row(i);
  }
  for (std::size_t n = tree.nodes.size(); n-- > 0;) {  // L^T x = y
    const auto& node = tree.nodes[n];
    const int s = node.end - node.begin;
    const Eigen::MatrixXd& panel = panel_[n];
    auto own = x.middleRows(node.begin, s);
    if (!coupled_[n].empty()) {
      coupled.resize(Eigen::Index(coupled_[n].size()), 2);
      for (std::size_t i = 0; i < coupled_[n].size(); ++i) coupled.row(i) = x.row(coupled_[n][i]);
      own.noalias() -= panel.bottomRows(panel.rows() - s).transpose() * coupled;
    }
    panel.topRows(s).triangularView<Eigen::Lower>().transpose().solveInPlace(own);
  }
}

}  // namespace genusmap::numeric
