// OpenVDB level-set morph, the peer baseline of the morph benchmark (see openvdb_morph.h).
#include "openvdb_morph.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetMorph.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include "bench_timing.h"
#include "spatial_index.h"

namespace {

using genusmap::bench::Clock;
using genusmap::bench::seconds_since;

constexpr float kHalfWidth = 3.0f;  // openvdb::LEVEL_SET_HALF_WIDTH, in voxels

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  void add(const genusmap::Mesh& mesh) {
    for (genusmap::Index v = 0; v < mesh.num_vertices(); ++v) {
      lo = lo.cwiseMin(mesh.position(v));
      hi = hi.cwiseMax(mesh.position(v));
    }
  }
};

openvdb::FloatGrid::Ptr level_set(const genusmap::Mesh& mesh, const openvdb::math::Transform& xform) {
  std::vector<openvdb::Vec3s> points(mesh.num_vertices());
  for (genusmap::Index v = 0; v < mesh.num_vertices(); ++v)
    points[v] = openvdb::Vec3s(float(mesh.x()[v]), float(mesh.y()[v]), float(mesh.z()[v]));
  const auto tris = mesh.triangles();
  std::vector<openvdb::Vec3I> triangles(mesh.num_faces());
  for (genusmap::Index f = 0; f < mesh.num_faces(); ++f)
    triangles[f] = openvdb::Vec3I(tris[3 * f], tris[3 * f + 1], tris[3 * f + 2]);
  return openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(xform, points, triangles, kHalfWidth);
}

// The mesh with every point p moved to scale p + offset.
genusmap::Mesh transformed(const genusmap::Mesh& mesh, double scale, const Eigen::Vector3d& offset) {
  std::vector<double> positions(3 * std::size_t(mesh.num_vertices()));
  for (genusmap::Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3d p = scale * mesh.position(v) + offset;
    std::copy(p.data(), p.data() + 3, positions.begin() + 3 * std::ptrdiff_t(v));
  }
  return genusmap::Mesh(positions, mesh.triangles());
}

std::vector<double> packed_positions(const genusmap::Mesh& mesh) {
  std::vector<double> xyz(3 * std::size_t(mesh.num_vertices()));
  for (genusmap::Index v = 0; v < mesh.num_vertices(); ++v) {
    xyz[3 * std::size_t(v)] = mesh.x()[v];
    xyz[3 * std::size_t(v) + 1] = mesh.y()[v];
    xyz[3 * std::size_t(v) + 2] = mesh.z()[v];
  }
  return xyz;
}

// Two-sided Hausdorff distance sampled at the vertices: short by at most half an edge, which the
// settling time absorbs.
double hausdorff_distance(const genusmap::Mesh& a, const genusmap::Mesh& b) {
  return std::max(genusmap::max_distance(packed_positions(a), genusmap::TriangleTree3(b)),
                  genusmap::max_distance(packed_positions(b), genusmap::TriangleTree3(a)));
}

struct Extracted {
  std::size_t vertices = 0, triangles = 0, quads = 0;
  std::size_t faces() const { return triangles + 2 * quads; }
  // V - E + F, each edge shared by two polygons (volumeToMesh of a closed narrow band).
  long euler_characteristic() const {
    return long(vertices) - long(3 * triangles + 4 * quads) / 2 + long(triangles + quads);
  }
};

Extracted extract(const openvdb::FloatGrid& grid) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, triangles, quads, /*isovalue=*/0.0, /*adaptivity=*/0.0);
  return {points.size(), triangles.size(), quads.size()};
}

// Largest |phi_source - phi_target| near the source's surface, in voxels. Outside the target's
// band its value is clamped to +-background, so a missed part shows up as up to 3 voxels.
double mismatch_voxels(const openvdb::FloatGrid& source, const openvdb::FloatGrid& target) {
  const double dx = source.voxelSize()[0];
  auto target_values = target.getConstAccessor();
  double worst = 0;
  for (auto it = source.cbeginValueOn(); it; ++it) {
    if (std::abs(*it) > dx) continue;
    worst = std::max(worst, double(std::abs(*it - target_values.getValue(it.getCoord()))));
  }
  return worst / dx;
}

}  // namespace

LevelSetMorphTiming openvdb_level_set_morph(const genusmap::Mesh& source, const genusmap::Mesh& target,
                                            int frames, double voxel_fraction, LevelSetFit fit) {
  assert(frames >= 1 && voxel_fraction > 0 && voxel_fraction <= 0.5);
  assert(source.num_faces() > 0 && target.num_faces() > 0);
  openvdb::initialize();  // idempotent; registers the grid types
  LevelSetMorphTiming timing;
  timing.frames = frames;

  auto stage = Clock::now();
  Box source_box, target_box;
  source_box.add(source);
  target_box.add(target);
  genusmap::Mesh fitted;
  if (fit == LevelSetFit::target_onto_source) {
    // Same box centre and diagonal as the source.
    timing.target_scale = (source_box.hi - source_box.lo).norm() / (target_box.hi - target_box.lo).norm();
    const Eigen::Vector3d offset =
        0.5 * (source_box.lo + source_box.hi - timing.target_scale * (target_box.lo + target_box.hi));
    fitted = transformed(target, timing.target_scale, offset);
    target_box = Box{};
    target_box.add(fitted);
  }
  const genusmap::Mesh& goal_mesh = fit == LevelSetFit::target_onto_source ? fitted : target;
  // The union box (after the fit), not the larger of the two diagonals: the grid must cover both.
  const double diagonal =
      (source_box.lo.cwiseMin(target_box.lo) - source_box.hi.cwiseMax(target_box.hi)).norm();
  timing.voxel_size = voxel_fraction * diagonal;
  timing.gap_voxels = hausdorff_distance(source, goal_mesh) / timing.voxel_size;
  // Level-set time to close the widest gap at the band-limited front speed of kHalfWidth voxels per
  // unit, then 8 units to settle (see the header).
  timing.time_span = timing.gap_voxels / kHalfWidth + 8.0;
  timing.time_span_s = seconds_since(stage);

  const auto start = Clock::now();
  // One transform for both grids: LevelSetMorphing then reads the target voxel by voxel instead of
  // interpolating it.
  const auto xform = openvdb::math::Transform::createLinearTransform(timing.voxel_size);
  stage = Clock::now();
  openvdb::FloatGrid::Ptr phi = level_set(source, *xform);
  const openvdb::FloatGrid::Ptr goal = level_set(goal_mesh, *xform);
  timing.to_level_set_s = seconds_since(stage);

  openvdb::tools::LevelSetMorphing<openvdb::FloatGrid> morph(*phi, *goal);
  timing.faces_per_frame.reserve(frames);
  timing.cfl_steps_per_frame.reserve(frames);
  Extracted frame;
  for (int k = 1; k <= frames; ++k) {
    const float t0 = float(timing.time_span * (k - 1) / frames), t1 = float(timing.time_span * k / frames);
    stage = Clock::now();
    timing.cfl_steps_per_frame.push_back(morph.advect(t0, t1));
    timing.cfl_steps += timing.cfl_steps_per_frame.back();
    timing.morph_s += seconds_since(stage);

    stage = Clock::now();
    frame = extract(*phi);
    timing.to_mesh_s += seconds_since(stage);
    timing.faces_per_frame.push_back(frame.faces());
    timing.output_faces += frame.faces();
  }
  timing.total_s = seconds_since(start);
  timing.final_euler_characteristic = frame.euler_characteristic();
  timing.final_mismatch_voxels = mismatch_voxels(*phi, *goal);
  return timing;
}
