// The map's quality figures (metamesh_quality.h), each on a case built to be bad: a face turned
// over, a squashed face, a part of the input the frame misses, a stretched map, a collapsed face;
// the share each should report is computed here from the construction. The good cases (the input
// against itself, a generated pair's map) pass, and the figures do not depend on the thread count.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/global_control.h>

#include "cross_parameterization.h"
#include "geometry.h"
#include "metamesh_quality.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;

namespace {

double face_area(const Mesh& mesh, Index f) {
  const Eigen::Vector3d a = mesh.position(mesh.vertex(3 * f)), b = mesh.position(mesh.vertex(3 * f + 1)),
                        c = mesh.position(mesh.vertex(3 * f + 2));
  return 0.5 * (b - a).cross(c - a).norm();
}

double total_area(const Mesh& mesh) {
  double sum = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f) sum += face_area(mesh, f);
  return sum;
}

/// `mesh` with every position p replaced by (p.x, p.y, p.z * z_scale).
Mesh scaled_z(const Mesh& mesh, double z_scale) {
  Mesh out = mesh;
  for (Index v = 0; v < out.num_vertices(); ++v) {
    Eigen::Vector3d p = out.position(v);
    p.z() *= z_scale;
    out.set_position(v, p);
  }
  return out;
}

bool names(const std::vector<std::string>& failures, const std::string& check) {
  return std::any_of(failures.begin(), failures.end(),
                     [&](const std::string& f) { return f.find(check) != std::string::npos; });
}

/// A flat n x n grid of unit squares in the plane z = 0, as a one-patch metamesh whose t = 1
/// positions are the t = 0 ones (an isometry); nothing on a scaffold.
Metamesh flat_metamesh(Index n) {
  std::vector<double> positions;
  for (Index j = 0; j <= n; ++j)
    for (Index i = 0; i <= n; ++i) positions.insert(positions.end(), {double(i), double(j), 0.0});
  std::vector<Index> triangles;
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) {
      const Index a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      triangles.insert(triangles.end(), {a, b, d, a, d, c});
    }
  Metamesh m;
  m.mesh = Mesh(positions, triangles);
  m.target = positions;
  m.source_scaffold_face.assign(m.mesh.num_faces(), 0);
  m.target_scaffold_face.assign(m.mesh.num_faces(), 0);
  m.partition.patches.resize(1);
  m.partition.face_patch.assign(m.mesh.num_faces(), 0);
  return m;
}

CrossParameterization generated_map() {
  Mesh source = make_genus_surface(1, 1200), target = make_genus_surface(2, 1500);
  source.build_corner_table();
  target.build_corner_table();
  return cross_parameterize(source, target);
}

}  // namespace

TEST_CASE("an input measured against itself has no fold, no sliver and full coverage", "[quality]") {
  const Mesh sphere = make_sphere(3);
  const EndQuality q = measure_end(sphere, sphere);
  CHECK(q.genus == 0);
  CHECK(q.faces == sphere.num_faces());
  CHECK(q.folded_area == 0);
  CHECK(q.sliver_faces == 0);
  CHECK(q.input_to_frame <= 1e-12);
  CHECK(q.frame_to_input <= 1e-12);
  CHECK(start_failures(q, 0).empty());
  CHECK(end_failures(q, 0).empty());
  // The genus is the frame's own: a sphere is not a torus.
  CHECK(names(end_failures(q, 1), "end genus 0 (target genus 1)"));
}

TEST_CASE("folded area is the share of the frame's area turned against the input", "[quality]") {
  const Mesh sphere = make_sphere(3);
  Mesh frame = sphere;
  const Index turned = 7;
  frame.flip_face(turned);
  const EndQuality q = measure_end(frame, sphere);
  CHECK(q.folded_area == Approx(face_area(sphere, turned) / total_area(sphere)).epsilon(1e-9));
  CHECK(q.folded_area > 0);
  CHECK(names(start_failures(q, 0), "start folded area"));
}

TEST_CASE("folded area on a fin thinner than the push: each face takes the side it faces", "[quality]") {
  // A sphere flattened to a disk 2e-7 thick (its diagonal is about 2.8, the push 2.8e-6): both sheets
  // of the frame lie in the mid-plane, where the two sides of the input are equally close. Taking
  // the nearest face alone would give each tie to the lower face index, on either side; with the
  // push every face finds the sheet it faces.
  const Mesh sphere = make_sphere(3);
  const Mesh fin = scaled_z(sphere, 1e-7);
  const Mesh flat = scaled_z(sphere, 0);
  CHECK(measure_end(flat, fin).folded_area == 0);
  // On a fin thicker than the push a face turned over is counted.
  const Mesh thick = scaled_z(sphere, 0.05);
  Mesh frame = thick;
  frame.flip_face(3);
  CHECK(measure_end(frame, thick).folded_area ==
        Approx(face_area(thick, 3) / total_area(thick)).epsilon(1e-9));
}

