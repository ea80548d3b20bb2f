#include "cross_parameterization.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>
#include <string_view>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "errors.h"
#include "parallel_tasks.h"

namespace genusmap {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Prepared {
  ParameterizedMesh mesh;
  std::vector<JacobiLoop> loops;
  double loops_seconds = 0, reduction_seconds = 0, silhouette_seconds = 0;
};

/// Loops, genus reduction, silhouette and the two-patch layout of one input.
Prepared prepare(const Mesh& input, const Orientation& orientation, const char* role,
                 std::span<const Index> waypoints) {
  try {
    Prepared out;
    auto start = std::chrono::steady_clock::now();
    // An open input: each boundary loop closed by a hole disk, which the loop search stays off.
    std::optional<ClosedHoles> closed;
    for (Index c = 0; c < input.num_corners() && !closed; ++c)
      if (input.opposite(c) == kInvalid) closed = close_holes(input);
    TunnelLoops found;
    try {
      found = closed ? find_tunnel_loops(closed->mesh, orientation, closed->hole_face)
                     : find_tunnel_loops(input, orientation);
    } catch (const TopologyError& e) {
      throw InputGeometryError(role == std::string_view("source") ? 0 : 1, e.what());
    }
    out.loops = found.loops.loops;
    out.loops_seconds = seconds_since(start);

    start = std::chrono::steady_clock::now();
    std::vector<std::vector<Index>> cuts;
    for (const auto& loop : out.loops) cuts.push_back(loop.vertices);
    out.mesh.reduction =
        reduce_genus(found.loops.mesh, cuts,
                     closed ? std::span<const HoleDisk>(closed->holes) : std::span<const HoleDisk>{});
    out.mesh.input_vertices = input.num_vertices();
    out.reduction_seconds = seconds_since(start);

    start = std::chrono::steady_clock::now();
    try {
      out.mesh.silhouette = trace_constrained_silhouette(out.mesh.reduction, orientation, waypoints);
    } catch (const WaypointError& e) {
      throw LandmarkError(std::string("the ") + role + "'s " + e.what());
    }
    out.mesh.partition = silhouette_partition(out.mesh.reduction.mesh, out.mesh.silhouette);
    out.silhouette_seconds = seconds_since(start);
    return out;
  } catch (const InputGeometryError&) {
    throw;
  } catch (const TopologyError& e) {
    std::string message = role;
    message += ": ";
    message += e.what();
    throw TopologyError(message);
  }
}

/// Splits the side edge of `m` holding parameter `param` of side `s` so that a vertex sits there.
void insert_side_vertex(ParameterizedMesh& m, Index s, double param) {
  Mesh& mesh = m.reduction.mesh;
  const BaseSide& side = m.partition.sides[s];
  const std::size_t i =
      std::upper_bound(side.param.begin(), side.param.end(), param) - side.param.begin() - 1;
  const Index a = side.vertices[i], b = side.vertices[i + 1];
  const double t = (param - side.param[i]) / (side.param[i + 1] - side.param[i]);
  Index c = mesh.find_half_edge(a, b);
  double along = t;
  if (c == kInvalid) {
    c = mesh.find_half_edge(b, a);
    along = 1 - t;
  }
  const Index fa = Mesh::face(c), fb = Mesh::face(mesh.opposite(c));
  split_edge_in_partition(mesh, m.partition, c, along, param);
  GenusReduction& r = m.reduction;
  r.scaffold_face.push_back(r.scaffold_face[fa]);
  r.scaffold_face.push_back(r.scaffold_face[fb]);
  r.scaffold_vertex.push_back(0);
  r.original_vertex.push_back(kInvalid);
  m.silhouette.front_face.push_back(m.silhouette.front_face[fa]);
  m.silhouette.front_face.push_back(m.silhouette.front_face[fb]);
}

/// After this, every side has the same parameter list on both meshes, bit for bit: each mesh gets a
/// vertex at every side parameter of the other, so the two embeddings of a patch have the same
/// boundary polygon. Parameters that are nearly equal are taken as one (b's snapped onto a's):
/// within 1e-6 of the side and 1% of the gaps to their neighbours on both meshes. Two copies of
/// one shape (the same eye twice, a mesh moved aside) trace the same side vertices with
/// parameters a few 1e-9 apart; a vertex inserted that close to another would be a sliver at every
/// side vertex, and the metamesh would carry them into the morph.
void align_sides(ParameterizedMesh& a, ParameterizedMesh& b) {
  constexpr double kNear = 1e-6, kGapShare = 0.01;
  for (Index s = 0; s < a.partition.sides.size(); ++s) {
    // Snap near-equal parameters of b onto a's.
    {
      auto& pb = b.partition.sides[s].param;
      const auto& pa = a.partition.sides[s].param;
      for (std::size_t j = 1; j + 1 < pb.size(); ++j) {
        // a's parameter nearest pb[j], strictly inside (0, 1).
        auto it = std::lower_bound(pa.begin(), pa.end(), pb[j]);
        if (it != pa.begin() && (it == pa.end() || pb[j] - *(it - 1) < *it - pb[j])) --it;
        if (it == pa.begin() || it + 1 >= pa.end()) continue;
        const double d = std::abs(*it - pb[j]);
        const double gap = std::min({pb[j] - pb[j - 1], pb[j + 1] - pb[j], *it - *(it - 1), *(it + 1) - *it});
        if (d > 0 && d <= kNear && d <= kGapShare * gap && *it > pb[j - 1] && *it < pb[j + 1]) {
          pb[j] = *it;
          b.partition.vertex_param[b.partition.sides[s].vertices[j]] = *it;
        }
      }
    }
    const std::vector<double> pa = a.partition.sides[s].param, pb = b.partition.sides[s].param;
    for (double p : pb)
      if (!std::binary_search(pa.begin(), pa.end(), p)) insert_side_vertex(a, s, p);
    for (double p : pa)
      if (!std::binary_search(pb.begin(), pb.end(), p)) insert_side_vertex(b, s, p);
  }
}

/// Silhouette landmarks: between the same corners, in the same order, on both meshes.
void check_silhouette_landmarks(const ConstrainedSilhouette& a, const ConstrainedSilhouette& b) {
  static constexpr const char* kCorner[4] = {"x_min", "y_max", "x_max", "y_min"};
  for (std::size_t i = 0; i < a.waypoints.size(); ++i)
    if (a.waypoint_segment[i] != b.waypoint_segment[i]) {
      auto between = [&](int k) { return std::string(kCorner[k]) + " and " + kCorner[(k + 1) % 4]; };
      throw LandmarkError("silhouette landmark " + std::to_string(i) + ": between " +
                          between(a.waypoint_segment[i]) + " on the source but between " +
                          between(b.waypoint_segment[i]) +
                          " on the target (on screen, clockwise from x_min)");
    }
  for (int k = 0; k < 4; ++k)
    if (a.segment_waypoints[k] != b.segment_waypoints[k])
      throw LandmarkError(
          "silhouette landmarks " + std::to_string(a.segment_waypoints[k].front()) +
          " ... : in a "
          "different order along the silhouette on the two meshes (on screen, clockwise from x_min)");
}

/// Landmark tunnels and holes, then landmark vertices, then the merging of patches, on both
/// partitions. Holes paired automatically that cannot be made landmarks (their disks in different
/// regions, no consistent joining) are left unpaired, with the reason.
void add_landmarks(CrossParameterization& out, const CrossParameterizationOptions& options) {
  const auto stage = std::chrono::steady_clock::now();
  out.tunnels = resolve_landmark_tunnels(options.tunnels, out.source.reduction, out.target.reduction);
  if (options.holes) {
    out.holes = resolve_landmark_holes(*options.holes, out.source.reduction, out.target.reduction);
  } else {
    HolePairing pairing = pair_holes_by_position(out.source.reduction, out.target.reduction);
    out.holes = std::move(pairing.pairs);
    out.unpaired_holes = std::move(pairing.unpaired);
  }
  const std::size_t silhouette_sides = out.source.partition.sides.size();
  if (!out.holes.empty() && out.holes.front().automatic) {
    const ParameterizedMesh source = out.source, target = out.target;
    try {
      add_landmark_tunnels(out.source, out.target, out.tunnels, out.holes, options.source_orientation,
                           options.target_orientation, options.landmarks);
    } catch (const LandmarkError& e) {
      out.source = source;
      out.target = target;
      for (const HolePair& pair : out.holes)
        out.unpaired_holes.push_back("source hole " + std::to_string(pair.source) + " and target hole " +
                                     std::to_string(pair.target) + ": paired by position, but " + e.what());
      out.holes.clear();
      add_landmark_tunnels(out.source, out.target, out.tunnels, out.holes, options.source_orientation,
                           options.target_orientation, options.landmarks);
    }
  } else {
    add_landmark_tunnels(out.source, out.target, out.tunnels, out.holes, options.source_orientation,
                         options.target_orientation, options.landmarks);
  }
  if (!options.landmarks.empty()) add_landmark_vertices(out.source, out.target, options.landmarks);
  if (options.merge_patches)
    out.merged_sides = merge_landmark_patches(out.source, out.target, silhouette_sides);
  out.landmarks = options.landmarks;
  out.seconds.landmarks = seconds_since(stage);
}

/// A landmark tunnel's twin sides: the same points with the same parameters on both copies.
void check_twin_sides(const ParameterizedMesh& m) {
  for (Index s = 0; s < m.partition.sides.size(); ++s)
    if (const Index t = m.partition.twin_of_side(s); t != kInvalid) {
      const BaseSide &a = m.partition.sides[s], &b = m.partition.sides[t];
      bool same = a.param == b.param;
      for (std::size_t i = 0; same && i < a.vertices.size(); ++i)
        same = m.mesh().position(a.vertices[i]) == m.mesh().position(b.vertices[i]);
      if (!same) throw TopologyError("internal error: the two copies of a landmark tunnel's loop differ");
    }
}

/// The map in both directions: a source vertex goes where its metamesh vertex lies on the target,
/// a target vertex is located in the source's domain.
void map_both_ways(CrossParameterization& out) {
  out.source_to_target.assign(out.metamesh.on_target.begin(),
                              out.metamesh.on_target.begin() + out.metamesh.source_vertices);
  out.target_to_source.resize(out.target.mesh().num_vertices());
  tbb::parallel_for(tbb::blocked_range<Index>(0, out.target.mesh().num_vertices(), 512), [&](const auto& r) {
    for (Index q = r.begin(); q != r.end(); ++q)
      out.target_to_source[q] = locate(out.source, domain_point(out.target, q));
  });
}

}  // namespace

