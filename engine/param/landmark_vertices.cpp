#include "landmarks.h"

#include <algorithm>
#include <array>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>

#include "landmark_joining.h"

namespace genusmap {

namespace {

using detail::faces_around;
using detail::join;
using detail::kUnreachable;
using detail::landmark_name;
using detail::Layout;
using detail::Region;

Index vertex_of(std::span<const LandmarkPair> pairs, std::size_t side, std::size_t k) {
  return side == 0 ? pairs[k].source : pairs[k].target;
}

/// Landmark `vertex` joined to corners a and b of `patch` as a new base corner.
bool insert(const Layout& layout, Index vertex, Index patch, Index a, Index b) {
  BasePartition& partition = layout.partition();
  const Index corner = Index(partition.corner_vertex.size());
  partition.corner_vertex.push_back(vertex);
  partition.vertex_corner[vertex] = corner;
  return join(layout, patch, vertex, corner, a, vertex, corner, b);
}

/// Patch of a vertex strictly inside a patch (every face around it in that patch).
Index patch_of(const Layout& layout, Index v) {
  return layout.partition().face_patch[faces_around(layout.mesh(), v).front()];
}

void check_vertex(const Layout& layout, std::size_t k, Index v) {
  const ParameterizedMesh& m = *layout.m;
  const std::string who = landmark_name(k) + ": " + layout.role + " vertex " + std::to_string(v);
  if (v == kInvalid || v >= m.input_vertices)
    throw LandmarkError(who + " is out of range (the " + layout.role + " has " +
                        std::to_string(m.input_vertices) + " vertices)");
  const BasePartition& p = m.partition;
  if (p.vertex_corner[v] != kInvalid && p.vertex_corner[v] >= 4)
    throw LandmarkError(who +
                        " is already a base corner (a silhouette landmark or a landmark tunnel's corner)");
  if (p.vertex_side[v] != kInvalid && p.twin_of_side(p.vertex_side[v]) != kInvalid)
    throw LandmarkError(who +
                        " lies on a landmark tunnel's loop; its landmarks are the loop's corners: choose a "
                        "vertex next to it");
  // A silhouette corner is checked against its partner by the caller.
  if (p.vertex_side[v] != kInvalid)
    throw LandmarkError(who +
                        " lies on the constrained silhouette as traced: make the pair a silhouette landmark "
                        "(\"on_silhouette\": true) or choose a vertex next to it");
  if (p.vertex_corner[v] != kInvalid) return;
  for (Index f : faces_around(m.reduction.mesh, v))
    if (m.reduction.scaffold_face[f])
      throw LandmarkError(who + " lies on a tunnel loop that is cut and filled; choose a vertex next to it");
}

/// Every vertex in range and usable as a landmark (check_vertex), and none used twice on a mesh.
void check_landmark_vertices(const std::array<Layout, 2>& layouts, std::span<const LandmarkPair> pairs) {
  for (std::size_t side = 0; side < 2; ++side) {
    std::vector<std::pair<Index, std::size_t>> used;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      check_vertex(layouts[side], k, vertex_of(pairs, side, k));
      used.emplace_back(vertex_of(pairs, side, k), k);
    }
    std::sort(used.begin(), used.end());
    for (std::size_t i = 1; i < used.size(); ++i)
      if (used[i].first == used[i - 1].first)
        throw LandmarkError("landmarks " + std::to_string(used[i - 1].second) + " and " +
                            std::to_string(used[i].second) + ": the same " + layouts[side].role + " vertex " +
                            std::to_string(used[i].first) + " twice");
  }
}

/// Per pair: 1 for a pair of silhouette corners with the same screen label, which already maps
/// exactly; any other use of a silhouette corner would need the silhouette to pass through its
/// partner. \throw LandmarkError for a pair with one silhouette corner, or two different ones.
std::vector<char> silhouette_corner_pairs(const ParameterizedMesh& source, const ParameterizedMesh& target,
                                          std::span<const LandmarkPair> pairs) {
  std::vector<char> done(pairs.size(), 0);
  static constexpr const char* kCornerNames[4] = {"x_min", "y_max", "x_max", "y_min"};
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Index cs = source.partition.vertex_corner[pairs[k].source],
                ct = target.partition.vertex_corner[pairs[k].target];
    if (cs == kInvalid && ct == kInvalid) continue;
    if (cs != ct) {
      auto what = [&](const char* role, Index v, Index c) {
        return std::string(role) + " vertex " + std::to_string(v) +
               (c == kInvalid ? std::string(" is not a silhouette corner")
                              : " is silhouette corner " + std::string(kCornerNames[c]));
      };
      throw LandmarkError(
          landmark_name(k) + ": the " + what("source", pairs[k].source, cs) + " but the " +
          what("target", pairs[k].target, ct) +
          "; make the pair a silhouette landmark (\"on_silhouette\": true) or choose vertices next to it");
    }
    done[k] = 1;
  }
  return done;
}

