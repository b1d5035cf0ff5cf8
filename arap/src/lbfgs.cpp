#include "lbfgs.h"

#include <algorithm>
#include <cmath>

namespace arap {

Lbfgs::Lbfgs(Eigen::Index size, int history) { reshape(size, history); }

void Lbfgs::reshape(Eigen::Index size, int history) {
  restart();
  if (size == size_ && history == history_ && s_.rows() == size) return;
  size_ = size, history_ = history;
  s_.resize(size, history), y_.resize(size, history);
  rho_.resize(history), alpha_.resize(history);
}

void Lbfgs::record(const Eigen::VectorXd& x, const Eigen::VectorXd& g) {
  if (has_last_) {
    const int c = next_;
    s_.col(c) = (x - last_x_).cast<float>();
    y_.col(c) = (g - last_g_).cast<float>();
    const auto s = s_.col(c).cast<double>(), y = y_.col(c).cast<double>();
    const double sy = s.dot(y);
    // Relative to |s| |y|: rounding alone gives a curvature of about 1e-7 of that.
    if (sy > 1e-5 * s.norm() * y.norm()) {
      rho_[c] = 1.0 / sy;
      count_ = std::min(count_ + 1, history_);
      next_ = (next_ + 1) % history_;
    }
  }
  last_x_.resize(size_);
  last_x_ = x;
  last_g_.resize(size_);
  last_g_ = g;
  has_last_ = true;
}

void Lbfgs::apply(const Eigen::VectorXd& g, const std::function<void(Eigen::VectorXd&)>& h0, Eigen::VectorXd& out) {
  out.resize(size_);
  out = g;
  // Newest to oldest, then H0, then oldest to newest.
  for (int k = 0; k < count_; ++k) {
    const int j = (next_ - 1 - k + history_) % history_;
    alpha_[j] = rho_[j] * s_.col(j).cast<double>().dot(out);
    out.noalias() -= alpha_[j] * y_.col(j).cast<double>();
  }
  h0(out);
  for (int k = count_ - 1; k >= 0; --k) {
    const int j = (next_ - 1 - k + history_) % history_;
    const double beta = rho_[j] * y_.col(j).cast<double>().dot(out);
    out.noalias() += (alpha_[j] - beta) * s_.col(j).cast<double>();
  }
}

}  // namespace arap
