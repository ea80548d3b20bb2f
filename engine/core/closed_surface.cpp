#include "closed_surface.h"

#include <algorithm>
#include <string>
#include <vector>

#include "mesh_validation.h"
#include "weld.h"

namespace genusmap {

Index drop_unreferenced_vertices(Mesh& mesh) {
  std::vector<char> referenced(mesh.num_vertices(), 0);
  for (const Index v : mesh.triangles()) referenced[v] = 1;
  if (std::find(referenced.begin(), referenced.end(), 0) == referenced.end()) return 0;
  std::vector<double> positions;
  for (Index v = 0; v < mesh.num_vertices(); ++v)
    positions.insert(positions.end(), {mesh.x()[v], mesh.y()[v], mesh.z()[v]});
  std::vector<Index> triangles(mesh.triangles().begin(), mesh.triangles().end());
  const Index dropped = remove_unreferenced_vertices(positions, triangles);
  mesh = Mesh(positions, triangles);
  return dropped;
}

Mesh prepare_closed_surface(Mesh mesh, bool allow_holes) {
  TopologyReport report = validate_mesh(mesh);
  // Orientation is repaired only where it is the last defect: orient_consistently needs an
  // orientable edge-manifold, and a non-manifold mesh (or an open one, unless holes are allowed)
  // is refused anyway.
  if (report.orientable && report.inconsistent_edges && report.manifold() &&
      (allow_holes || report.closed())) {
    orient_consistently(mesh);
    report = validate_mesh(mesh);
  }
  if (std::string defect = closed_surface_defect(report, allow_holes); !defect.empty())
    throw SurfaceDefect(defect);
  if (report.unreferenced_vertices) drop_unreferenced_vertices(mesh);
  mesh.build_corner_table();
  return mesh;
}

}  // namespace genusmap
