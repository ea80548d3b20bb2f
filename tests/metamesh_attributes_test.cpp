// Both inputs' attributes on the metamesh and in the morph's parts (transfer_attributes,
// morph_animation). The inputs carry generated box-projected UVs (box_projected_attributes): a UV
// there is an affine function of the position within each of six atlas slots, and the colour is
// an affine function of the position everywhere. So the right value at any point is known: at
// t = 0 every metamesh corner must hold the projection of its position in the slot of the source
// face it lies in (to rounding), at t = 1 the projection of its position on the target, and the
// three corners of a face one slot (a face never spans a UV seam).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "cross_parameterization.h"
#include "metamesh_attributes.h"
#include "morph.h"
#include "morph_scene.h"
#include "procedural.h"
#include "spatial_index.h"

using namespace genusmap;

namespace {

/// The box projection of box_projected_attributes(), given the slot.
struct BoxProjection {
  Eigen::Vector3d lo, extent;
  explicit BoxProjection(const Mesh& mesh) {
    lo = mesh.position(0);
    Eigen::Vector3d hi = lo;
    for (Index v = 1; v < mesh.num_vertices(); ++v) {
      lo = lo.cwiseMin(mesh.position(v));
      hi = hi.cwiseMax(mesh.position(v));
    }
    extent = hi - lo;
  }
  static int slot_of(double u, double v) {
    return std::clamp(int(3 * u), 0, 2) + 3 * std::clamp(int(2 * v), 0, 1);
  }
  Eigen::Vector2d uv(int slot, const Eigen::Vector3d& p) const {
    const int axis = slot / 2, i = (axis + 1) % 3, j = (axis + 2) % 3;
    const Eigen::Vector3d s = (p - lo).cwiseQuotient(extent);
    return {(slot % 3 + 0.02 + 0.96 * s[i]) / 3, (slot / 3 + 0.02 + 0.96 * s[j]) / 2};
  }
  Eigen::Vector3d color(const Eigen::Vector3d& p) const {
    return (p - lo).cwiseQuotient(extent).cwiseMax(0.0).cwiseMin(1.0);
  }
};

Eigen::Vector3d at(std::span<const double> xyz, Index v) {
  return {xyz[3 * std::size_t(v)], xyz[3 * std::size_t(v) + 1], xyz[3 * std::size_t(v) + 2]};
}

/// The target's charts as transfer_attributes splits them (faces joined across edges whose ends
/// carry equal UVs), each with a tree of its faces, and one tree of all: which chart a point at
/// t = 1 reads (its nearest face's), and whether a point lies in a given chart.
struct Charts {
  std::vector<Index> chart;  ///< per target face
  std::vector<TriangleTree3> trees;
  TriangleTree3 all;
  double diagonal = 0;
  Charts(const Mesh& mesh, const SurfaceAttributes& a) : all(mesh) {
    std::vector<Index> parent(mesh.num_faces());
    for (Index f = 0; f < mesh.num_faces(); ++f) parent[f] = f;
    auto root = [&](Index f) {
      while (parent[f] != f) f = parent[f] = parent[parent[f]];
      return f;
    };
    auto same_uv = [&](Index c, Index d) {
      return a.uv[0][2 * c] == a.uv[0][2 * d] && a.uv[0][2 * c + 1] == a.uv[0][2 * d + 1];
    };
    for (Index c = 0; c < mesh.num_corners(); ++c) {
      const Index o = mesh.opposite(c);
      if (o == kInvalid) continue;
      if (same_uv(Mesh::next(c), Mesh::prev(o)) && same_uv(Mesh::prev(c), Mesh::next(o)))
        parent[root(Mesh::face(c))] = root(Mesh::face(o));
    }
    std::vector<Index> id(mesh.num_faces(), kInvalid);
    std::vector<std::vector<Index>> faces;
    chart.resize(mesh.num_faces());
    for (Index f = 0; f < mesh.num_faces(); ++f) {
      Index& r = id[root(f)];
      if (r == kInvalid) r = Index(faces.size()), faces.emplace_back();
      chart[f] = r;
      faces[r].push_back(f);
    }
    for (const auto& list : faces) trees.emplace_back(mesh, list);
    Eigen::Vector3d lo = mesh.position(0), hi = lo;
    for (Index v = 1; v < mesh.num_vertices(); ++v) {
      lo = lo.cwiseMin(mesh.position(v));
      hi = hi.cwiseMax(mesh.position(v));
    }
    diagonal = (hi - lo).norm();
  }
  /// Whether metamesh face f's corners at t = 1 all lie in the chart of its centroid.
  bool in_one_chart(const Metamesh& m, Index f) const {
    Eigen::Vector3d corner[3], centroid{0, 0, 0};
    for (int k = 0; k < 3; ++k) centroid += (corner[k] = at(m.target, m.mesh.vertex(3 * f + k))) / 3;
    const TriangleTree3& tree = trees[chart[all.closest(centroid).face]];
    for (const Eigen::Vector3d& p : corner)
      if ((tree.closest(p).point - p).norm() > 1e-12 * diagonal) return false;
    return true;
  }
};

/// How one end's values on the metamesh agree with the projection.
struct EndAgreement {
  std::size_t faces = 0, exact_faces = 0, mixed_slot_faces = 0, seam_vertices = 0;
  std::size_t one_chart_faces = 0, one_chart_inexact = 0;  ///< with `charts`: corners in one chart
  double worst_uv = 0, worst_color = 0;                    ///< over the exact faces' corners
};

EndAgreement agreement(const Metamesh& m, std::span<const double> positions, const BoxProjection& box,
                       const std::vector<double>& uv, const std::vector<double>& color,
                       const std::vector<char>& skip_face, const Charts* charts = nullptr) {
  EndAgreement out;
  std::vector<int> vertex_slot(m.mesh.num_vertices(), -1);
  std::vector<char> seam(m.mesh.num_vertices(), 0);
  for (Index f = 0; f < m.mesh.num_faces(); ++f) {
    if (skip_face[f]) continue;
    ++out.faces;
    const int slot = BoxProjection::slot_of(uv[6 * f], uv[6 * f + 1]);
    bool one_slot = true, exact = true;
    double worst_uv = 0, worst_color = 0;
    for (int k = 0; k < 3; ++k) {
      const Index c = 3 * f + k, v = m.mesh.vertex(c);
      const Eigen::Vector2d got(uv[2 * c], uv[2 * c + 1]);
      if (BoxProjection::slot_of(got.x(), got.y()) != slot) one_slot = false;
      const Eigen::Vector3d p = at(positions, v);
      const double e = (got - box.uv(slot, p)).norm();
      worst_uv = std::max(worst_uv, e);
      if (e > 1e-9) exact = false;
      const Eigen::Vector3d rgb(color[4 * c], color[4 * c + 1], color[4 * c + 2]);
      worst_color = std::max(worst_color, (rgb - box.color(p)).norm());
      if ((rgb - box.color(p)).norm() > 1e-9) exact = false;
      if (vertex_slot[v] >= 0 && vertex_slot[v] != slot) seam[v] = 1;
      vertex_slot[v] = slot;
    }
    if (!one_slot) ++out.mixed_slot_faces;
    if (charts && charts->in_one_chart(m, f)) {
      ++out.one_chart_faces;
      if (!(exact && one_slot)) ++out.one_chart_inexact;
    }
    if (exact && one_slot) {
      ++out.exact_faces;
      out.worst_uv = std::max(out.worst_uv, worst_uv);
      out.worst_color = std::max(out.worst_color, worst_color);
    }
  }
  for (const char s : seam) out.seam_vertices += s;
  return out;
}

}  // namespace

