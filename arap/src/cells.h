#pragma once
// The cells of the ARAP energy over the rest mesh, in contiguous precomputed arrays:
//   E(p', R) = sum over terms (cell r, edge jk, weight c) of c |(p'_j - p'_k) - R_r (p_j - p_k)|^2.
// Spokes: each edge ij is a term of cell i and of cell j, with w_ij. Spokes and rims: each edge of a
// triangle is a term of the cells of all three of its corners, with that triangle's half-cotangent.
// Both give the global step L_w p' = b with the same weighted Laplacian L_w (w_ij summed over triangles).
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "arap/solver.h"
#include "thread_pool.h"

namespace arap {

using Matrix3dList = std::vector<Eigen::Matrix3d>;

class Cells {
 public:
  static std::unique_ptr<Cells> make(Energy energy, const Mesh& rest, const CornerWeights& weights);
  virtual ~Cells() = default;

  // S_i = sum_terms c e e'^T over cell i, and deformed_sq_i = sum_terms c |e'|^2 (e rest, e' deformed).
  virtual void covariances(const Positions& deformed, Matrix3dList& s, Eigen::VectorXd& deformed_sq,
                           ThreadPool& pool) = 0;
  // b with L_w p' = b for the rotations R (constrained vertices not yet moved to the right-hand side).
  virtual void rhs(const Matrix3dList& r, Positions& b, ThreadPool& pool) = 0;

  // sum_terms c |e|^2: with the above, E = rest_sq + sum_i (deformed_sq_i - 2 tr(R_i S_i)).
  double rest_sq() const { return rest_sq_; }

 protected:
  double rest_sq_ = 0.0;
};

}  // namespace arap