/// Every pair still to insert in the same patch on both meshes.
void check_same_patch(const std::array<Layout, 2>& layouts, std::span<const LandmarkPair> pairs,
                      const std::vector<char>& done) {
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (done[k]) continue;
    const Index ps = patch_of(layouts[0], pairs[k].source), pt = patch_of(layouts[1], pairs[k].target);
    if (ps != pt)  // landmark tunnels keep every pair in one patch (add_landmark_tunnels)
      throw LandmarkError(landmark_name(k) + ": in patch " + std::to_string(ps) +
                          " on the source but patch " + std::to_string(pt) + " on the target");
  }
}

/// The greedy insertion of the pairs not yet done (seed s.5 triangulates all landmarks at once;
/// genusmap inserts them one by one, see landmarks.h).
class GreedyInsertion {
public:
  GreedyInsertion(const std::array<Layout, 2>& layouts, std::span<const LandmarkPair> pairs,
                  std::vector<char> done)
      : layouts_(layouts),
        pairs_(pairs),
        done_(std::move(done)),
        distances_(pairs.size()),
        stale_(pairs.size(), 1) {}

  /// Inserts every pair not done, one per round. \throw LandmarkError.
  void run() {
    const std::size_t n = pairs_.size();
    const std::size_t corner_pairs = std::size_t(std::count(done_.begin(), done_.end(), 1));
    for (std::size_t inserted = corner_pairs; inserted < n; ++inserted) {
      update_distances();
      std::size_t first_pending = n;
      const std::vector<Choice> choices = ranked_choices(first_pending);
      if (!insert_first_consistent(choices))
        throw LandmarkError(
            landmark_name(first_pending) +
            " could not be connected consistently: no pair of paths to two corners of its patch can "
            "be traced on both meshes without leaving another landmark in different halves");
    }
  }

private:
  /// (combined length, landmark, corner a, corner b), a < b.
  using Choice = std::tuple<double, std::size_t, Index, Index>;

  /// Per landmark and mesh: distances to the corners of its patch (recomputed when the patch splits).
  void update_distances() {
    const std::size_t n = pairs_.size();
    tbb::parallel_for(std::size_t(0), 2 * n, [&](std::size_t job) {
      const std::size_t k = job / 2, side = job % 2;
      if (done_[k] || !stale_[k]) return;
      const Layout& layout = layouts_[side];
      const Index patch = patch_of(layout, vertex_of(pairs_, side, k));
      std::vector<Index> corners;
      for (Index c : layout.partition().patches[patch].corners)
        corners.push_back(layout.partition().corner_vertex[c]);
      distances_[k][side] =
          detail::corner_distances(Region{layout, patch}, vertex_of(pairs_, side, k), corners);
    });
    for (std::size_t k = 0; k < n; ++k) stale_[k] = 0;
  }

  /// Every (landmark, corner a, corner b) choice, shortest combined length first; first_pending: the
  /// lowest landmark not done.
  std::vector<Choice> ranked_choices(std::size_t& first_pending) const {
    const std::size_t n = pairs_.size();
    const BasePartition& partition = layouts_[0].partition();
    std::vector<Choice> choices;
    for (std::size_t k = 0; k < n; ++k) {
      if (done_[k]) continue;
      first_pending = std::min(first_pending, k);
      const Index patch = patch_of(layouts_[0], pairs_[k].source);
      const auto& corners = partition.patches[patch].corners;
      const auto& distances = distances_[k];
      for (std::size_t i = 0; i < corners.size(); ++i)
        for (std::size_t j = i + 1; j < corners.size(); ++j) {
          const double length = distances[0][i] + distances[0][j] + distances[1][i] + distances[1][j];
          if (length < kUnreachable)
            choices.emplace_back(length, k, std::min(corners[i], corners[j]),
                                 std::max(corners[i], corners[j]));
        }
    }
    std::sort(choices.begin(), choices.end());
    return choices;
  }

