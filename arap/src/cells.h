#pragma once
// The cells of the ARAP energy over the rest mesh, in contiguous precomputed arrays:
//   E(p', R) = sum over terms (cell r, edge jk, weight c) of c |(p'_j - p'_k) - R_r (p_j - p_k)|^2.
// Spokes: each edge ij is a term of cell i and of cell j, with w_ij. Spokes and rims: each edge of a
// triangle is a term of the cells of all three of its corners, with that triangle's half-cotangent.
// Both give the global step L_w p' = b with the same weighted Laplacian L_w (w_ij summed over triangles),
// and both reduce to gathers over each vertex's one-ring with precomputed rest-pose vectors:
//   S_i = sum_{m in N(i)} u_im (p'_m - p'_i)^T           (covariance)
//   b_i = R_i v_ii + sum_{m in N(i)} R_m v_im             (right-hand side of L_w p' = b)
//   deformed_sq_i = K/2 sum_{m in N(i)} w_im |p'_m - p'_i|^2   (summed over i: the sum of c |e'|^2 over
//                                                           all terms; per cell only for spokes)
// with K the number of cells a term belongs to per triangle (2 for spokes, 3 for spokes and rims). One
// pass per vertex and no scatter: the loops run in parallel without conflicts, and each vertex's result
// is the same whatever the thread count.
#include <Eigen/Core>
#include <vector>

#include "arap/solver.h"
#include "rotation_batch.h"
#include "simd.h"

namespace arap {

// A free vertex's coupling to a constrained neighbour: w_ic p'_c moves to the right-hand side.
struct Coupling {
  int vertex;
  double w;
};

class Cells {
 public:
  Cells(Energy energy, const Mesh& rest, const CornerWeights& weights);

  // S_i and deformed_sq_i of cells first .. first+count-1 (count <= RotationBatch::size) for the pose p,
  // into lanes 0 .. count-1 of the batch's s.
  void covariances(int first, int count, const Vec4* p, RotationBatch& batch, double* deformed_sq) const;

  // b_i for the free vertices rows[0 .. count-1], with the rotations r and the constrained neighbours'
  // terms (coupling entries coupling_start[k] .. coupling_start[k+1] of rows[k]), written to out[rows[k]].
  void right_hand_sides(const int* rows, std::size_t count, const Rotation* r, const int* coupling_start,
                        const Coupling* coupling, const Vec4* p, Vec4* out) const;

  // (L_w p' - b)_i for the free vertices rows[0 .. count-1] with the rotations r: the gradient of
  // E(p') = min_R E(p', R) over 2 kappa when r is fitted to p' (L-BFGS). One pass, the held neighbours' part
  // of b cancelling theirs in L_w p'.
  void gradient_rows(const int* rows, std::size_t count, const Rotation* r, const Vec4* p, Vec4* out) const;

  // f(i, m, w_im) for every vertex i and neighbour m, by increasing i and then m.
  template <class F>
  void for_each_neighbour(const F& f) const {
    for (std::size_t i = 0; i + 1 < start_.size(); ++i)
      for (int q = start_[i]; q < start_[i + 1]; ++q)
        f(static_cast<int>(i), neighbour_[static_cast<std::size_t>(q)],
          weight_[static_cast<std::size_t>(q)]);
  }

  // sum over all terms of c |e|^2: E = rest_sq + sum_i (deformed_sq_i - 2 tr(R_i S_i)).
  double rest_sq() const { return rest_sq_; }
  // kappa: sum_i deformed_sq_i = kappa p'^T L_w p' (2 for spokes, 3 for spokes and rims).
  double cells_per_term() const { return 2.0 * half_k_; }

  // Newton's Hessian (solver.cpp), after prepare_hessian(). For a change v of the pose, cell i's
  // covariance changes by dS_i = sum_m u_im (v_m - v_i)^T (covariances() of v), and its best rotation
  // turns about a_i = vee(R_i^T dS_i^T - dS_i R_i) (times the stiffness tr(Y_i) I - Y_i). For the rows
  // given: out_i = (L_w v)_i - scale sum over the cells c whose terms involve i of N_c dS_c/dv_i, with
  // N_c = R_c [t_c]x for the cells' t_c: the adjoint, gathered over i's ring (no two rows conflict).
  void prepare_hessian();
  void hessian_rows(const int* rows, std::size_t count, const Vec4* v, const Rotation* n, double scale, Vec4* out) const;
  // out_i = (L_w v)_i alone, after prepare_hessian().
  void laplacian_rows(const int* rows, std::size_t count, const Vec4* v, Vec4* out) const;

  // Cell i's entries q = ring_begin(i) .. ring_end(i)-1: neighbour(q) = m and its term u_im (coarse.cpp).
  int ring_begin(int i) const { return start_[static_cast<std::size_t>(i)]; }
  int ring_end(int i) const { return start_[static_cast<std::size_t>(i) + 1]; }
  int neighbour(int q) const { return neighbour_[static_cast<std::size_t>(q)]; }
  Vec4 term(int i, int q) const;  // u_im of entry q (of cell i), lane 3 zero

 private:
  struct Neighbour {  // one neighbour while the terms are gathered in the constructor
    int m;
    double w;           // edge weight w_im (summed over the edge's triangles)
    Eigen::Vector3d u;  // covariance vector
    Eigen::Vector3d v;  // right-hand-side vector
  };
  // Both passes stream arrays larger than the caches, so each streams only what it reads. Spokes: u_im and v_im
  // are w_im times the rest edge, which the passes form from the rest positions (gathered next to the
  // deformed ones, mostly from cache), so they stream only m and w_im: 12 bytes per neighbour instead of
  // 36 and 28. Spokes and rims: the covariance pass streams (u, w) as one vector and m, the right-hand
  // side v and m, and L-BFGS's gradient v, w and m (w from weight_: 8 bytes, not (u, w)'s 32; at 416k
  // vertices that is 70 MB less a pass).
  bool spokes_ = true;
  std::vector<int> start_;      // vertex i's neighbours are entries start_[i] .. start_[i+1] of each array
  std::vector<int> neighbour_;  // m
  std::vector<Vec3> reverse_u_; // Newton: u_mi of entry q (i, m): m's term for its neighbour i
  std::vector<Vec3> own_u_;     // Newton: sum_m u_im per vertex
  std::vector<double> weight_;  // w_im (spokes and rims: lane 3 of covariance_ too)
  Vec4Array rest_;              // spokes: the rest positions
  Vec4Array covariance_;        // spokes and rims: (u, w)
  std::vector<Vec3> rhs_;       // spokes and rims: v
  std::vector<Vec3> self_v_;    // spokes and rims: v_ii
  double half_k_ = 1.0;
  double rest_sq_ = 0.0;
};

}  // namespace arap
