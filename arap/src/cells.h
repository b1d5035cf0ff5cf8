#pragma once
// The cells of the ARAP energy over the rest mesh, in contiguous precomputed arrays:
//   E(p', R) = sum over terms (cell r, edge jk, weight c) of c |(p'_j - p'_k) - R_r (p_j - p_k)|^2.
// Spokes: each edge ij is a term of cell i and of cell j, with w_ij. Spokes and rims: each edge of a
// triangle is a term of the cells of all three of its corners, with that triangle's half-cotangent.
// Both give the global step L_w p' = b with the same weighted Laplacian L_w (w_ij summed over triangles),
// and both reduce to gathers over each vertex's one-ring with precomputed rest-pose vectors:
//   S_i = sum_{m in N(i)} u_im (p'_m - p'_i)^T           (covariance)
//   b_i = R_i v_ii + sum_{m in N(i)} R_m v_im             (right-hand side of L_w p' = b)
//   deformed_sq_i = K/2 sum_{m in N(i)} w_im |p'_m - p'_i|^2 = sum of the cell's c |e'|^2
// with K the number of cells a term belongs to per triangle (2 for spokes, 3 for spokes and rims). One
// pass per vertex and no scatter: the loops run in parallel without conflicts, and each vertex's result
// is the same whatever the thread count.
#include <Eigen/Core>
#include <vector>

#include "arap/solver.h"

namespace arap {

class Cells {
 public:
  Cells(Energy energy, const Mesh& rest, const CornerWeights& weights);

  // S_i and deformed_sq_i of vertex i for the pose p.
  void covariance(int i, const Positions& p, Eigen::Matrix3d& s, double& deformed_sq) const {
    const Eigen::Vector3d pi = p.row(i).transpose();
    Eigen::Matrix3d acc = Eigen::Matrix3d::Zero();
    double sq = 0.0;
    for (int q = start_[static_cast<std::size_t>(i)]; q < start_[static_cast<std::size_t>(i) + 1]; ++q) {
      const CovarianceTerm& nb = covariance_[static_cast<std::size_t>(q)];
      const Eigen::Vector3d d = p.row(nb.m).transpose() - pi;
      acc.noalias() += nb.u * d.transpose();
      sq += nb.w * d.squaredNorm();
    }
    s = acc;
    deformed_sq = half_k_ * sq;
  }

  // b_i for the rotations r (constrained vertices not yet moved to the right-hand side).
  Eigen::Vector3d rhs(int i, const std::vector<Eigen::Matrix3d>& r) const {
    Eigen::Vector3d acc = r[static_cast<std::size_t>(i)] * self_v_[static_cast<std::size_t>(i)];
    for (int q = start_[static_cast<std::size_t>(i)]; q < start_[static_cast<std::size_t>(i) + 1]; ++q) {
      const RhsTerm& nb = rhs_[static_cast<std::size_t>(q)];
      acc.noalias() += r[static_cast<std::size_t>(nb.m)] * nb.v;
    }
    return acc;
  }

  // sum over all terms of c |e|^2: E = rest_sq + sum_i (deformed_sq_i - 2 tr(R_i S_i)).
  double rest_sq() const { return rest_sq_; }

 private:
  struct Neighbour {  // one neighbour while the terms are gathered in the constructor
    int m;
    double w;           // edge weight w_im (summed over the edge's triangles)
    Eigen::Vector3d u;  // covariance vector
    Eigen::Vector3d v;  // right-hand-side vector
  };
  // Each pass streams only what it reads: the neighbour terms are split by pass (40 and 32 bytes instead
  // of one 64-byte record), which matters because both gathers are bound by memory traffic.
  struct CovarianceTerm {
    int m;
    double w;
    Eigen::Vector3d u;
  };
  struct RhsTerm {
    Eigen::Vector3d v;
    int m;
  };
  std::vector<int> start_;  // vertex i's neighbours are entries start_[i] .. start_[i+1] of both arrays
  std::vector<CovarianceTerm> covariance_;
  std::vector<RhsTerm> rhs_;
  std::vector<Eigen::Vector3d> self_v_;
  double half_k_ = 1.0;
  double rest_sq_ = 0.0;
};

}  // namespace arap
