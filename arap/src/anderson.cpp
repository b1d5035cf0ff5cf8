#include "anderson.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace arap {

namespace {

// a's first `columns` columns dotted with b and with c, in one pass over a (the pairs do not fit in the
// caches at the bench meshes' sizes), summed in double, in parallel chunks summed in a fixed order (the
// same result for any thread count). Returns columns x 2.
Eigen::MatrixXd dots(const Eigen::MatrixXf& a, int columns, const Eigen::VectorXd& b, const Eigen::VectorXd& c,
                     ThreadPool* pool) {
  constexpr Eigen::Index chunk = 1 << 12;
  const Eigen::Index chunks = std::max<Eigen::Index>((b.size() + chunk - 1) / chunk, 1);
  Eigen::MatrixXd partial = Eigen::MatrixXd::Zero(2 * columns, chunks);
  auto work = [&](std::size_t begin, std::size_t end) {
    for (auto k = static_cast<Eigen::Index>(begin); k < static_cast<Eigen::Index>(end); ++k) {
      const Eigen::Index first = k * chunk, n = std::min(chunk, b.size() - first);
      for (int j = 0; j < columns; ++j) {
        const auto column = a.col(j).segment(first, n).cast<double>().array();
        partial(j, k) = (column * b.segment(first, n).array()).sum();
        partial(columns + j, k) = (column * c.segment(first, n).array()).sum();
      }
    }
  };
  if (pool) pool->parallel_for(static_cast<std::size_t>(chunks), work, 2);
  else work(0, static_cast<std::size_t>(chunks));
  const Eigen::VectorXd sum = partial.rowwise().sum();
  Eigen::MatrixXd out(columns, 2);
  out.col(0) = sum.head(columns);
  out.col(1) = sum.tail(columns);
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
