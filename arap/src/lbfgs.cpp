#include "lbfgs.h"

#include <algorithm>
#include <cmath>

namespace arap {

Lbfgs::Lbfgs(Eigen::Index size, int history) { reshape(size, history); }

void Lbfgs::reshape(Eigen::Index size, int history) {
  restart();
  if (size == size_ && history == history_ && s_.rows() == size) return;
  size_ = size, history_ = history;
  s_.resize(size, history), y_.resize(size, history), z_.resize(size, history);
  rho_.resize(history), alpha_.resize(history);
}

void Lbfgs::record(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::VectorXd& h0g) {
  if (!has_last_) {
    for (auto [to, from] : {std::pair{&last_x_, &x}, {&last_g_, &g}, {&last_h0g_, &h0g}}) {
      to->resize(size_);
      *to = *from;
    }
    has_last_ = true;
    return;
  }
  // One pass: the pair into the next slot, its products, and the point kept for the next pair.
  const int c = next_;
  float *s = s_.col(c).data(), *y = y_.col(c).data(), *z = z_.col(c).data();
  double *lx = last_x_.data(), *lg = last_g_.data(), *lh = last_h0g_.data();
  double sy = 0, ss = 0, yy = 0, yz = 0;
#pragma omp simd reduction(+ : sy, ss, yy, yz)
  for (Eigen::Index i = 0; i < size_; ++i) {
    s[i] = static_cast<float>(x[i] - lx[i]), y[i] = static_cast<float>(g[i] - lg[i]);
    z[i] = static_cast<float>(h0g[i] - lh[i]);
    const double si = s[i], yi = y[i];
    sy += si * yi, ss += si * si, yy += yi * yi, yz += yi * z[i];
    lx[i] = x[i], lg[i] = g[i], lh[i] = h0g[i];
  }
  // Relative to |s| |y|: rounding alone gives a curvature of about 1e-7 of that.
  if (sy > 1e-5 * std::sqrt(ss * yy)) {
    gamma_ = yz > 0 ? std::clamp(sy / yz, 1.0, 2.0) : 1.0;
    rho_[c] = 1.0 / sy;
    count_ = std::min(count_ + 1, history_);
    next_ = (next_ + 1) % history_;
  } else if (count_ == history_) {
    --count_;  // the slot held the oldest pair, now overwritten
  }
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

void Lbfgs::apply(const Eigen::VectorXd& v, const Eigen::VectorXd& h0v, Eigen::VectorXd& out) {
  out.resize(size_);
  out = h0v;
  if (count_ == 0) return;  // the local-global step, unscaled
  // Pair k = 0 is the newest. Newest to oldest: alpha_k = rho_k s_k . q, q -= alpha_k y_k; then r = gamma H0 q
  // = gamma (H0 v - sum alpha_k z_k); then oldest to newest: beta = rho_k y_k . r, r += (alpha_k - beta) s_k.
  // Each update is fused with the next dot.
  const auto pair = [&](int k) { return (next_ - 1 - k + 2 * history_) % history_; };
  q_.resize(size_);
  q_ = v;
  alpha_[pair(0)] = rho_[pair(0)] * dot(s_.col(pair(0)).data(), q_);
  for (int k = 0; k + 1 < count_; ++k) {  // (the last q is not needed)
    const double d = update_then_dot(q_, -alpha_[pair(k)], y_.col(pair(k)).data(), s_.col(pair(k + 1)).data());
    alpha_[pair(k + 1)] = rho_[pair(k + 1)] * d;
  }
  // r = gamma (H0 v - sum alpha_k z_k), in blocks so that r is streamed once for all the pairs.
  double beta = 0.0;
  {
    constexpr Eigen::Index block = 512;
    const float* oldest_y = y_.col(pair(count_ - 1)).data();
    for (Eigen::Index begin = 0; begin < size_; begin += block) {
      const Eigen::Index n = std::min(block, size_ - begin);
      double* r = out.data() + begin;
      for (int k = 0; k < count_; ++k) {
        const float* z = z_.col(pair(k)).data() + begin;
        const double a = alpha_[pair(k)];
#pragma omp simd
        for (Eigen::Index i = 0; i < n; ++i) r[i] -= a * z[i];
      }
      double sum = 0.0;
#pragma omp simd reduction(+ : sum)
      for (Eigen::Index i = 0; i < n; ++i) {
        r[i] *= gamma_;
        sum += oldest_y[begin + i] * r[i];
      }
      beta += sum;
    }
    beta *= rho_[pair(count_ - 1)];
  }
  for (int k = count_ - 1; k >= 0; --k) {
    const int j = pair(k);
    const bool more = k > 0;
    const double d = update_then_dot(out, alpha_[j] - beta, s_.col(j).data(), more ? y_.col(pair(k - 1)).data() : nullptr);
    if (more) beta = rho_[pair(k - 1)] * d;
  }
}

}  // namespace arap
