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

namespace {

// out += a u, then the dot of v with the updated out (0 without v): one pass over out instead of two, since
// the recursion streams the pairs from memory once the mesh is large.
double update_then_dot(Eigen::VectorXd& out, double a, const float* u, const float* v) {
  double* o = out.data();
  const Eigen::Index n = out.size();
  double sum = 0.0;
  if (!v) {
#pragma omp simd
    for (Eigen::Index i = 0; i < n; ++i) o[i] += a * u[i];
    return sum;
  }
#pragma omp simd reduction(+ : sum)
  for (Eigen::Index i = 0; i < n; ++i) {
    o[i] += a * u[i];
    sum += v[i] * o[i];
  }
  return sum;
}

double dot(const float* v, const Eigen::VectorXd& x) {
  double sum = 0.0;
#pragma omp simd reduction(+ : sum)
  for (Eigen::Index i = 0; i < x.size(); ++i) sum += v[i] * x[i];
  return sum;
}

}  // namespace

void Lbfgs::apply(const Eigen::VectorXd& g, const std::function<void(Eigen::VectorXd&)>& h0, Eigen::VectorXd& out) {
  out.resize(size_);
  out = g;
  // Pair k = 0 is the newest. Newest to oldest: alpha_k = rho_k s_k . q, q -= alpha_k y_k; then H0; then
  // oldest to newest: beta = rho_k y_k . r, r += (alpha_k - beta) s_k. Each update is fused with the next
  // pair's dot.
  const auto pair = [&](int k) { return (next_ - 1 - k + 2 * history_) % history_; };
  if (count_ > 0) alpha_[pair(0)] = rho_[pair(0)] * dot(s_.col(pair(0)).data(), out);
  for (int k = 0; k < count_; ++k) {
    const int j = pair(k);
    const bool more = k + 1 < count_;
    const double d = update_then_dot(out, -alpha_[j], y_.col(j).data(), more ? s_.col(pair(k + 1)).data() : nullptr);
    if (more) alpha_[pair(k + 1)] = rho_[pair(k + 1)] * d;
  }
  h0(out);
  double beta = count_ > 0 ? rho_[pair(count_ - 1)] * dot(y_.col(pair(count_ - 1)).data(), out) : 0.0;
  for (int k = count_ - 1; k >= 0; --k) {
    const int j = pair(k);
    const bool more = k > 0;
    const double d = update_then_dot(out, alpha_[j] - beta, s_.col(j).data(), more ? y_.col(pair(k - 1)).data() : nullptr);
    if (more) beta = rho_[pair(k - 1)] * d;
  }
}

}  // namespace arap
