#pragma once
// A locality-preserving vertex order for the solver's internal arrays: Cuthill-McKee (breadth-first from
// a vertex of least degree, neighbours by increasing degree), component after component. Neighbours end
// up close in memory, so the one-ring gathers hit the cache; file orders (and midpoint subdivision's,
// which appends midpoints in triangle order) are often far from that.
#include <vector>

#include "arap/mesh.h"

namespace arap {

// order[k] is the vertex placed at position k.
std::vector<int> cuthill_mckee_order(const Mesh& mesh);

// The mesh with vertex k = mesh vertex order[k], triangles renumbered accordingly.
Mesh permute_vertices(const Mesh& mesh, const std::vector<int>& order);

}  // namespace arap