TEST_CASE("a metamesh with faces turned over at t = 1 fails the end's folded area", "[quality][map]") {
  const CrossParameterization map = generated_map();
  const MetameshQuality good = measure_metamesh(map.metamesh, map.source, map.target);
  // Every 40th face off both scaffolds whose corners no earlier pick moved: its first corner is
  // mirrored across the opposite edge at t = 1, which turns the face over (same area).
  Metamesh bad = map.metamesh;
  const Mesh& m = bad.mesh;
  std::vector<char> moved(m.num_vertices(), 0);
  auto at1 = [&](Index v) {
    return Eigen::Vector3d(bad.target[3 * std::size_t(v)], bad.target[3 * std::size_t(v) + 1],
                           bad.target[3 * std::size_t(v) + 2]);
  };
  double turned_area = 0, end_area = 0;
  std::size_t turned = 0;
  for (Index f = 0; f < m.num_faces(); ++f) {
    if (bad.target_scaffold_face[f] || bad.source_scaffold_face[f]) continue;
    const Index a = m.vertex(3 * f), b = m.vertex(3 * f + 1), c = m.vertex(3 * f + 2);
    const bool seam = bad.target_twin[a] != kInvalid || bad.source_twin[a] != kInvalid;
    if (f % 40 != 0 || seam || moved[a] || moved[b] || moved[c]) continue;
    const Eigen::Vector3d pa = at1(a), pb = at1(b), pc = at1(c);
    const Eigen::Vector3d axis = (pc - pb).normalized();
    const Eigen::Vector3d foot = pb + axis * axis.dot(pa - pb);
    const Eigen::Vector3d mirrored = 2 * foot - pa;
    for (int k = 0; k < 3; ++k) bad.target[3 * std::size_t(a) + k] = mirrored[k];
    moved[a] = moved[b] = moved[c] = 1;
    turned_area += 0.5 * (pb - pa).cross(pc - pa).norm();
    ++turned;
  }
  for (Index f = 0; f < m.num_faces(); ++f)
    if (!bad.target_scaffold_face[f]) {
      const Eigen::Vector3d pa = at1(m.vertex(3 * f)), pb = at1(m.vertex(3 * f + 1)),
                            pc = at1(m.vertex(3 * f + 2));
      end_area += 0.5 * (pb - pa).cross(pc - pa).norm();
    }
  REQUIRE(turned >= 10);
  const MetameshQuality q = measure_metamesh(bad, map.source, map.target);
  INFO("turned " << turned << " faces, " << 100 * turned_area / end_area << "% of the end's area");
  CHECK(q.end.folded_area >= good.end.folded_area + 0.9 * turned_area / end_area);
  CHECK(q.start.folded_area == 0);  // t = 0 is untouched
  CHECK(names(end_failures(q.end, map.target_genus), "end folded area"));
}

TEST_CASE("a squashed face is a sliver", "[quality]") {
  const Mesh sphere = make_sphere(3);
  Mesh frame = sphere;
  frame.build_corner_table();
  // Split face 0 at a point 1e-5 of the way from its edge 1-2 towards corner 0: the face on that
  // edge has two angles of about 1e-3 degrees, the other two are halves of the face.
  frame.split_face(0, 1e-5, 0.5, 0.5 - 1e-5);
  const EndQuality q = measure_end(frame, sphere);
  CHECK(q.faces == sphere.num_faces() + 2);
  CHECK(q.sliver_faces == Approx(1.0 / double(sphere.num_faces() + 2)).epsilon(1e-12));
  CHECK(q.folded_area == 0);  // the pieces lie in the face's plane
  CHECK(measure_end(sphere, sphere).sliver_faces == 0);
  EndQuality many = q;
  many.sliver_faces = 0.02;
  CHECK(names(end_failures(many, 0), "end sliver faces 2% (limit 1%)"));
}

