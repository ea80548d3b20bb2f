#pragma once
/// Merging vertices that share exactly the same position, as every importer must: most formats
/// split vertices at normal or texture seams, and STL has no shared vertices at all.
#include <vector>

#include "mesh.h"

namespace genusmap {

/// positions: 3 * #V packed xyz, all finite; triangles: 3 * #F indices < #V. Merges vertices with
/// bit-for-bit equal coordinates (0.0 and -0.0 count as equal), keeping the first occurrence and
/// the original order of the survivors, and renumbers the triangles. With keep_pinches, a merge
/// that would leave the vertex non-manifold (two sheets that only touch there, kept apart on
/// purpose by a file with its own vertex list) or collapse a face is not made.
/// O(#V log #V), parallel sort. Returns the number of vertices removed.
Index weld_exact_duplicates(std::vector<double>& positions, std::vector<Index>& triangles,
                            bool keep_pinches = true);

/// Drops vertices no triangle uses, keeping the others' order, and renumbers the triangles.
/// Returns the number removed.
Index remove_unreferenced_vertices(std::vector<double>& positions, std::vector<Index>& triangles);

}  // namespace genusmap
