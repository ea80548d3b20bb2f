#pragma once
/// Jacobi loops (seed s.5, Figures 5 and 6): for each (split, merge) saddle pair, a shortest path
/// through each of the loop's two branches, traced on the dual mesh (face to face) inside the faces
/// labelled with that branch's arcs, from a face in the star of the split saddle to a face in the
/// star of the merge saddle. The edge path is extracted by splitting the mesh edges the face path
/// crosses (and the face itself when the path is a single face), so it works however coarse the
/// mesh is. Later paths never cross earlier ones: the loops are simple and pairwise vertex-disjoint.
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mesh.h"
#include "morse_function.h"
#include "orientation.h"
#include "reeb_graph.h"
#include "saddle_pairing.h"

namespace genusmap {

struct JacobiLoop {
  std::vector<Index> vertices;    ///< closed edge path v0 -> v1 -> ... -> v0 in the refined mesh
  Index split_saddle = kInvalid;  ///< mesh vertex (parent critical point)
  Index merge_saddle = kInvalid;  ///< mesh vertex (child critical point)
  double length = 0;
};

struct JacobiLoops {
  Mesh mesh;                       ///< the input refined by the path extraction; corner table built
  std::vector<JacobiLoop> loops;   ///< one per pair, in the pairs' order
  std::vector<Index> origin_face;  ///< #F of mesh: the input face each face lies in
  Index input_vertices = 0;        ///< vertices 0 .. input_vertices - 1 are the input's, unmoved
};

/// avoid_face: empty, or per face of `mesh` 1 where no path may go (the disks closing an open
/// input's holes, close_holes()): loops then share no vertex with those faces but a saddle's.
/// \pre mesh: corner table built, closed manifold; graph and pairs computed on it.
/// \throw TopologyError when a branch has no admissible face path.
JacobiLoops trace_jacobi_loops(const Mesh& mesh, const ReebGraph& graph, std::span<const LoopPair> pairs,
                               std::span<const char> avoid_face = {});

/// Homotopy choice (seed Figure 7): a loop goes around a tunnel or around its handle depending on
/// the function. Replaces loop k of `current` by the loop of `pair`, traced with another function
/// (graph and pair computed on the input mesh under another orientation), on the refined mesh and
/// without crossing the other loops. \throw TopologyError when no such path exists or the new
/// loop's saddles lie on another loop. The caller checks that the combination is still a set of g
/// independent loops.
JacobiLoops retrace_loop(const JacobiLoops& current, std::size_t k, const ReebGraph& graph,
                         const LoopPair& pair, std::span<const char> avoid_face = {});

/// A homotopy choice for one tunnel (seed Figure 7): loop `loop` traced with the fair Morse function
/// of another screen orientation.
struct HomotopyChoice {
  std::size_t loop = 0;
  Orientation orientation = Orientation::standard();
};

/// Applies one homotopy choice to the loops found on `mesh`: the fair Morse function of
/// choice.orientation, its Reeb graph and saddle pairs on `mesh`, then retrace_loop() of loop
/// choice.loop with the pair of the same index. Returns std::nullopt when that function has no such
/// loop (choice.loop is not below both the number of loops and the number of pairs).
/// \pre mesh: corner table built, closed manifold; current: loops found on `mesh`
/// (trace_jacobi_loops(), find_tunnel_loops() or an earlier choice).
/// \throw what fair_morse_function() and retrace_loop() throw. The caller checks the final set with
/// independent_loops_defect(): one choice can make the set dependent and a later one repair it.
std::optional<JacobiLoops> choose_loop_homotopy(const Mesh& mesh, const JacobiLoops& current,
                                                const HomotopyChoice& choice,
                                                std::span<const char> avoid_face = {});

/// Empty when `loops` are simple closed edge paths of `mesh`, pairwise vertex-disjoint, and cutting
/// along all of them leaves one connected surface of genus 0; otherwise the first defect found.
std::string independent_loops_defect(const Mesh& mesh, std::span<const JacobiLoop> loops);

/// Everything the loop search computes, stage by stage, with each stage's wall time in seconds.
struct TunnelLoops {
  MorseFunction function;
  CriticalPoints critical;
  ReebGraph graph;
  std::vector<LoopPair> pairs;
  JacobiLoops loops;
  double solve_seconds = 0, classify_seconds = 0, reeb_seconds = 0, pairing_seconds = 0, trace_seconds = 0;
};

/// The seed's loop search: fair Morse function of screen height, critical points, Reeb graph,
/// extended-persistence pairs, Jacobi loops. \pre corner table built, closed manifold, one component.
/// avoid_face as for trace_jacobi_loops().
TunnelLoops find_tunnel_loops(const Mesh& mesh, const Orientation& orientation = Orientation::standard(),
                              std::span<const char> avoid_face = {});

}  // namespace genusmap
