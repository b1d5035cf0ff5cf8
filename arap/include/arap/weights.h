#pragma once
// Edge weights of the ARAP energy, per triangle corner: entry (f, k) weighs the edge of triangle f that
// is opposite corner k, i.e. the edge (k+1, k+2). The weight of an edge of the mesh is the sum over its
// triangles: w_ij = 1/2 (cot alpha_ij + cot beta_ij), one term on a boundary edge.
#include <Eigen/Core>

#include "arap/mesh.h"

namespace arap {

enum class Weights {
  cotangent,          // 1/2 cot of the opposite angle (Pinkall & Polthier); negative past 90 degrees
  cotangent_clamped,  // the same with negative values set to 0
  uniform,            // 1/2 per triangle: 1 on an interior edge
};

using CornerWeights = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Half-cotangents of a triangle's angles are scaled down together (never one alone) so that none exceeds
// `max_cotangent` / 2 in magnitude: a uniform positive scale keeps the triangle's Dirichlet form positive
// semi-definite (cot A cot B + cot B cot C + cot C cot A = 1 for any triangle), so needles and zero-area
// triangles give finite weights and the Laplacian stays positive semi-definite.
inline constexpr double max_cotangent = 1e4;

CornerWeights corner_weights(const Mesh& mesh, Weights weights);

inline constexpr Weights weight_kinds[] = {Weights::cotangent, Weights::cotangent_clamped, Weights::uniform};
const char* to_string(Weights w);
bool parse_weights(const std::string& text, Weights& out);

}  // namespace arap
