#include "metamesh_quality.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <utility>

#include <Eigen/Geometry>

#include "geometry.h"
#include "parallel_tasks.h"
#include "patch_embedding.h"
#include "portable_math.h"
#include "reductions.h"
#include "spatial_index.h"
#include "weld.h"

namespace genusmap {

namespace {

std::vector<Index> faces_where(Index count, auto&& keep) {
  std::vector<Index> faces;
  for (Index f = 0; f < count; ++f)
    if (keep(f)) faces.push_back(f);
  return faces;
}

std::array<Eigen::Vector3d, 3> corners(const Mesh& mesh, Index f) {
  return {mesh.position(mesh.vertex(3 * f)), mesh.position(mesh.vertex(3 * f + 1)),
          mesh.position(mesh.vertex(3 * f + 2))};
}

/// n evenly spread picks among `count` points starting at point `first` of `from` (3 doubles each).
void pick_evenly(std::span<const double> from, std::size_t first, std::size_t count, std::size_t n,
                 std::vector<double>& to) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t p = first + i * count / n;
    to.insert(to.end(), {from[3 * p], from[3 * p + 1], from[3 * p + 2]});
  }
}

/// surface_samples() of `faces`, at most kCoverageSamples points: all of them when they fit, else
/// the preferred category (the vertices, or the centroids and midpoints) first and the other with
/// what is left, each evenly spread when it does not fit whole.
std::vector<double> coverage_samples(const Mesh& mesh, std::span<const Index> faces, bool vertices_first) {
  std::vector<double> all = surface_samples(mesh, faces);
  const std::size_t n = all.size() / 3;
  if (n <= kCoverageSamples) return all;
  // surface_samples lists the vertices of the listed faces first.
  std::vector<char> used(mesh.num_vertices(), 0);
  const auto mark = [&](Index f) {
    for (int k = 0; k < 3; ++k) used[mesh.vertex(3 * f + k)] = 1;
  };
  if (faces.empty())
    for (Index f = 0; f < mesh.num_faces(); ++f) mark(f);
  else
    for (const Index f : faces) mark(f);
  const auto vertices = std::size_t(std::count(used.begin(), used.end(), 1));
  const std::array<std::pair<std::size_t, std::size_t>, 2> blocks = {
      vertices_first ? std::pair{std::size_t{0}, vertices} : std::pair{vertices, n - vertices},
      vertices_first ? std::pair{vertices, n - vertices} : std::pair{std::size_t{0}, vertices}};
  std::vector<double> picked;
  picked.reserve(3 * kCoverageSamples);
  std::size_t left = kCoverageSamples;
  for (const auto& [first, count] : blocks) {
    const std::size_t take = std::min(count, left);
    pick_evenly(all, first, count, take, picked);
    left -= take;
  }
  return picked;
}

double min_angle(const std::array<Eigen::Vector3d, 3>& p) {
  double smallest = std::numbers::pi;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
    // atan2 of |u x v| and u . v is accurate for needles, where acos of the cosine is not.
    smallest = std::min(smallest, portable::atan2(u.cross(v).norm(), u.dot(v)));
  }
  return smallest;
}

/// The frame's folded area share and sliver share against the input's tree. Summed as
/// numeric::deterministic_sums does (per fixed block, then in block order), with one search hint
/// per block: a frame's faces run along its surface.
void fold_and_slivers(const Mesh& frame, const TriangleTree3& input_tree, const Mesh& input,
                      double input_diagonal, EndQuality& q) {
  const Index nf = frame.num_faces();
  q.faces = nf;
  if (nf == 0) return;
  const double push = 1e-6 * input_diagonal;
  const double limit = std::numbers::pi / 180;
  struct Partial {
    double area = 0, folded = 0, slivers = 0;
  };
  std::vector<Partial> partial(numeric::num_blocks(nf));
  numeric::for_blocks(nf, [&](std::size_t begin, std::size_t end) {
    Partial sum;
    Index hint = kInvalid;
    for (std::size_t f = begin; f < end; ++f) {
      const auto p = corners(frame, Index(f));
      sum.slivers += min_angle(p) < limit ? 1.0 : 0.0;
      const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
      const double twice_area = n.norm();
      if (!(twice_area > 0)) continue;
      sum.area += twice_area;
      const Eigen::Vector3d query = (p[0] + p[1] + p[2]) / 3 + (push / twice_area) * n;
      const TriangleTree3::Hit hit = input_tree.closest(query, hint);
      if (hit.face == kInvalid) continue;
      const auto q3 = corners(input, hit.face);
      const Eigen::Vector3d m = (q3[1] - q3[0]).cross(q3[2] - q3[0]);
      if (n.dot(m) < 0) sum.folded += twice_area;
    }
    partial[begin / numeric::kBlock] = sum;
  });
  double area = 0, folded = 0, slivers = 0;
  for (const Partial& b : partial) {
    area += b.area;
    folded += b.folded;
    slivers += b.slivers;
  }
  q.folded_area = area > 0 ? folded / area : 0;
  q.sliver_faces = slivers / nf;
}

