#include "jacobi_loops.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <numeric>
#include <queue>
#include <unordered_set>

#include "errors.h"
#include "face_paths.h"
#include "mesh_validation.h"

namespace genusmap {

namespace {

std::uint64_t edge_key(Index a, Index b) {
  return a < b ? (std::uint64_t{a} << 32 | b) : (std::uint64_t{b} << 32 | a);
}

/// The mesh being refined, with what tracing needs to know about every face and edge.
class LoopTracer {
public:
  LoopTracer(const Mesh& mesh, const ReebGraph& graph, std::span<const char> avoid)
      : mesh_(mesh), graph_(graph), avoid_(avoid) {
    origin_.resize(mesh_.num_faces());
    std::iota(origin_.begin(), origin_.end(), Index{0});
  }

  /// Continues on a mesh refined by earlier tracing, whose faces map to the graph's faces through
  /// `origin`, with the given loops' edges already blocked.
  LoopTracer(const Mesh& refined, std::span<const Index> origin, const ReebGraph& graph,
             std::span<const std::vector<Index>> kept_loops, std::span<const char> avoid)
      : mesh_(refined), graph_(graph), avoid_(avoid), origin_(origin.begin(), origin.end()) {
    for (const auto& loop : kept_loops)
      for (std::size_t i = 0; i < loop.size(); ++i)
        blocked_.insert(edge_key(loop[i], loop[(i + 1) % loop.size()]));
  }

  /// Vertex path split_vertex -> ... -> merge_vertex through one branch.
  std::vector<Index> trace_branch(Index from, Index to, std::span<const Index> branch_arcs) {
    std::vector<Index> arcs(branch_arcs.begin(), branch_arcs.end());
    std::sort(arcs.begin(), arcs.end());
    const Index first_arc = branch_arcs.front(), last_arc = branch_arcs.back();
    auto labelled = [&](Index f, auto&& accept) {
      for (Index arc : graph_.arcs_of_face(origin_[f]))
        if (accept(arc)) return true;
      return false;
    };
    auto avoided = [&](Index f) { return !avoid_.empty() && avoid_[origin_[f]] != 0; };
    auto in_branch = [&](Index f) {
      return !avoided(f) &&
             labelled(f, [&](Index arc) { return std::binary_search(arcs.begin(), arcs.end(), arc); });
    };

    std::vector<Index> starts;
    for_each_face_around(from, [&](Index f) {
      if (!avoided(f) && labelled(f, [&](Index arc) { return arc == first_arc; })) starts.push_back(f);
    });
    std::vector<char> target(mesh_.num_faces(), 0);
    for_each_face_around(to, [&](Index f) {
      if (!avoided(f) && labelled(f, [&](Index arc) { return arc == last_arc; })) target[f] = 1;
    });
    const detail::FacePath face_path = detail::shortest_face_path(mesh_, starts, target, [&](Index c) {
      return !blocked(mesh_.vertex(Mesh::next(c)), mesh_.vertex(Mesh::prev(c))) &&
             in_branch(Mesh::face(mesh_.opposite(c)));
    });
    if (face_path.reached == kInvalid)
      throw TopologyError("no admissible face path between saddle vertices " + std::to_string(from) +
                          " and " + std::to_string(to) +
                          (avoid_.empty() ? "" : " that stays off the disks closing the mesh's holes"));
    // New faces inherit the Reeb labels of the face they were cut from.
    std::vector<Index> path =
        detail::extract_edge_path(mesh_, from, to, face_path, [&](const detail::Refinement& step) {
          for (const auto& [face, parent] : step.faces) {
            assert(face == origin_.size());
            origin_.push_back(origin_[parent]);
          }
        });
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      if (mesh_.find_half_edge(path[i], path[i + 1]) == kInvalid &&
          mesh_.find_half_edge(path[i + 1], path[i]) == kInvalid)
        throw TopologyError("internal error: extracted loop path is not an edge path");
      blocked_.insert(edge_key(path[i], path[i + 1]));
    }
    return path;
  }

  Mesh& mesh() { return mesh_; }
  std::vector<Index>& origin() { return origin_; }

private:
  bool blocked(Index a, Index b) const { return blocked_.count(edge_key(a, b)) != 0; }

  template <class F>
  void for_each_face_around(Index v, F&& visit) const {
    const Index start = mesh_.vertex_corner(v);
    Index c = start;
    do {
      visit(Mesh::face(c));
      c = mesh_.swing_next(c);
    } while (c != start && c != kInvalid);
  }

  Mesh mesh_;
  const ReebGraph& graph_;
  std::span<const char> avoid_;  // per face of the graph's mesh: paths never enter it
  std::vector<Index> origin_;
  std::unordered_set<std::uint64_t> blocked_;  // edges of loops traced so far
};

}  // namespace

namespace {

JacobiLoop trace_loop(LoopTracer& tracer, const ReebGraph& graph, const LoopPair& pair) {
  JacobiLoop loop;
  loop.split_saddle = graph.node_vertex[pair.split_node];
  loop.merge_saddle = graph.node_vertex[pair.merge_node];
  const auto up = tracer.trace_branch(loop.split_saddle, loop.merge_saddle, pair.branch[0]);
  const auto back = tracer.trace_branch(loop.split_saddle, loop.merge_saddle, pair.branch[1]);
  loop.vertices = up;  // split ... merge, then back down the other branch
  loop.vertices.insert(loop.vertices.end(), back.rbegin() + 1, back.rend() - 1);
  const Mesh& m = tracer.mesh();
  for (std::size_t i = 0; i < loop.vertices.size(); ++i)
    loop.length +=
        (m.position(loop.vertices[i]) - m.position(loop.vertices[(i + 1) % loop.vertices.size()])).norm();
  return loop;
}

}  // namespace

