#pragma once
/// Small geometric quantities of a mesh shared by stages and writers.
#include <vector>

#include "mesh.h"

namespace genusmap {

/// Area-weighted unit vertex normals, 3 per vertex; (0, 0, 1) where a vertex has no area around it.
std::vector<double> vertex_normals(const Mesh& mesh);

/// Length of the diagonal of the axis-aligned bounding box of all vertices (0 for an empty mesh).
double bounding_box_diagonal(const Mesh& mesh);

}  // namespace genusmap