/// The metamesh at t = 1 as a mesh (its connectivity, the target positions).
Mesh at_target(const Metamesh& metamesh) {
  Mesh out = metamesh.mesh;
  for (Index v = 0; v < out.num_vertices(); ++v)
    out.set_position(v, {metamesh.target[3 * std::size_t(v)], metamesh.target[3 * std::size_t(v) + 1],
                         metamesh.target[3 * std::size_t(v) + 2]});
  return out;
}

/// A face whose area is below 1e-10 of its longest edge squared (a needle, angle ~1e-10 rad) has an
/// energy that only says it collapsed.
bool collapsed(const std::array<Eigen::Vector3d, 3>& p) {
  const double l2 =
      std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm(), (p[0] - p[2]).squaredNorm()});
  return (p[1] - p[0]).cross(p[2] - p[0]).norm() <= 1e-10 * l2;
}

double triangle_area(const std::array<Eigen::Vector3d, 3>& p) {
  return 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
}

std::string percent(double share) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g%%", 100 * share);
  return text;
}

std::string genus_failure(const char* end, int genus, const char* role, int wanted) {
  const std::string figure =
      genus < 0 ? std::string(" frame not a connected manifold surface") : " genus " + std::to_string(genus);
  return end + figure + " (" + role + " genus " + std::to_string(wanted) + ")";
}

std::string holes_failure(const char* end, int holes, const char* role, int wanted) {
  return std::string(end) + " holes " + std::to_string(holes) + " (" + role + " holes " +
         std::to_string(wanted) + ")";
}

}  // namespace

EndQuality measure_end(const Mesh& frame, const Mesh& input, std::span<const Index> input_faces) {
  EndQuality q;
  q.topology = validate_mesh(frame);
  const TopologyReport& r = q.topology;
  q.genus = r.manifold() && r.components == 1 && r.genus ? *r.genus : -1;
  q.holes = q.genus >= 0 ? int(r.boundary_loops) : -1;
  const double diagonal = bounding_box_diagonal(input);
  if (!(diagonal > 0)) return q;
  detail::invoke_both(
      [&] {
        const TriangleTree3 input_tree(input, input_faces);
        q.frame_to_input = max_distance(coverage_samples(frame, {}, false), input_tree) / diagonal;
        fold_and_slivers(frame, input_tree, input, diagonal, q);
      },
      [&] {
        const TriangleTree3 frame_tree(frame);
        q.input_to_frame = max_distance(coverage_samples(input, input_faces, true), frame_tree) / diagonal;
      });
  return q;
}

Mesh metamesh_frame(const Metamesh& metamesh, bool at_target) {
  const Mesh& m = metamesh.mesh;
  std::vector<double> positions(3 * std::size_t(m.num_vertices()));
  for (Index v = 0; v < m.num_vertices(); ++v) {
    const Eigen::Vector3d p = m.position(v);
    for (int k = 0; k < 3; ++k)
      positions[3 * std::size_t(v) + k] = at_target ? metamesh.target[3 * std::size_t(v) + k] : p[k];
  }
  const auto& scaffold = at_target ? metamesh.target_scaffold_face : metamesh.source_scaffold_face;
  std::vector<Index> triangles;
  for (Index f = 0; f < m.num_faces(); ++f)
    if (!scaffold[f])
      for (int k = 0; k < 3; ++k) triangles.push_back(m.vertex(3 * f + k));
  weld_exact_duplicates(positions, triangles, true);
  remove_unreferenced_vertices(positions, triangles);
  return Mesh(positions, triangles);
}

