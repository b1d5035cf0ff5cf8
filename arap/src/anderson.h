#pragma once
// Anderson acceleration of a fixed-point map x -> G(x) (Walker & Ni 2011, type II; for local-global
// geometry solvers, Peng, Deng, Zhang, Geng, Qin and Liu 2018): from the last m steps' secant pairs,
//   dG_j = G(x_j+1) - G(x_j),  dF_j = F(x_j+1) - F(x_j)  with F(x) = G(x) - x,
// the next point is G(x_k) - dG theta, theta minimising |F(x_k) - dF theta|. The caller safeguards it.
#include <Eigen/Core>
#include <vector>

#include "thread_pool.h"

namespace arap {

class Anderson {
 public:
  // `size` unknowns, at most `history` secant pairs kept.
  Anderson(Eigen::Index size = 0, int history = 1);
  // For a new solve: no pairs and no last point. The buffers are kept when the sizes do not change (the
  // solver keeps one across solves, so that the editor's solves do not fault in fresh pages).
  void reshape(Eigen::Index size, int history);

  // Takes x_k and g = G(x_k), records the secant pair with the previous call's, and writes the
  // extrapolated point into `out`. False (and out left alone) while there is no pair yet.
  bool step(const Eigen::VectorXd& x, const Eigen::VectorXd& g, Eigen::VectorXd& out, ThreadPool* pool = nullptr);
  // Forgets the pairs; the last call's point stays, so the next call starts a new pair from it.
  void restart() { count_ = 0, next_ = 0; }
  int pairs() const { return count_; }

 private:
  Eigen::Index size_ = -1;
  int history_ = 0;
  // The pairs, column next_ the oldest once count_ == history_. Single precision: theta only needs to be
  // roughly right (the safeguard keeps the energy monotone, and at the fixed point dG = 0), and half the
  // memory traffic is also half the factor that the pairs push out of the cache before each solve.
  Eigen::MatrixXf dg_, df_;
  Eigen::MatrixXd gram_;     // dF^T dF, kept up to date a column at a time
  Eigen::VectorXd rhs_;      // dF^T F
  Eigen::VectorXd last_g_, last_f_;
  std::vector<double> partial_;  // block_sums' scratch
  bool has_last_ = false;
  int count_ = 0, next_ = 0;
};

// When Anderson creeps (Acceleration::hybrid's switch to Newton): called after each iteration with the
// energies so far, E_0 .. E_k, it is true once, three iterations in a row, the last 5 iterations lowered
// the energy by the same amount as the 5 before them within a factor 0.95 (a steady rate of 0.99 or more
// per iteration), while the tolerance is further than ten such windows away. From rest the bench meshes'
// rates wander through that band for an iteration or two and do not stay (none switches before 1e-3 of
// E*); the editor's long drag on armadillo creeps at 1.00-1.02 from iteration 22 (docs/PERFORMANCE.md).
class CreepDetector {
 public:
  explicit CreepDetector(double tolerance) : tolerance_(tolerance) {}
  bool operator()(const std::vector<double>& energy);

  static constexpr int window = 5, persistence = 3;
  static constexpr double creep = 0.95;

 private:
  double tolerance_;
  int steady_ = 0;  // the checks in a row that found a steady rate
};

}  // namespace arap