TEST_CASE("coverage from the input's own samples finds a part the frame misses", "[quality]") {
  // The input has a spike of height h on one face; the frame is the input without it (the spike's
  // apex back in the face's plane). The frame's own samples all lie within the small face of the
  // input, so only the input's samples see the spike.
  Mesh frame = make_sphere(5);
  frame.build_corner_table();
  const Index f = 0;
  const Eigen::Vector3d a = frame.position(frame.vertex(0)), b = frame.position(frame.vertex(1)),
                        c = frame.position(frame.vertex(2));
  const Eigen::Vector3d normal = (b - a).cross(c - a).normalized();
  const Index apex = frame.split_face(f, 1.0 / 3, 1.0 / 3, 1.0 / 3);
  Mesh input = frame;
  const double h = 0.5;
  input.set_position(apex, frame.position(apex) + h * normal);
  const EndQuality q = measure_end(frame, input);
  const double diagonal = bounding_box_diagonal(input);
  CHECK(q.input_to_frame == Approx(h / diagonal).epsilon(1e-9));
  CHECK(q.frame_to_input < QualityLimits{}.end_coverage);
  const auto failures = end_failures(q, 0);
  CHECK(names(failures, "end coverage target to end"));
  CHECK(!names(failures, "end coverage end to target"));
  // The other way round the frame has the spike the input lacks: only the frame's samples see it.
  const EndQuality reverse = measure_end(input, frame);
  CHECK(reverse.frame_to_input == Approx(h / bounding_box_diagonal(frame)).epsilon(1e-9));
  CHECK(reverse.input_to_frame < QualityLimits{}.end_coverage);
}

TEST_CASE("composite distortion: 4 for an isometry, more for a stretch, infinite for a collapse",
          "[quality]") {
  Metamesh m = flat_metamesh(10);
  CompositeDistortion d = composite_distortion(m);
  CHECK(d.faces == 200);
  CHECK(d.degenerate == 0);
  CHECK(d.mean == Approx(4).epsilon(1e-12));
  CHECK(d.p95 == Approx(4).epsilon(1e-12));
  CHECK(d.max == Approx(4).epsilon(1e-12));

  // Stretched twice along x: scaled back to the same area the singular values are sqrt(2) and
  // 1 / sqrt(2), so E = 2 + 1/2 + 1/2 + 2 = 5 on every face.
  Metamesh stretched = m;
  for (Index v = 0; v < m.mesh.num_vertices(); ++v) stretched.target[3 * std::size_t(v)] *= 2;
  d = composite_distortion(stretched);
  CHECK(d.mean == Approx(5).epsilon(1e-12));
  CHECK(d.p95 == Approx(5).epsilon(1e-12));
  CHECK(d.max == Approx(5).epsilon(1e-12));

  // One inner vertex moved inside the plane: its six faces (3% of the area) are distorted, the
  // total area is the same, so the 95th percentile stays at 4 while the mean and max rise.
  Metamesh local = m;
  const Index inner = 5 * 11 + 5;
  local.target[3 * std::size_t(inner)] += 0.45;
  local.target[3 * std::size_t(inner) + 1] += 0.3;
  std::vector<PatchDistortion> patches;
  d = composite_distortion(local, &patches);
  CHECK(d.p95 == Approx(4).epsilon(1e-9));
  CHECK(d.max > 4.5);
  CHECK(d.mean > 4 + 1e-3);
  REQUIRE(patches.size() == 1);
  CHECK(patches[0].dirichlet_mean == Approx(d.mean).epsilon(1e-12));
  CHECK(patches[0].dirichlet_max == d.max);

  // That vertex onto its neighbour at t = 1: the two faces on their edge collapse. They are counted
  // apart, the maximum is infinite, the mean stays that of the others.
  Metamesh collapsed = m;
  for (int k = 0; k < 3; ++k)
    collapsed.target[3 * std::size_t(inner) + k] = collapsed.target[3 * std::size_t(inner + 1) + k];
  d = composite_distortion(collapsed, &patches);
  CHECK(d.degenerate == 2);
  CHECK(patches[0].degenerate == 2);
  CHECK(std::isinf(d.max));
  CHECK(std::isfinite(d.mean));
  CHECK(std::isfinite(patches[0].dirichlet_max));
  // Faces on a scaffold are not measured.
  Metamesh scaffold = collapsed;
  std::fill(scaffold.target_scaffold_face.begin(), scaffold.target_scaffold_face.begin() + 100, 1);
  CHECK(composite_distortion(scaffold).faces == 100);
}

