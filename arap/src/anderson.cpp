#include "anderson.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace arap {

Anderson::Anderson(Eigen::Index size, int history) { reshape(size, history); }

void Anderson::reshape(Eigen::Index size, int history) {
  restart();
  has_last_ = false;
  if (size == size_ && history == history_ && dg_.rows() == size) return;
  size_ = size, history_ = history;
  dg_.resize(size, history), df_.resize(size, history);
  gram_.resize(history, history), rhs_.resize(history);
}

bool Anderson::step(const Eigen::VectorXd& x, const Eigen::VectorXd& g, Eigen::VectorXd& out, ThreadPool* pool) {
  // Into buffers kept from step to step (a fresh vector of this size is a fresh mapping of pages that the
  // kernel must fault in and zero, which cost more than the arithmetic), in one pass over the unknowns
  // that also takes the new column's dots: at 416k vertices with smooth rotations a column is 5M entries.
  last_g_.resize(size_);
  last_f_.resize(size_);
  const bool pair = has_last_;
  const int c = next_;
  if (pair) {
    count_ = std::min(count_ + 1, history_);
    next_ = (next_ + 1) % history_;
  }
  const int columns = pair ? count_ : 0;
  std::vector<double> sums(2 * static_cast<std::size_t>(columns));
  block_sums(static_cast<std::size_t>(size_), std::size_t{1} << 12, 2 * columns, pool, partial_, sums.data(),
             [&](std::size_t begin, std::size_t end, double* sum) {
               const auto first = static_cast<Eigen::Index>(begin), n = static_cast<Eigen::Index>(end - begin);
               if (pair) {
                 dg_.col(c).segment(first, n) = (g.segment(first, n) - last_g_.segment(first, n)).cast<float>();
                 df_.col(c).segment(first, n) =
                     ((g.segment(first, n) - x.segment(first, n)) - last_f_.segment(first, n)).cast<float>();
               }
               last_g_.segment(first, n) = g.segment(first, n);
               last_f_.segment(first, n) = g.segment(first, n) - x.segment(first, n);
               const auto newest = df_.col(c).segment(first, n).cast<double>().array();
               for (int j = 0; j < columns; ++j) {
                 const auto column = df_.col(j).segment(first, n).cast<double>().array();
                 sum[j] = (column * newest).sum();
                 sum[columns + j] = (column * last_f_.segment(first, n).array()).sum();
               }
             }, 2);
  has_last_ = true;
  if (count_ == 0) return false;
  for (int j = 0; j < count_; ++j) {
    gram_(c, j) = gram_(j, c) = sums[static_cast<std::size_t>(j)];
    rhs_[j] = sums[static_cast<std::size_t>(count_ + j)];
  }
  // The normal equations, regularised relative to their scale: the pairs grow nearly dependent as the
  // iteration converges, and a tiny ridge keeps theta bounded.
  Eigen::MatrixXd a = gram_.topLeftCorner(count_, count_);
  a.diagonal().array() += 1e-10 * std::max(a.diagonal().maxCoeff(), 1e-300);
  const Eigen::VectorXd theta = a.ldlt().solve(rhs_.head(count_));
  if (!theta.allFinite()) return false;
  out.resize(size_);
  const auto combine = [&](std::size_t begin, std::size_t end) {
    const auto first = static_cast<Eigen::Index>(begin), n = static_cast<Eigen::Index>(end - begin);
    auto o = out.segment(first, n).array();
    o = g.segment(first, n).array();
    for (int j = 0; j < count_; ++j) o -= theta[j] * dg_.col(j).segment(first, n).cast<double>().array();
  };
  if (pool) pool->parallel_for(static_cast<std::size_t>(size_), combine, std::size_t{1} << 14);
  else combine(0, static_cast<std::size_t>(size_));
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