TEST_CASE("both inputs' UVs and colours reach every metamesh corner from the right side of every seam",
          "[attributes]") {
  const auto [source_genus, target_genus] = GENERATE(std::pair{1, 2}, std::pair{0, 3}, std::pair{2, 0});
  CAPTURE(source_genus, target_genus);
  Mesh source = make_genus_surface(source_genus, 1500), target = make_genus_surface(target_genus, 2500);
  source.build_corner_table();
  target.build_corner_table();
  const SurfaceAttributes a = box_projected_attributes(source, true),
                          b = box_projected_attributes(target, true);
  const CrossParameterization map = cross_parameterize(source, target);
  const Metamesh& m = map.metamesh;
  const MetameshAttributes carried = transfer_attributes(m, a, b);
  REQUIRE(carried.uv_source.size() == 2 * std::size_t(m.mesh.num_corners()));
  REQUIRE(carried.uv_target.size() == 2 * std::size_t(m.mesh.num_corners()));
  REQUIRE(carried.color_source.size() == 4 * std::size_t(m.mesh.num_corners()));
  REQUIRE(carried.color_target.size() == 4 * std::size_t(m.mesh.num_corners()));

  std::vector<double> start(3 * std::size_t(m.mesh.num_vertices()));
  for (Index v = 0; v < m.mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) start[3 * std::size_t(v) + k] = m.mesh.position(v)[k];

  // t = 0: the metamesh is the source there, every face inside one source face.
  const EndAgreement s = agreement(m, start, BoxProjection(source), carried.uv_source, carried.color_source,
                                   m.source_scaffold_face);
  CAPTURE(s.faces, s.exact_faces, s.mixed_slot_faces, s.worst_uv, s.worst_color, s.seam_vertices);
  CHECK(s.exact_faces == s.faces);
  CHECK(s.mixed_slot_faces == 0);
  CHECK(s.worst_color <= 1e-9);
  CHECK(s.seam_vertices > 0);  // the atlas has seams, and the metamesh keeps both sides' values
  // Exact at the source's own vertices: the source's corner values, bit for bit.
  // (Vertex 0 .. source_vertices - 1 are the source's; each of its faces' corners is a source corner.)
  std::size_t source_corners_checked = 0;
  for (Index f = 0; f < m.mesh.num_faces() && source_corners_checked < 2000; ++f)
    for (int k = 0; k < 3; ++k) {
      const Index v = m.mesh.vertex(3 * f + k);
      if (v >= map.source.input_vertices || m.source_scaffold_face[f]) continue;
      const Eigen::Vector2d got(carried.uv_source[2 * (3 * f + k)], carried.uv_source[2 * (3 * f + k) + 1]);
      bool found = false;  // some corner of the source at v holds exactly these values
      for (Index g = 0; g < source.num_faces() && !found; ++g)
        for (int j = 0; j < 3; ++j)
          if (source.vertex(3 * g + j) == v && a.uv[0][2 * (3 * g + j)] == got.x() &&
              a.uv[0][2 * (3 * g + j) + 1] == got.y())
            found = true;
      CHECK(found);
      ++source_corners_checked;
    }
  CHECK(source_corners_checked > 0);

  // t = 1: the corners lie on the target, the faces may cross its faces; faces across a target
  // seam read one side (one slot, extended past the seam: the morph's parts are cut along the
  // seams, tested below), the others are exact: every face whose corners lie in one chart of
  // the target.
  const Charts charts(target, b);
  const EndAgreement t = agreement(m, m.target, BoxProjection(target), carried.uv_target,
                                   carried.color_target, m.target_scaffold_face, &charts);
  CAPTURE(t.faces, t.exact_faces, t.mixed_slot_faces, t.worst_uv, t.worst_color, t.seam_vertices,
          t.one_chart_faces, t.one_chart_inexact);
  CHECK(t.mixed_slot_faces == 0);
  CHECK(t.one_chart_inexact == 0);
  CHECK(double(t.one_chart_faces) >= 0.5 * double(t.faces));
  CHECK(t.worst_color <= 1e-9);
  CHECK(t.seam_vertices > 0);
}

