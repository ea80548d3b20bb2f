#include "patch_embedding.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Cholesky>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include "cotangent.h"
#include "errors.h"

namespace genusmap {

namespace {

/// Floor of a mean-value weight as a fraction of the mean weight of its row. Mean-value weights
/// are positive on every non-degenerate triangle; the floor only catches zero-area triangles
/// (and a zero-length edge), whose weights would be 0 or not finite.
constexpr double kMeanValueWeightFloor = 1e-6;

/// Largest accepted residual |A x - b| of a solve, relative to max(|b|, |diag(A)| |x|).
constexpr double kMaxRelativeResidual = 1e-9;

std::string patch_name(std::size_t p) { return "patch " + std::to_string(p); }

bool is_interior(const BasePartition& partition, Index v) {
  return partition.vertex_corner[v] == kInvalid && partition.vertex_side[v] == kInvalid;
}

/// The domain point of corner or side vertex v on the boundary of `patch`, or nothing when v is
/// not on it. A linear search over the patch's n corners or sides: n is small, and a vertex of a
/// side the patch traverses twice could not be placed anyway (such a patch is not a disk).
std::optional<Eigen::Vector2d> boundary_uv(const BasePartition& partition, const BasePatch& patch, Index v) {
  const std::size_t n = patch.corners.size();
  if (const Index corner = partition.vertex_corner[v]; corner != kInvalid) {
    for (std::size_t k = 0; k < n; ++k)
      if (patch.corners[k] == corner) return patch_boundary_point(n, k, 0.0);
    return std::nullopt;
  }
  if (const Index side = partition.vertex_side[v]; side != kInvalid) {
    for (std::size_t k = 0; k < n; ++k)
      if (patch.sides[k] == side) {
        const double param = partition.vertex_param[v];
        return patch_boundary_point(n, k, patch.side_forward[k] ? param : 1 - param);
      }
  }
  return std::nullopt;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// ---- Sparse Cholesky ----------------------------------------------------------------------
//
// Eigen's SimplicialLDLT takes about 90 ms to factorise one 20k-vertex patch (its up-looking
// algorithm works entry by entry); the multifrontal method below does the same elimination in
// dense blocks (Eigen's dense LLT, triangular solves and rank updates) in about a fifth of that.
// The ordering is nested dissection by breadth-first level structures (George 1973): a patch's
// interior is a planar graph, so the middle level of a BFS from a pseudo-peripheral vertex is a
// short separator, about the square root of the part's size on a well-shaped mesh. Its separator
// tree is the assembly tree. Everything is sequential inside a patch and deterministic.

/// Parts this small are not split further: one dense front, numbered in BFS order (a band).
constexpr std::size_t kDissectionLeaf = 32;

struct DissectionTree {
  std::vector<Index> order;  ///< order[k]: the vertex eliminated k-th
  struct Node {
    int begin = 0, end = 0;  ///< the positions the node eliminates (its separator or leaf part)
    int parent = -1;
  };
  std::vector<Node> nodes;  ///< in postorder: children before their parent
};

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

/// One Tutte system: rows of the interior vertices (CSR, columns sorted) and the fixed boundary's
/// contribution to the right-hand side.
struct TutteSystem {
  std::vector<int> row_start{0};
  std::vector<int> column;
  std::vector<double> value;
  Eigen::MatrixX2d rhs;
};

/// A = L L^T by fronts along the dissection tree. Node N eliminates its positions S (contiguous)
/// from the front S + B, B the later positions coupled to N's subtree; its children's Schur
/// complements are added into the front (extend-add) before the dense partial factorisation.
class MultifrontalCholesky {
public:
  /// \pre `a` symmetric positive definite, numbered in `tree`'s order.
  bool factorize(const TutteSystem& a, const DissectionTree& tree) {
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

  /// x = A^-1 b for both columns, in place.
  void solve(Eigen::MatrixX2d& x) const {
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

private:
  const DissectionTree* tree_ = nullptr;
  std::vector<std::vector<int>> coupled_;  // B of each node, ascending
  std::vector<Eigen::MatrixXd> panel_;     // (s + b) x s: L's columns of the node
};

/// Everything one patch needs while it is embedded; one per task, so patches never share state
/// except the per-vertex and per-corner arrays, where each writes only its own entries.
class PatchEmbedder {
public:
  PatchEmbedder(const Mesh& mesh, const BasePartition& partition, std::size_t p, std::span<Index> local,
                std::span<double> corner_value)
      : mesh_(mesh),
        partition_(partition),
        p_(p),
        patch_(partition.patches[p]),
        local_(local),
        corner_value_(corner_value) {}

  /// Checks the patch and numbers its interior vertices (local_, interior_).
  /// \throw TopologyError when the patch is not a disk bounded by its sides.
  void gather();
  PatchEmbedding embed(PatchWeights first);

private:
  [[noreturn]] void fail(const std::string& why) const { throw TopologyError(patch_name(p_) + " " + why); }
  Eigen::Vector2d fixed_uv(Index v) const { return *boundary_uv(partition_, patch_, v); }
  /// Renumbers the interior vertices in nested-dissection order (the factorisation's tree_).
  void number_interior();
  TutteSystem assemble(PatchWeights weights);
  /// Solves the system; false when the factorisation fails or the residual is not small.
  bool solve(PatchWeights weights, Eigen::MatrixX2d& uv);
  PatchEmbedding measure(PatchWeights weights, const Eigen::MatrixX2d& uv) const;

  const Mesh& mesh_;
  const BasePartition& partition_;
  std::size_t p_;
  const BasePatch& patch_;
  std::span<Index> local_;          // #V: local index of an interior vertex
  std::span<double> corner_value_;  // 3 #F: per-corner cot or tan(angle / 2) of this patch's faces
  std::vector<Index> interior_;     // local index -> mesh vertex
  DissectionTree tree_;
  std::size_t boundary_count_ = 0;
  std::size_t edge_count_ = 0;
};

void PatchEmbedder::gather() {
  const std::size_t n = patch_.corners.size();
  if (n == 0) fail("has no corners");
  if (patch_.sides.size() != n || patch_.side_forward.size() != n)
    fail("has " + std::to_string(n) + " corners but " + std::to_string(patch_.sides.size()) + " sides");
  std::size_t expected = n;
  for (const Index side : patch_.sides) {
    assert(side < partition_.sides.size() && partition_.sides[side].vertices.size() >= 2);
    expected += partition_.sides[side].vertices.size() - 2;
  }

  // Read-only pass first: once it passes, every interior vertex of the patch has all its faces in
  // the patch, so the writes to local_ below touch entries no other patch writes.
  std::vector<Index> boundary;
  std::size_t boundary_edges = 0;
  for (const Index f : patch_.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index v = mesh_.vertex(c);
      if (!is_interior(partition_, v)) {
        if (!boundary_uv(partition_, patch_, v))
          fail("is not bounded by its sides: its face " + std::to_string(f) + " touches vertex " +
               std::to_string(v) + ", a corner or side vertex of another patch");
        boundary.push_back(v);
      }
      const Index o = mesh_.opposite(c);
      if (o == kInvalid || partition_.face_patch[Mesh::face(o)] != p_) {
        ++boundary_edges;
        for (const Index end : {mesh_.vertex(Mesh::next(c)), mesh_.vertex(Mesh::prev(c))})
          if (is_interior(partition_, end))
            fail("is not bounded by its sides: vertex " + std::to_string(end) +
                 " is on its boundary but on none of its sides");
      }
    }
  std::sort(boundary.begin(), boundary.end());
  boundary_count_ = std::size_t(std::unique(boundary.begin(), boundary.end()) - boundary.begin());

  for (const Index f : patch_.faces)
    for (Index c = 3 * f; c < 3 * f + 3; ++c) {
      const Index v = mesh_.vertex(c);
      if (is_interior(partition_, v) && local_[v] == kInvalid) {
        local_[v] = Index(interior_.size());
        interior_.push_back(v);
      }
    }

  // 3 F = 2 E - B for the patch's faces, B its boundary edges.
  const std::size_t faces = patch_.faces.size();
  edge_count_ = (3 * faces + boundary_edges) / 2;
  const long long euler =
      (long long)(interior_.size() + boundary_count_) - (long long)edge_count_ + (long long)faces;
  if (euler != 1)
    fail("is not a disk: its faces have Euler characteristic " + std::to_string(euler) + " (a disk has 1)");
  if (boundary_count_ != expected || boundary_edges != expected)
    fail("is not bounded by its sides: " + std::to_string(expected) + " corner and side vertices, " +
         std::to_string(boundary_count_) + " of them on its faces, " + std::to_string(boundary_edges) +
         " boundary edges");
  number_interior();
}

void PatchEmbedder::number_interior() {
  std::vector<int> start{0}, neighbour;
  start.reserve(interior_.size() + 1);
  neighbour.reserve(6 * interior_.size());
  for (const Index v : interior_) {
    const Index first = mesh_.vertex_corner(v);
    Index c = first;
    do {
      if (const Index j = mesh_.vertex(Mesh::next(c)); local_[j] != kInvalid)
        neighbour.push_back(int(local_[j]));
      c = mesh_.swing_next(c);
    } while (c != first && c != kInvalid);
    start.push_back(int(neighbour.size()));
  }
  tree_ = NestedDissection(start, neighbour).run();
  std::vector<Index> renumbered(interior_.size());
  for (std::size_t k = 0; k < renumbered.size(); ++k) {
    renumbered[k] = interior_[tree_.order[k]];
    local_[renumbered[k]] = Index(k);
  }
  interior_ = std::move(renumbered);
}

TutteSystem PatchEmbedder::assemble(PatchWeights weights) {
  const bool cotangent = weights == PatchWeights::kCotangent;
  double floor = 0;
  if (cotangent) {
    double sum = 0;
    for (const Index f : patch_.faces)
      for (Index c = 3 * f; c < 3 * f + 3; ++c)
        sum += corner_value_[c] = numeric::corner_cotangent(mesh_, c, numeric::DegenerateCorner::kZero);
    // Boundary edges count with their one half: the mean of the weights as the faces give them.
    const double mean = 0.5 * sum / double(edge_count_);
    floor = kCotangentWeightFloor * (std::isfinite(mean) && mean > 0 ? mean : 1.0);
  } else {
    for (const Index f : patch_.faces)
      for (Index c = 3 * f; c < 3 * f + 3; ++c) corner_value_[c] = numeric::corner_half_tangent(mesh_, c);
  }

  const Index m = Index(interior_.size());
  TutteSystem system;
  system.rhs = Eigen::MatrixX2d::Zero(m, 2);
  system.row_start.reserve(m + 1);
  system.column.reserve(7 * std::size_t(m));
  system.value.reserve(7 * std::size_t(m));
  std::vector<std::pair<Index, double>> row;  // (neighbour vertex, weight) around the fan
  std::vector<std::pair<int, double>> entries;
  for (Index i = 0; i < m; ++i) {
    const Index v = interior_[i];
    row.clear();
    const Index start = mesh_.vertex_corner(v);
    Index c = start;
    do {
      // The edge v -> j is opposite prev(c) in this face and opposite(prev(c)) in the face
      // across it; j's row adds the same two halves (a sum of two doubles commutes exactly), so
      // the matrix is symmetric bit for bit.
      const Index j = mesh_.vertex(Mesh::next(c));
      double w;
      if (cotangent) {
        const Index o = mesh_.opposite(Mesh::prev(c));
        w = std::max(0.5 * (corner_value_[Mesh::prev(c)] + corner_value_[o]), floor);
      } else {
        const double length = (mesh_.position(j) - mesh_.position(v)).norm();
        w = (corner_value_[c] + corner_value_[mesh_.swing_next(c)]) / length;
        if (!std::isfinite(w)) w = 0;
      }
      row.emplace_back(j, w);
      c = mesh_.swing_next(c);
    } while (c != start && c != kInvalid);
    if (!cotangent) {
      double mean = 0;
      for (const auto& [j, w] : row) mean += w;
      mean /= double(row.size());
      const double row_floor = kMeanValueWeightFloor * (std::isfinite(mean) && mean > 0 ? mean : 1.0);
      for (auto& [j, w] : row) w = std::max(w, row_floor);
    }
    entries.clear();
    double diagonal = 0;
    for (const auto& [j, w] : row) {
      diagonal += w;
      if (local_[j] != kInvalid)
        entries.emplace_back(int(local_[j]), -w);
      else
        system.rhs.row(i) += w * fixed_uv(j).transpose();
    }
    entries.emplace_back(int(i), diagonal);
    std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t e = 0; e < entries.size(); ++e) {
      if (e > 0 && entries[e].first == entries[e - 1].first) {
        system.value.back() += entries[e].second;  // a double edge
        continue;
      }
      system.column.push_back(entries[e].first);
      system.value.push_back(entries[e].second);
    }
    system.row_start.push_back(int(system.column.size()));
  }
  return system;
}

Eigen::SparseMatrix<double, Eigen::RowMajor> to_sparse(const TutteSystem& system) {
  const Eigen::Index m = Eigen::Index(system.row_start.size() - 1);
  Eigen::SparseMatrix<double, Eigen::RowMajor> matrix(m, m);
  matrix.resizeNonZeros(Eigen::Index(system.column.size()));
  std::copy(system.row_start.begin(), system.row_start.end(), matrix.outerIndexPtr());
  std::copy(system.column.begin(), system.column.end(), matrix.innerIndexPtr());
  std::copy(system.value.begin(), system.value.end(), matrix.valuePtr());
  return matrix;
}

bool PatchEmbedder::solve(PatchWeights weights, Eigen::MatrixX2d& uv) {
  if (interior_.empty()) {
    uv.resize(0, 2);
    return true;
  }
  const TutteSystem system = assemble(weights);
  if (weights == PatchWeights::kCotangent) {
    // Symmetric, and positive definite: every interior vertex reaches the fixed boundary through
    // positive weights (the patch is connected).
    MultifrontalCholesky solver;
    if (!solver.factorize(system, tree_)) return false;
    uv = system.rhs;
    solver.solve(uv);
  } else {
    const Eigen::SparseMatrix<double> matrix = to_sparse(system);
    Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> solver;
    solver.analyzePattern(matrix);
    solver.factorize(matrix);
    if (solver.info() != Eigen::Success) return false;
    uv = solver.solve(system.rhs);
  }
  if (!uv.allFinite()) return false;
  // A backward-stable solve leaves a residual near rounding; anything larger is a failed solve.
  double residual = 0, scale = system.rhs.cwiseAbs().maxCoeff();
  for (std::size_t i = 0; i + 1 < system.row_start.size(); ++i) {
    Eigen::RowVector2d r = -system.rhs.row(i);
    for (int e = system.row_start[i]; e < system.row_start[i + 1]; ++e) {
      r += system.value[e] * uv.row(system.column[e]);
      if (system.column[e] == int(i))
        scale = std::max(scale, std::abs(system.value[e]) * uv.row(i).cwiseAbs().maxCoeff());
    }
    residual = std::max(residual, r.cwiseAbs().maxCoeff());
  }
  return residual <= kMaxRelativeResidual * scale;
}

PatchEmbedding PatchEmbedder::measure(PatchWeights weights, const Eigen::MatrixX2d& uv) const {
  PatchEmbedding result;
  result.weights = weights;
  result.interior_vertices = interior_.size();
  result.boundary_vertices = boundary_count_;
  result.corner_uv.resize(3 * patch_.faces.size());
  result.min_area = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < patch_.faces.size(); ++t) {
    const Index f = patch_.faces[t];
    for (Index k = 0; k < 3; ++k) {
      const Index v = mesh_.vertex(3 * f + k);
      result.corner_uv[3 * t + k] =
          local_[v] != kInvalid ? Eigen::Vector2d(uv.row(local_[v]).transpose()) : fixed_uv(v);
    }
    const Eigen::Vector2d& a = result.corner_uv[3 * t];
    const double area = 0.5 * cross2(result.corner_uv[3 * t + 1] - a, result.corner_uv[3 * t + 2] - a);
    if (!(area > 0)) ++result.flipped;
    result.min_area =
        std::min(result.min_area, std::isnan(area) ? -std::numeric_limits<double>::infinity() : area);
  }
  if (patch_.faces.empty()) result.min_area = 0;
  return result;
}

PatchEmbedding PatchEmbedder::embed(PatchWeights first) {
  const auto attempt = [&](PatchWeights weights) {
    Eigen::MatrixX2d uv;
    if (!solve(weights, uv)) {
      PatchEmbedding failed;
      failed.weights = weights;
      failed.flipped = patch_.faces.size() + 1;  // worse than any solve
      return std::pair{failed, uv};
    }
    return std::pair{measure(weights, uv), uv};
  };
  auto [best, uv] = attempt(first);
  if (best.flipped > 0 && first == PatchWeights::kCotangent) {
    auto [other, other_uv] = attempt(PatchWeights::kMeanValue);
    if (other.flipped < best.flipped) {
      best = std::move(other);
      uv = std::move(other_uv);
    }
  }
  if (best.flipped > patch_.faces.size()) fail("cannot be embedded: the Tutte system could not be solved");
  return best;
}

}  // namespace

Eigen::Vector2d patch_boundary_point(std::size_t corner_count, std::size_t k, double param) {
  assert(corner_count > 0 && k < corner_count);
  const double angle = std::numbers::pi + 2 * std::numbers::pi * (double(k) + param) / double(corner_count);
  return {std::cos(angle), std::sin(angle)};
}

MeshEmbedding embed_patches(const Mesh& mesh, const BasePartition& partition) {
  return embed_patches(mesh, partition, PatchWeights::kCotangent);
}

MeshEmbedding embed_patches(const Mesh& mesh, const BasePartition& partition, PatchWeights first) {
  const auto start = std::chrono::steady_clock::now();
  assert(mesh.has_corner_table());
  assert(partition.face_patch.size() == mesh.num_faces());
  assert(partition.vertex_corner.size() == mesh.num_vertices() &&
         partition.vertex_side.size() == mesh.num_vertices() &&
         partition.vertex_param.size() == mesh.num_vertices());

  const std::size_t patches = partition.patches.size();
  const Index num_vertices = mesh.num_vertices();
  MeshEmbedding result;
  result.patches.resize(patches);
  result.vertex_patch.assign(num_vertices, kInvalid);
  result.vertex_uv.assign(num_vertices, Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN()));
  std::vector<Index> local(num_vertices, kInvalid);
  std::vector<double> corner_value(mesh.num_corners());
  std::vector<std::string> errors(patches);

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, patches, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t p = r.begin(); p != r.end(); ++p) {
                        PatchEmbedder embedder(mesh, partition, p, local, corner_value);
                        try {
                          embedder.gather();
                          result.patches[p] = embedder.embed(first);
                        } catch (const TopologyError& e) {
                          errors[p] = e.what();
                          continue;
                        }
                        // Interior vertices belong to this patch alone; corner_uv holds their points.
                        const PatchEmbedding& embedding = result.patches[p];
                        const BasePatch& patch = partition.patches[p];
                        for (std::size_t t = 0; t < patch.faces.size(); ++t)
                          for (Index k = 0; k < 3; ++k) {
                            const Index v = mesh.vertex(3 * patch.faces[t] + k);
                            if (local[v] != kInvalid) {
                              result.vertex_patch[v] = Index(p);
                              result.vertex_uv[v] = embedding.corner_uv[3 * t + k];
                            }
                          }
                      }
                    });
  // Reported in patch order, so the message does not depend on scheduling.
  for (const std::string& error : errors)
    if (!error.empty()) throw TopologyError(error);

  // Boundary vertices go home to the lowest-numbered patch whose sides hold them.
  for (std::size_t p = 0; p < patches; ++p) {
    const BasePatch& patch = partition.patches[p];
    const auto home = [&](Index v) {
      if (result.vertex_patch[v] != kInvalid) return;
      result.vertex_patch[v] = Index(p);
      result.vertex_uv[v] = *boundary_uv(partition, patch, v);
    };
    for (std::size_t k = 0; k < patch.corners.size(); ++k) {
      home(partition.corner_vertex[patch.corners[k]]);
      const std::vector<Index>& side = partition.sides[patch.sides[k]].vertices;
      for (std::size_t i = 1; i + 1 < side.size(); ++i) home(side[i]);
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

Eigen::Vector2d domain_uv(const BasePartition& partition, const MeshEmbedding& embedding, Index vertex,
                          Index patch) {
  assert(patch < partition.patches.size() && vertex < partition.vertex_corner.size());
  if (is_interior(partition, vertex)) {
    assert(embedding.vertex_patch[vertex] == patch);
    return embedding.vertex_uv[vertex];
  }
  const std::optional<Eigen::Vector2d> uv = boundary_uv(partition, partition.patches[patch], vertex);
  assert(uv && "the vertex is not on the patch's boundary");
  return *uv;
}

double symmetric_dirichlet(const Eigen::Vector3d& a0, const Eigen::Vector3d& b0, const Eigen::Vector3d& c0,
                           const Eigen::Vector3d& a1, const Eigen::Vector3d& b1, const Eigen::Vector3d& c1) {
  // Each triangle in its own orthonormal frame: a at the origin, b on the first axis, c above it.
  // Columns are the images of b - a and c - a.
  const auto frame = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    const Eigen::Vector3d e1 = b - a, e2 = c - a;
    const double length = e1.norm();
    const double twice_area = e1.cross(e2).norm();
    Eigen::Matrix2d local;
    local << length, e1.dot(e2) / length, 0, twice_area / length;
    return std::pair{local, twice_area};
  };
  const auto [from, area0] = frame(a0, b0, c0);
  const auto [to, area1] = frame(a1, b1, c1);
  if (!(area0 > 0) || !(area1 > 0) || !std::isfinite(area0) || !std::isfinite(area1))
    return std::numeric_limits<double>::infinity();
  const Eigen::Matrix2d jacobian = to * from.inverse();
  const double det = jacobian.determinant();
  // The inverse of a 2 x 2 matrix is its adjugate over the determinant, same Frobenius norm.
  const double norm2 = jacobian.squaredNorm();
  return norm2 + norm2 / (det * det);
}

}  // namespace genusmap