CrossParameterization cross_parameterize(const Mesh& source, const Mesh& target,
                                         const CrossParameterizationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  CrossParameterization out;
  Prepared ps, pt;
  std::vector<Index> source_waypoints, target_waypoints;
  for (const LandmarkPair& pair : options.silhouette_landmarks) {
    source_waypoints.push_back(pair.source);
    target_waypoints.push_back(pair.target);
  }
  detail::invoke_both([&] { ps = prepare(source, options.source_orientation, "source", source_waypoints); },
                      [&] { pt = prepare(target, options.target_orientation, "target", target_waypoints); });
  check_silhouette_landmarks(ps.mesh.silhouette, pt.mesh.silhouette);
  out.seconds.prepare = seconds_since(start);
  out.seconds.source_loops = ps.loops_seconds;
  out.seconds.source_reduction = ps.reduction_seconds;
  out.seconds.source_silhouette = ps.silhouette_seconds;
  out.seconds.target_loops = pt.loops_seconds;
  out.seconds.target_reduction = pt.reduction_seconds;
  out.seconds.target_silhouette = pt.silhouette_seconds;
  out.source = std::move(ps.mesh);
  out.target = std::move(pt.mesh);
  out.source_loops = std::move(ps.loops);
  out.target_loops = std::move(pt.loops);
  out.source_genus = int(out.source_loops.size());
  out.target_genus = int(out.target_loops.size());
  auto holes = [](const ParameterizedMesh& m) {
    return int(std::count_if(m.reduction.patches.begin(), m.reduction.patches.end(),
                             [](const ScaffoldPatch& p) { return p.hole != kInvalid; }));
  };
  out.source_holes = holes(out.source);
  out.target_holes = holes(out.target);
  out.silhouette_landmarks = options.silhouette_landmarks;

  if (!options.landmarks.empty() || !options.tunnels.empty() || (options.holes && !options.holes->empty()) ||
      (!options.holes && out.source_holes > 0 && out.target_holes > 0))
    add_landmarks(out, options);
  else if (!options.holes && out.source_holes + out.target_holes > 0)
    out.unpaired_holes = pair_holes_by_position(out.source.reduction, out.target.reduction).unpaired;

  const std::string mismatch = layout_mismatch(out.source.partition, out.target.partition);
  if (!mismatch.empty()) throw TopologyError("internal error: the two base partitions differ: " + mismatch);

  auto stage = std::chrono::steady_clock::now();
  align_sides(out.source, out.target);
  out.seconds.align = seconds_since(stage);
  for (const ParameterizedMesh* m : {&out.source, &out.target}) check_twin_sides(*m);

  stage = std::chrono::steady_clock::now();
  const auto embed = [&](ParameterizedMesh& m) {
    m.embedding = embed_patches(m.mesh(), m.partition);
    if (options.optimize_embeddings)
      optimize_embedding(m.mesh(), m.partition, m.embedding, options.embedding_optimization);
    build_locators(m);
  };
  detail::invoke_both([&] { embed(out.source); }, [&] { embed(out.target); });
  out.seconds.embedding_optimization =
      std::max(out.source.embedding.optimization_seconds, out.target.embedding.optimization_seconds);
  if (options.optimize_embeddings && options.optimize_composite) {
    out.composite = optimize_composite(out.source, out.target, options.composite_optimization);
    out.seconds.composite_optimization = out.composite.seconds;
  }
  out.seconds.embedding = seconds_since(stage);

  stage = std::chrono::steady_clock::now();
  out.metamesh = build_metamesh(out.source, out.target, options.metamesh);
  out.seconds.metamesh = seconds_since(stage);

  stage = std::chrono::steady_clock::now();
  map_both_ways(out);
  out.seconds.map = seconds_since(stage);
  out.seconds.total = seconds_since(start);
  return out;
}

}  // namespace genusmap
