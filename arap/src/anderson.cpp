#include "anderson.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace arap {

namespace {

// a's first `columns` columns dotted with b and with c, in one pass over a (the pairs do not fit in the
// caches at the bench meshes' sizes), summed in double, in parallel blocks summed in a fixed order (the
// same result for any thread count). Returns columns x 2.
Eigen::MatrixXd dots(const Eigen::MatrixXf& a, int columns, const Eigen::VectorXd& b, const Eigen::VectorXd& c,
                     ThreadPool* pool) {
  std::vector<double> partial, sums(2 * static_cast<std::size_t>(columns));
  block_sums(static_cast<std::size_t>(b.size()), std::size_t{1} << 12, 2 * columns, pool, partial, sums.data(),
             [&](std::size_t begin, std::size_t end, double* sum) {
               const auto first = static_cast<Eigen::Index>(begin), n = static_cast<Eigen::Index>(end - begin);
               for (int j = 0; j < columns; ++j) {
                 const auto column = a.col(j).segment(first, n).cast<double>().array();
                 sum[j] = (column * b.segment(first, n).array()).sum();
                 sum[columns + j] = (column * c.segment(first, n).array()).sum();
               }
             }, 2);
  Eigen::MatrixXd out(columns, 2);
  for (int j = 0; j < columns; ++j) out(j, 0) = sums[j], out(j, 1) = sums[columns + j];
  return out;
}

}  // namespace

Anderson::Anderson(Eigen::Index size, int history)
    : size_(size), history_(history), dg_(size, history), df_(size, history), gram_(history, history) {}

bool Anderson::step(const Eigen::VectorXd& x, const Eigen::VectorXd& g, Eigen::VectorXd& out, ThreadPool* pool) {
  // Into buffers kept from step to step: a fresh vector of this size is a fresh mapping of pages that the
  // kernel must fault in and zero, which cost more than the arithmetic.
  f_.resize(size_);
  f_.noalias() = g - x;
  Eigen::VectorXd rhs;
  if (has_last_) {
    const int c = next_;
    dg_.col(c) = (g - last_g_).cast<float>();
    df_.col(c) = (f_ - last_f_).cast<float>();
    count_ = std::min(count_ + 1, history_);
    next_ = (next_ + 1) % history_;
    const Eigen::VectorXd newest = df_.col(c).cast<double>();
    const Eigen::MatrixXd d = dots(df_, count_, newest, f_, pool);
    gram_.row(c).head(count_) = d.col(0).transpose();
    gram_.col(c).head(count_) = d.col(0);
    rhs = d.col(1);
  }
  last_g_.resize(size_);
  last_g_ = g;
  last_f_.swap(f_);
  has_last_ = true;
  if (count_ == 0) return false;
  // The normal equations, regularised relative to their scale: the pairs grow nearly dependent as the
  // iteration converges, and a tiny ridge keeps theta bounded.
  Eigen::MatrixXd a = gram_.topLeftCorner(count_, count_);
  a.diagonal().array() += 1e-10 * std::max(a.diagonal().maxCoeff(), 1e-300);
  const Eigen::VectorXd theta = a.ldlt().solve(rhs);
  if (!theta.allFinite()) return false;
  out.resize(size_);
  out = g;
  for (int j = 0; j < count_; ++j) out.array() -= theta[j] * dg_.col(j).cast<double>().array();
  return true;
}

bool CreepDetector::operator()(const std::vector<double>& e) {
  if (e.size() < 2 * window + 1) return false;
  const std::size_t k = e.size() - 1;
  const double now = e[k - window] - e[k], before = e[k - 2 * window] - e[k - window];
  steady_ = now > creep * before && now * creep < before ? steady_ + 1 : 0;
  return steady_ >= persistence && now > 10.0 * window * tolerance_ * std::abs(e[k]);
}

}  // namespace arap
