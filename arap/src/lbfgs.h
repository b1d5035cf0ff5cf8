#pragma once
// L-BFGS with a sparse initial inverse Hessian (Liu, Bouaziz and Kavan 2017, "Quasi-Newton Methods for
// Real-Time Simulation of Hyperelastic Materials", ACM TOG 36(3)): the direction is -H g, H the inverse
// Hessian that the last m secant pairs s_j = x_j+1 - x_j, y_j = g_j+1 - g_j build on H0 by the two-loop
// recursion (Nocedal 1980). With H0 the global step's solve, the direction without pairs is the
// local-global step. The caller line-searches it.
//
// With pairs, H0 is scaled by gamma = s^T y / y^T H0 y of the newest pair (Oren and Luenberger's scaling, Nocedal
// & Wright eq. 7.20 with H0 in place of I), clamped to [1, 2]: the reduced Hessian is L_w less the rotations'
// response, so H0 = L_w^-1 under-steps its soft modes (gamma >= 1 in exact arithmetic), and past 2 it would
// overshoot the stiff ones, where the Hessian is L_w. It saves a quarter of the iterations (docs/PERFORMANCE.md).
// The caller passes H0 g with each g, so the pairs' H0 y come as differences and H0 is applied once per point.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "thread_pool.h"

namespace arap {

class Lbfgs {
 public:
  // `size` unknowns, at most `history` pairs kept.
  Lbfgs(Eigen::Index size = 0, int history = 1);
  // The same, forgetting the pairs; keeps the buffers (and their pages) when the sizes are unchanged, and
  // touches new ones.
  void reshape(Eigen::Index size, int history);

  // Takes the accepted point x, its gradient g and h0g = H0 g; with the previous call's, records the pair,
  // unless its curvature s^T y is not positive (a non-convex stretch, where it would make H indefinite).
  // The passes over the unknowns run on `pool` when given; the results do not depend on its threads.
  void record(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::VectorXd& h0g, ThreadPool* pool = nullptr);
  // out = H v, given h0v = H0 v (H0 itself is not needed: H0 q = H0 v - sum alpha_j H0 y_j); returns v . H v.
  // The direction is -H g.
  double apply(const Eigen::VectorXd& v, const Eigen::VectorXd& h0v, Eigen::VectorXd& out, ThreadPool* pool = nullptr);
  // Forgets the pairs and the last point.
  void restart() { count_ = 0, next_ = 0, has_last_ = false, gamma_ = 1.0; }
  int pairs() const { return count_; }
  double scale() const { return gamma_; }  // H0's gamma (1 without pairs)

 private:
  Eigen::Index size_ = -1;
  int history_ = 0;
  // The pairs, column next_ the oldest once count_ == history_. Single precision, as Anderson's: the
  // recursion is a preconditioner that the line search checks, rho is formed from the stored values (so
  // each stored pair is an exact pair of a nearby function), and half the bytes is half the recursion's
  // time, which streams every pair twice per iteration (at 416k vertices 5 MB a column).
  Eigen::MatrixXf s_, y_, z_;  // z_j = H0 y_j, with H0 before its scaling
  Eigen::VectorXd rho_;  // 1 / s_j^T y_j
  Eigen::VectorXd last_x_, last_g_, last_h0g_, alpha_, q_;
  double gamma_ = 1.0;
  std::vector<double> partial_;  // blocks' sums
  template <int K, class F>
  std::array<double, K> blocks(ThreadPool* pool, const F& f);
  bool has_last_ = false;
  int count_ = 0, next_ = 0;
};

}  // namespace arap
