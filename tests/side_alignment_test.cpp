// Side alignment (engine/param/cross_parameterization.cpp, align_sides): the two meshes' sides get
// the same parameter lists. Two copies of one shape trace the same side vertices with parameters
// a few 1e-9 apart; taken as one, the map of a mesh onto its copy moved aside is the identity (it
// used to insert a near-duplicate vertex beside every side vertex: 10% sliver faces on an ellipsoid).
#include <catch2/catch.hpp>

#include "cross_parameterization.h"
#include "metamesh_quality.h"
#include "procedural.h"
#include "test_helpers.h"

using namespace genusmap;
using namespace genusmap::test;

namespace {

/// The mesh moved, then rounded to float32 as a file read by the importer is: the copy's
/// coordinates differ from the original's by the rounding of where it sits.
Mesh moved(const Mesh& mesh, const Eigen::Vector3d& by) {
  Mesh out = mesh;
  for (Index v = 0; v < out.num_vertices(); ++v)
    out.set_position(v, (out.position(v) + by).cast<float>().cast<double>());
  out.build_corner_table();
  return out;
}

/// An ellipsoid in no special position: an icosphere turned and stretched along its own axes.
Mesh ellipsoid() {
  const Mesh sphere = make_sphere(3);
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  Mesh out = sphere;
  for (Index v = 0; v < out.num_vertices(); ++v)
    out.set_position(v, (turn * sphere.position(v)).cwiseProduct(Eigen::Vector3d(1.0, 0.8, 0.65)));
  out.build_corner_table();
  return out;
}

}  // namespace

TEST_CASE("a mesh onto its copy moved aside maps as onto itself: same metamesh, no slivers, isometric",
          "[cross_parameterization][side]") {
  for (const Mesh& shape : {ellipsoid(), [] {
                              Mesh m = make_genus_surface(2, 3000);
                              m.build_corner_table();
                              return m;
                            }()}) {
    const Mesh original = moved(shape, Eigen::Vector3d::Zero());
    const CrossParameterization itself = cross_parameterize(original, original);
    for (const Eigen::Vector3d& by :
         {Eigen::Vector3d(1e-3, 0, 0), Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(-3, 2, 7)}) {
      INFO("moved by " << by.transpose() << ", " << shape.num_faces() << " faces");
      const Mesh copy = moved(original, by);
      const CrossParameterization map = cross_parameterize(original, copy);
      for (Index s = 0; s < map.source.partition.sides.size(); ++s)
        CHECK(map.source.partition.sides[s].param == map.target.partition.sides[s].param);
      CHECK(map.source.reduction.mesh.num_faces() == itself.source.reduction.mesh.num_faces());
      CHECK(map.metamesh.mesh.num_vertices() == itself.metamesh.mesh.num_vertices());
      const MetameshQuality q = measure_metamesh(map.metamesh, map.source, map.target),
                            q0 = measure_metamesh(itself.metamesh, itself.source, itself.target);
      CHECK(q.end.sliver_faces == q0.end.sliver_faces);
      CHECK(q.composite.max == Approx(4).epsilon(1e-6));
      CHECK(q.end.distance() <= 1e-6);
    }
  }
}