TEST_CASE("a morph's parts carry the attributes with vertices split only where the values differ",
          "[attributes]") {
  Mesh source = make_genus_surface(1, 1500), target = make_genus_surface(2, 2500);
  source.build_corner_table();
  target.build_corner_table();
  const SurfaceAttributes a = box_projected_attributes(source, true),
                          b = box_projected_attributes(target, true);
  const CrossParameterization map = cross_parameterize(source, target);
  MorphOptions options;
  options.frames = 5;
  const Morph morph = build_morph(map, options);
  const MetameshAttributes carried = transfer_attributes(map.metamesh, a, b);
  const io::MorphAnimation plain = io::morph_animation(morph, map.metamesh, 2.0);
  const SurfaceCharts charts(b);
  const io::MorphAnimation with = io::morph_animation(morph, map.metamesh, 2.0, "morph", &carried, &charts);
  const BoxProjection src_box(source), dst_box(target);
  const TriangleTree3 on_target(target), source_tree(source);

  REQUIRE(with.parts.size() == plain.parts.size());
  std::vector<std::pair<const io::MorphPart*, const io::MorphPart*>> pairs{{&plain.fixed, &with.fixed}};
  for (std::size_t i = 0; i < plain.parts.size(); ++i) pairs.emplace_back(&plain.parts[i], &with.parts[i]);
  auto area = [](const std::vector<double>& xyz, const std::vector<Index>& tri) {
    double sum = 0;
    for (std::size_t f = 0; f < tri.size() / 3; ++f) {
      const Eigen::Vector3d a = at(xyz, tri[3 * f]), b = at(xyz, tri[3 * f + 1]), c = at(xyz, tri[3 * f + 2]);
      sum += 0.5 * (b - a).cross(c - a).norm();
    }
    return sum;
  };
  std::size_t split = 0, cut = 0, source_off = 0, target_off = 0, triangles = 0;
  double worst_target = 0;
  std::size_t fixed_source_off = 0, fixed_target_off = 0, fixed_triangles = 0;
  for (const auto& pair : pairs) {
    // Named pointers, not a structured binding: the lambdas below capture them.
    const io::MorphPart* p = pair.first;
    const io::MorphPart* w = pair.second;
    const std::size_t nv = w->base.size() / 3;
    REQUIRE(w->uv_source.size() == 2 * nv);
    REQUIRE(w->uv_target.size() == 2 * nv);
    REQUIRE(w->color_base.size() == 4 * nv);
    REQUIRE(w->color_target.size() == 4 * nv);
    REQUIRE(w->base_normals.size() == 3 * nv);
    REQUIRE(w->target_normals.size() == 3 * nv);
    CHECK(w->triangles.size() >= p->triangles.size());
    cut += (w->triangles.size() - p->triangles.size()) / 3;
    split += nv - std::min(nv, p->base.size() / 3);
    // The cuts and splits keep the surface at both ends (same area to rounding).
    CHECK(area(w->base, w->triangles) == Approx(area(p->base, p->triangles)).epsilon(1e-9));
    CHECK(area(w->target, w->triangles) == Approx(area(p->target, p->triangles)).epsilon(1e-9));
    for (std::size_t f = 0; f < w->triangles.size() / 3; ++f) {
      ++triangles;
      // The triangle's error against the projection in the best of its corners' slots (a value
      // extended past its island's margin can name the next slot).
      auto error = [&](const std::vector<double>& uv, const std::vector<double>& color, bool at_end,
                       const BoxProjection& box) {
        double best = std::numeric_limits<double>::infinity();
        for (int j = 0; j < 3; ++j) {
          const Index vj = w->triangles[3 * f + j];
          const int slot = BoxProjection::slot_of(uv[2 * vj], uv[2 * vj + 1]);
          double worst = 0;
          for (int k = 0; k < 3; ++k) {
            const Index v = w->triangles[3 * f + k];
            // At t = 1 a corner may lie on a chord across the target (a cut point, d off it): its
            // value is its chart's at a point within about d of the target's point nearest it, so
            // it may differ from the value there by the gradient times 2 d (at most
            // sqrt(3) / the box's smallest extent, for the colour).
            const TriangleTree3::Hit hit = on_target.closest(at(w->target, v));
            const Eigen::Vector3d x = at_end ? hit.point : at(w->base, v);
            const double allowed = at_end ? 2 * hit.distance * std::sqrt(3.0) / box.extent.minCoeff() : 0.0;
            worst = std::max(
                {worst, (Eigen::Vector2d(uv[2 * v], uv[2 * v + 1]) - box.uv(slot, x)).norm() - allowed,
                 (Eigen::Vector3d(color[4 * v], color[4 * v + 1], color[4 * v + 2]) - box.color(x)).norm() -
                     allowed});
          }
          best = std::min(best, worst);
        }
        return best;
      };
      const double source_error = error(w->uv_source, w->color_base, false, src_box);
      const double target_error = error(w->uv_target, w->color_target, true, dst_box);
      worst_target = std::max(worst_target, target_error);
      // Triangles off the source at t = 0 are the source's scaffold disks (hidden there, shown
      // later as the tunnel closes): they read the source's nearest point; not checked here.
      bool on_source = true;
      for (int k = 0; k < 3; ++k)
        on_source = on_source && source_tree.closest(at(w->base, w->triangles[3 * f + k])).distance <= 1e-9;
      const bool source_ok = !on_source || source_error <= 1e-9, target_ok = target_error <= 1e-9;
      source_off += !source_ok;
      target_off += !target_ok;
      if (w == &with.fixed) fixed_source_off += !source_ok, fixed_target_off += !target_ok, ++fixed_triangles;
    }
  }
  CAPTURE(worst_target);
  CAPTURE(split, cut, source_off, target_off, triangles, fixed_source_off, fixed_target_off, fixed_triangles);
  CHECK(split > 0);
  CHECK(cut > 0);
  CHECK(source_off == 0);
  // At t = 1, measured: 1.0% of all triangles, 2.4% of the fixed part's, read a value off the
  // target's there by more than the chord allows: triangles where three charts meet, and cut points
  // whose nearest target point lies past the seam on a strongly curved rim.
  CHECK(double(target_off) <= 0.015 * double(triangles));
  CHECK(double(fixed_target_off) <= 0.03 * double(fixed_triangles));
}
