#pragma once
// The solver's internal vertex order. It is a fill-reducing order of the mesh's Laplacian, so that the
// system over any subset of free vertices factors well in the induced order (the fill of a principal
// submatrix in the induced order is a subset of the whole matrix's), without a permutation in the solve
// or a new ordering when the constraints change. Nested dissection and minimum degree also keep
// neighbourhoods close in memory, which the one-ring gathers need.
#include <Eigen/SparseCore>
#include <vector>

#include "arap/mesh.h"

namespace arap {

// Systems with at least this many rows are ordered by METIS nested dissection (slower to compute, but
// at 416k vertices 15.8M nonzeros in the factor against AMD's 21.1M), smaller ones by AMD (at 26k the
// two give the same fill and AMD is three times faster).
inline constexpr int metis_threshold = 200000;

// order[k] is the row placed at position k, for a symmetric sparsity pattern (both triangles or one).
std::vector<int> fill_reducing_order(const Eigen::SparseMatrix<double>& pattern);
// The same for the mesh's edge graph.
std::vector<int> fill_reducing_order(const Mesh& mesh);

// The mesh with vertex k = mesh vertex order[k], triangles renumbered accordingly.
Mesh permute_vertices(const Mesh& mesh, const std::vector<int>& order);

}  // namespace arap