CompositeDistortion composite_distortion(const Metamesh& metamesh, std::vector<PatchDistortion>* patches) {
  const Mesh& meta0 = metamesh.mesh;
  const Mesh meta1 = at_target(metamesh);
  const std::vector<Index> measured = faces_where(meta0.num_faces(), [&](Index f) {
    return !metamesh.source_scaffold_face[f] && !metamesh.target_scaffold_face[f];
  });
  double area0 = 0, area1 = 0;
  numeric::deterministic_sums(
      measured.size(),
      [&](std::size_t i) {
        return std::pair{triangle_area(corners(meta0, measured[i])),
                         triangle_area(corners(meta1, measured[i]))};
      },
      area0, area1);
  const double scale = area1 > 0 ? std::sqrt(area0 / area1) : 1.0;
  // Per measured face: its energy (infinite when degenerate) and its area at t = 0.
  std::vector<std::pair<double, double>> energy(measured.size());
  numeric::for_rows(measured.size(), [&](std::size_t i) {
    const Index f = measured[i];
    const auto p0 = corners(meta0, f);
    auto p1 = corners(meta1, f);
    for (auto& p : p1) p *= scale;
    double e = symmetric_dirichlet(p0[0], p0[1], p0[2], p1[0], p1[1], p1[2]);
    if (!std::isfinite(e) || collapsed(p0) || collapsed(p1)) e = std::numeric_limits<double>::infinity();
    energy[i] = {e, triangle_area(p0)};
  });

  CompositeDistortion c;
  c.faces = measured.size();
  if (patches) patches->assign(metamesh.partition.patches.size(), {});
  std::vector<double> patch_weight(patches ? patches->size() : 0, 0);
  double weight = 0, sum = 0;
  for (std::size_t i = 0; i < measured.size(); ++i) {  // in face order: the same sums on any thread count
    const auto [e, w] = energy[i];
    PatchDistortion* patch = patches ? &(*patches)[metamesh.partition.face_patch[measured[i]]] : nullptr;
    if (std::isinf(e)) {
      ++c.degenerate;
      if (patch) ++patch->degenerate;
      continue;
    }
    sum += w * e;
    weight += w;
    c.max = std::max(c.max, e);
    if (patch) {
      patch->dirichlet_mean += w * e;
      patch_weight[metamesh.partition.face_patch[measured[i]]] += w;
      patch->dirichlet_max = std::max(patch->dirichlet_max, e);
    }
  }
  if (weight > 0) c.mean = sum / weight;
  if (patches)
    for (std::size_t p = 0; p < patches->size(); ++p)
      if (patch_weight[p] > 0) (*patches)[p].dirichlet_mean /= patch_weight[p];

  // The area-weighted 95th percentile of the finite energies.
  std::erase_if(energy, [](const auto& e) { return std::isinf(e.first); });
  std::sort(energy.begin(), energy.end());
  double below = 0;
  for (const auto& [e, w] : energy) {
    below += w;
    c.p95 = e;
    if (below >= 0.95 * weight) break;
  }
  if (c.degenerate > 0) c.max = std::numeric_limits<double>::infinity();
  return c;
}

double metamesh_ratio(const Metamesh& metamesh, const ParameterizedMesh& source,
                      const ParameterizedMesh& target) {
  const Index larger = std::max(source.input_vertices, target.input_vertices);
  return larger > 0 ? double(metamesh.mesh.num_vertices()) / double(larger) : 0;
}

MetameshQuality measure_metamesh(const Metamesh& metamesh, const ParameterizedMesh& source,
                                 const ParameterizedMesh& target) {
  MetameshQuality q;
  const auto surface = [](const ParameterizedMesh& m) {
    return faces_where(m.mesh().num_faces(), [&](Index f) { return !m.reduction.scaffold_face[f]; });
  };
  detail::invoke_both(
      [&] { q.start = measure_end(metamesh_frame(metamesh, false), source.mesh(), surface(source)); },
      [&] { q.end = measure_end(metamesh_frame(metamesh, true), target.mesh(), surface(target)); });
  q.metamesh_ratio = metamesh_ratio(metamesh, source, target);
  q.composite = composite_distortion(metamesh, &q.patches);
  q.source_distance = q.start.distance();
  q.target_to_metamesh = q.end.input_to_frame;
  q.metamesh_to_target = q.end.frame_to_input;
  return q;
}

std::vector<std::string> start_failures(const EndQuality& start, int source_genus,
                                        const QualityLimits& limits, int source_holes) {
  std::vector<std::string> failed;
  if (start.genus != source_genus)
    failed.push_back(genus_failure("start", start.genus, "source", source_genus));
  else if (start.holes != source_holes)
    failed.push_back(holes_failure("start", start.holes, "source", source_holes));
  if (!(start.distance() <= limits.start_distance)) {
    char text[96];
    std::snprintf(text, sizeof text, "start distance %.3g of the source's diagonal (limit %.3g)",
                  start.distance(), limits.start_distance);
    failed.emplace_back(text);
  }
  if (!(start.folded_area <= limits.start_folded_area))
    failed.push_back("start folded area " + percent(start.folded_area) + " (limit " +
                     percent(limits.start_folded_area) + ")");
  return failed;
}

std::vector<std::string> end_failures(const EndQuality& end, int target_genus, const QualityLimits& limits,
                                      int target_holes) {
  std::vector<std::string> failed;
  if (end.genus != target_genus)
    failed.push_back(genus_failure("end", end.genus, "target", target_genus));
  else if (end.holes != target_holes)
    failed.push_back(holes_failure("end", end.holes, "target", target_holes));
  auto check = [&](const char* name, double figure, double limit, const char* unit) {
    if (!(figure <= limit))
      failed.push_back(std::string("end ") + name + " " + percent(figure) + unit + " (limit " +
                       percent(limit) + ")");
  };
  check("folded area", end.folded_area, limits.end_folded_area, "");
  check("sliver faces", end.sliver_faces, limits.end_sliver_faces, "");
  check("coverage target to end", end.input_to_frame, limits.end_coverage, " of the target's diagonal");
  check("coverage end to target", end.frame_to_input, limits.end_coverage, " of the target's diagonal");
  return failed;
}

}  // namespace genusmap