TEST_CASE(
    "a generated pair's map: t = 0 is the source, both ends keep their genus, figures are "
    "thread-count independent",
    "[quality][map]") {
  const CrossParameterization map = generated_map();
  const MetameshQuality q = measure_metamesh(map.metamesh, map.source, map.target);
  CHECK(q.start.genus == map.source_genus);
  CHECK(q.end.genus == map.target_genus);
  CHECK(q.start.folded_area == 0);
  CHECK(q.start.distance() <= 1e-6);
  CHECK(start_failures(q.start, map.source_genus).empty());
  CHECK(q.end.distance() <= 0.01);
  CHECK(q.metamesh_ratio == double(map.metamesh.mesh.num_vertices()) /
                                double(std::max(map.source.input_vertices, map.target.input_vertices)));
  CHECK(q.composite.faces > 0);
  CHECK(q.composite.mean >= 4 - 1e-9);
  CHECK(q.composite.p95 >= 4 - 1e-9);
  CHECK(q.composite.max >= q.composite.p95);
  CHECK(q.patches.size() == map.metamesh.partition.patches.size());
  CHECK(q.source_distance == q.start.distance());
  CHECK(q.target_to_metamesh == q.end.input_to_frame);
  INFO("end folded " << q.end.folded_area << ", slivers " << q.end.sliver_faces << ", coverage "
                     << q.end.input_to_frame << " / " << q.end.frame_to_input << ", distortion mean "
                     << q.composite.mean);

  MetameshQuality one;
  {
    const tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = measure_metamesh(map.metamesh, map.source, map.target);
  }
  for (const auto& [a, b] : {std::pair{&one.start, &q.start}, std::pair{&one.end, &q.end}}) {
    CHECK(a->genus == b->genus);
    CHECK(a->folded_area == b->folded_area);
    CHECK(a->sliver_faces == b->sliver_faces);
    CHECK(a->input_to_frame == b->input_to_frame);
    CHECK(a->frame_to_input == b->frame_to_input);
  }
  CHECK(one.composite.mean == q.composite.mean);
  CHECK(one.composite.p95 == q.composite.p95);
  CHECK(one.composite.max == q.composite.max);
}

TEST_CASE("the metamesh ratio grows with a metamesh refined past what the inputs need", "[quality][map]") {
  Mesh source = make_genus_surface(0, 1000), target = make_genus_surface(0, 800);
  source.build_corner_table();
  target.build_corner_table();
  CrossParameterizationOptions options;
  options.metamesh.max_passes = 0;  // the source's connectivity: at most a few vertices more
  const CrossParameterization plain = cross_parameterize(source, target, options);
  options.metamesh.max_passes = 48;
  options.metamesh.tolerance = 2e-4;  // chases the target far below its own resolution
  const CrossParameterization dense = cross_parameterize(source, target, options);
  const double larger = std::max(plain.source.input_vertices, plain.target.input_vertices);
  const double plain_ratio = measure_metamesh(plain.metamesh, plain.source, plain.target).metamesh_ratio;
  const double dense_ratio = measure_metamesh(dense.metamesh, dense.source, dense.target).metamesh_ratio;
  CHECK(plain_ratio == plain.metamesh.mesh.num_vertices() / larger);
  CHECK(plain_ratio < 1.5);
  CHECK(dense_ratio == dense.metamesh.mesh.num_vertices() / larger);
  CHECK(dense_ratio > 2);  // over the map-quality issue's budget of 2
}

TEST_CASE("failed checks are named with their figure and limit", "[quality]") {
  EndQuality end;
  end.genus = 1;
  end.folded_area = 0.101;
  end.sliver_faces = 0.005;
  end.input_to_frame = 0.0125;
  end.frame_to_input = 0.001;
  const auto failures = end_failures(end, 1);
  REQUIRE(failures.size() == 2);
  CHECK(failures[0] == "end folded area 10.1% (limit 0.1%)");
  CHECK(failures[1] == "end coverage target to end 1.25% of the target's diagonal (limit 0.5%)");
  EndQuality start;
  start.genus = -1;
  start.input_to_frame = 2e-6;
  const auto start_failed = start_failures(start, 2);
  REQUIRE(start_failed.size() == 2);
  CHECK(start_failed[0] == "start frame not a connected manifold surface (source genus 2)");
  CHECK(start_failed[1] == "start distance 2e-06 of the source's diagonal (limit 1e-06)");
  // An open input: the frame must have its holes, no more and no fewer.
  EndQuality open = end;
  open.folded_area = open.input_to_frame = 0;
  open.holes = 2;
  CHECK(end_failures(open, 1, {}, 2).empty());
  CHECK(names(end_failures(open, 1, {}, 3), "end holes 2 (target holes 3)"));
  CHECK(names(end_failures(open, 1), "end holes 2 (target holes 0)"));
  EndQuality open_start;
  open_start.genus = 2;
  CHECK(names(start_failures(open_start, 2, {}, 1), "start holes 0 (source holes 1)"));
  // Limits are the caller's to tighten.
  QualityLimits strict;
  strict.end_sliver_faces = 0.001;
  CHECK(names(end_failures(end, 1, strict), "end sliver faces 0.5% (limit 0.1%)"));
}
