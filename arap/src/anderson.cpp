#include "anderson.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "huge_pages.h"

namespace arap {

Anderson::Anderson(Eigen::Index size, int history) { reshape(size, history); }

void Anderson::reshape(Eigen::Index size, int history) {
  restart();
  has_last_ = false;
  if (size == size_ && history == history_ && dg_.rows() == size) return;
  size_ = size, history_ = history;
  dg_.resize(size, history), df_.resize(size, history);
  last_g_.resize(size), last_f_.resize(size);
  advise_huge_pages(dg_.data(), sizeof(float) * static_cast<std::size_t>(dg_.size()));
  advise_huge_pages(df_.data(), sizeof(float) * static_cast<std::size_t>(df_.size()));
  advise_huge_pages(last_g_.data(), sizeof(double) * static_cast<std::size_t>(size));
  advise_huge_pages(last_f_.data(), sizeof(double) * static_cast<std::size_t>(size));
  gram_.resize(history, history), rhs_.resize(history);
}

bool Anderson::step(const Eigen::VectorXd& x, const Eigen::VectorXd& g, Eigen::VectorXd& out, ThreadPool* pool) {
  // Into buffers kept from step to step (a fresh vector of this size is a fresh mapping of pages that the
  // kernel must fault in and zero, which cost more than the arithmetic), in one pass over the unknowns
  // that also takes the new column's dots: at 416k vertices with smooth rotations a column is 5M entries.
  const bool pair = has_last_;
  const int c = next_;
  if (pair) {
    count_ = std::min(count_ + 1, history_);
    next_ = (next_ + 1) % history_;
  }
  const int columns = pair ? count_ : 0;
  std::vector<double> sums(2 * static_cast<std::size_t>(columns));
  const double *xs = x.data(), *gs = g.data();
  double *lg = last_g_.data(), *lf = last_f_.data();
  float *dgc = dg_.col(c).data(), *dfc = df_.col(c).data();
  block_sums(static_cast<std::size_t>(size_), std::size_t{1} << 12, 2 * columns, pool, partial_, sums.data(),
             [&](std::size_t begin, std::size_t end, double* sum) {
               if (pair) {
#pragma omp simd
                 for (std::size_t i = begin; i < end; ++i) {
                   const double f = gs[i] - xs[i];
                   dgc[i] = static_cast<float>(gs[i] - lg[i]);
                   dfc[i] = static_cast<float>(f - lf[i]);
                   lg[i] = gs[i], lf[i] = f;
                 }
               } else {
#pragma omp simd
                 for (std::size_t i = begin; i < end; ++i) lg[i] = gs[i], lf[i] = gs[i] - xs[i];
               }
               for (int j = 0; j < columns; ++j) {
                 const float* dj = df_.col(j).data();
                 double a = 0, b = 0;
#pragma omp simd reduction(+ : a, b)
                 for (std::size_t i = begin; i < end; ++i) {
                   const double d = dj[i];
                   a += d * dfc[i], b += d * lf[i];
                 }
                 sum[j] = a, sum[columns + j] = b;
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
  resize_for_writes(out, size_);
  const auto combine = [&](std::size_t begin, std::size_t end) {
    double* o = out.data();
    for (std::size_t i = begin; i < end; ++i) o[i] = gs[i];
    for (int j = 0; j < count_; ++j) {
      const float* d = dg_.col(j).data();
      const double t = theta[j];
#pragma omp simd
      for (std::size_t i = begin; i < end; ++i) o[i] -= t * d[i];
    }
  };
  // (In chunks that stay in the caches while every column passes over them.)
  const auto chunks = [&](std::size_t begin, std::size_t end) {
    for (std::size_t b = begin; b < end; b += std::size_t{1} << 12) combine(b, std::min(end, b + (std::size_t{1} << 12)));
  };
  if (pool) pool->parallel_for(static_cast<std::size_t>(size_), chunks, std::size_t{1} << 14);
  else chunks(0, static_cast<std::size_t>(size_));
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