JacobiLoops trace_jacobi_loops(const Mesh& mesh, const ReebGraph& graph, std::span<const LoopPair> pairs,
                               std::span<const char> avoid_face) {
  assert(mesh.has_corner_table());
  assert(avoid_face.empty() || avoid_face.size() == mesh.num_faces());
  LoopTracer tracer(mesh, graph, avoid_face);
  JacobiLoops result;
  result.input_vertices = mesh.num_vertices();
  for (const LoopPair& pair : pairs) result.loops.push_back(trace_loop(tracer, graph, pair));
  result.mesh = std::move(tracer.mesh());
  result.origin_face = std::move(tracer.origin());
  return result;
}

JacobiLoops retrace_loop(const JacobiLoops& current, std::size_t k, const ReebGraph& graph,
                         const LoopPair& pair, std::span<const char> avoid_face) {
  if (k >= current.loops.size()) throw TopologyError("there is no loop " + std::to_string(k) + " to retrace");
  std::vector<std::vector<Index>> kept;
  std::vector<char> on_kept(current.mesh.num_vertices(), 0);
  for (std::size_t i = 0; i < current.loops.size(); ++i) {
    if (i == k) continue;
    kept.push_back(current.loops[i].vertices);
    for (Index v : current.loops[i].vertices) on_kept[v] = 1;
  }
  const Index split = graph.node_vertex[pair.split_node], merge = graph.node_vertex[pair.merge_node];
  if (on_kept[split] || on_kept[merge])
    throw TopologyError("the new loop for tunnel " + std::to_string(k) +
                        " would touch another loop at a saddle");
  LoopTracer tracer(current.mesh, current.origin_face, graph, kept, avoid_face);
  JacobiLoops result;
  result.input_vertices = current.input_vertices;
  result.loops = current.loops;
  result.loops[k] = trace_loop(tracer, graph, pair);
  result.mesh = std::move(tracer.mesh());
  result.origin_face = std::move(tracer.origin());
  return result;
}

std::optional<JacobiLoops> choose_loop_homotopy(const Mesh& mesh, const JacobiLoops& current,
                                                const HomotopyChoice& choice,
                                                std::span<const char> avoid_face) {
  const MorseFunction function = fair_morse_function(mesh, choice.orientation);
  const ReebGraph graph = build_reeb_graph(mesh, function.rank);
  const std::vector<LoopPair> pairs = pair_saddles(graph);
  // A function of degenerate geometry can have fewer pairs than the surface has tunnels, so
  // whether the chosen loop exists under it is known only now.
  if (choice.loop >= pairs.size() || choice.loop >= current.loops.size()) return std::nullopt;
  return retrace_loop(current, choice.loop, graph, pairs[choice.loop], avoid_face);
}

std::string independent_loops_defect(const Mesh& mesh, std::span<const JacobiLoop> loops) {
  std::vector<char> used(mesh.num_vertices(), 0);
  Mesh cut = mesh;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    for (Index v : loops[l].vertices) {
      if (v >= mesh.num_vertices()) return "loop " + std::to_string(l) + " has a vertex out of range";
      if (used[v])
        return "loop " + std::to_string(l) + " touches another loop or itself at vertex " + std::to_string(v);
      used[v] = 1;
    }
    try {
      cut.cut_along_loop(loops[l].vertices);
    } catch (const TopologyError& e) {
      return "loop " + std::to_string(l) + ": " + e.what();
    }
  }
  const TopologyReport r = validate_mesh(cut);
  if (r.components != 1) return "the loops separate the surface";
  if (r.genus != 0) return "the loops leave genus " + std::to_string(r.genus.value_or(-1)) + " uncut";
  return {};
}

TunnelLoops find_tunnel_loops(const Mesh& mesh, const Orientation& orientation,
                              std::span<const char> avoid_face) {
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  TunnelLoops out;
  auto start = Clock::now();
  out.function = fair_morse_function(mesh, orientation);
  out.solve_seconds = seconds_since(start);
  start = Clock::now();
  out.critical = classify_critical_points(mesh, out.function.rank);
  out.classify_seconds = seconds_since(start);
  start = Clock::now();
  out.graph = build_reeb_graph(mesh, out.function.rank);
  out.reeb_seconds = seconds_since(start);
  start = Clock::now();
  out.pairs = pair_saddles(out.graph);
  out.pairing_seconds = seconds_since(start);
  // A multiple saddle that splits and merges the level set at the same vertex (degenerate geometry:
  // coincident or collinear vertices) leaves its tunnel without a cycle in the Reeb graph. Tracing
  // the remaining pairs would silently return fewer loops than the genus.
  const long long chi = (long long)mesh.num_vertices() - mesh.num_corners() / 2 + mesh.num_faces();
  if (const long long genus = (2 - chi) / 2; (long long)out.pairs.size() != genus) {
    std::string where;
    for (std::size_t i = 0; i < out.critical.vertices.size() && where.empty(); ++i)
      if (out.critical.multiplicity[i] > 1)
        where = " (a " + std::to_string(out.critical.multiplicity[i]) + "-fold saddle at vertex " +
                std::to_string(out.critical.vertices[i]) + ")";
    throw TopologyError("the Reeb graph of the fair Morse function has " + std::to_string(out.pairs.size()) +
                        " cycles on a surface of genus " + std::to_string(genus) + where +
                        ": the geometry is too degenerate to find one loop per tunnel");
  }
  start = Clock::now();
  out.loops = trace_jacobi_loops(mesh, out.graph, out.pairs, avoid_face);
  out.trace_seconds = seconds_since(start);
  return out;
}

}  // namespace genusmap