  /// The first choice after which the landmarks still to come fall in the same half on both
  /// meshes, inserted. False when there is none.
  bool insert_first_consistent(const std::vector<Choice>& choices) {
    const std::size_t n = pairs_.size();
    for (const auto& choice : choices) {
      // Plain variables, not a structured binding: the lambdas below use them, which clang 14 refuses.
      const std::size_t k = std::get<1>(choice);
      const Index a = std::get<2>(choice), b = std::get<3>(choice);
      const Index patch = patch_of(layouts_[0], pairs_[k].source);
      std::vector<std::size_t> others;
      for (std::size_t j = 0; j < n; ++j)
        if (!done_[j] && j != k && patch_of(layouts_[0], pairs_[j].source) == patch) others.push_back(j);
      auto insert_on = [&](const Layout& copy, std::size_t side) {
        return insert(copy, vertex_of(pairs_, side, k), patch, a, b);
      };
      auto consistent = [&](const std::array<Layout, 2>& trial) {
        bool ok = true;
        for (std::size_t j : others)
          ok = ok && patch_of(trial[0], pairs_[j].source) == patch_of(trial[1], pairs_[j].target);
        return ok;
      };
      if (!detail::try_on_copies(layouts_, insert_on, consistent)) continue;
      done_[k] = 1;
      for (std::size_t j : others) stale_[j] = 1;
      return true;
    }
    return false;
  }

  const std::array<Layout, 2>& layouts_;
  std::span<const LandmarkPair> pairs_;
  std::vector<char> done_;
  std::vector<std::array<std::vector<double>, 2>> distances_;
  std::vector<char> stale_;
};

/// Corners were added in the greedy order; they are renumbered in the order of the pairs.
void renumber_landmark_corners(const std::array<Layout, 2>& layouts, std::span<const LandmarkPair> pairs) {
  const std::size_t n = pairs.size();
  std::vector<std::size_t> added;
  for (std::size_t k = 0; k < n; ++k)
    if (layouts[0].partition().vertex_corner[pairs[k].source] >= 4) added.push_back(k);
  for (std::size_t side = 0; side < 2; ++side) {
    BasePartition& partition = layouts[side].partition();
    const std::size_t first = partition.corner_vertex.size() - added.size();
    std::vector<Index> renumber(partition.corner_vertex.size());
    for (std::size_t c = 0; c < renumber.size(); ++c) renumber[c] = Index(c);
    for (std::size_t i = 0; i < added.size(); ++i)
      renumber[partition.vertex_corner[vertex_of(pairs, side, added[i])]] = Index(first + i);
    for (std::size_t i = 0; i < added.size(); ++i) {
      partition.corner_vertex[first + i] = vertex_of(pairs, side, added[i]);
      partition.vertex_corner[vertex_of(pairs, side, added[i])] = Index(first + i);
    }
    for (BaseSide& s : partition.sides) {
      s.from = renumber[s.from];
      s.to = renumber[s.to];
    }
    rebuild_patch_boundaries(layouts[side].mesh(), partition);
  }
}

}  // namespace

void add_landmark_vertices(ParameterizedMesh& source, ParameterizedMesh& target,
                           std::span<const LandmarkPair> pairs) {
  const std::array<Layout, 2> layouts{Layout{&source, "source"}, Layout{&target, "target"}};
  check_landmark_vertices(layouts, pairs);
  detail::check_regions(layouts, pairs);
  std::vector<char> done = silhouette_corner_pairs(source, target, pairs);
  check_same_patch(layouts, pairs, done);
  GreedyInsertion(layouts, pairs, std::move(done)).run();
  renumber_landmark_corners(layouts, pairs);
}

}  // namespace genusmap
