#include "lbfgs.h"

#include <algorithm>
#include <cmath>

namespace arap {

Lbfgs::Lbfgs(Eigen::Index size, int history) { reshape(size, history); }

void Lbfgs::reshape(Eigen::Index size, int history) {
  restart();
  if (size == size_ && history == history_ && s_.rows() == size) return;
  size_ = size, history_ = history;
  // Zero-filled, so that the pages are touched here and not in the first iterations.
  for (Eigen::MatrixXf* m : {&s_, &y_, &z_}) m->setZero(size, history);
  for (Eigen::VectorXd* v : {&last_x_, &last_g_, &last_h0g_, &q_}) v->setZero(size);
  rho_.resize(history), alpha_.resize(history);
}

// f(begin, end, sums) over fixed blocks of the unknowns (block_sums: the same sums for any thread count).
template <int K, class F>
std::array<double, K> Lbfgs::blocks(ThreadPool* pool, const F& f) {
  std::array<double, K> sums{};
  block_sums(static_cast<std::size_t>(size_), 4096, K, pool, partial_, sums.data(),
             [&](std::size_t begin, std::size_t end, double* sum) {
               f(static_cast<Eigen::Index>(begin), static_cast<Eigen::Index>(end), sum);
             });
  return sums;
}

void Lbfgs::record(const Eigen::VectorXd& x, const Eigen::VectorXd& g, const Eigen::VectorXd& h0g, ThreadPool* pool) {
  double *lx = last_x_.data(), *lg = last_g_.data(), *lh = last_h0g_.data();
  if (!has_last_) {
    blocks<1>(pool, [&](Eigen::Index begin, Eigen::Index end, double*) {
      for (Eigen::Index i = begin; i < end; ++i) lx[i] = x[i], lg[i] = g[i], lh[i] = h0g[i];
    });
    has_last_ = true;
    return;
  }
  // One pass: the pair into the next slot, its products, and the point kept for the next pair.
  const int c = next_;
  float *s = s_.col(c).data(), *y = y_.col(c).data(), *z = z_.col(c).data();
  const auto [sy, ss, yy, yz] = blocks<4>(pool, [&](Eigen::Index begin, Eigen::Index end, double* sum) {
    double a = 0, b = 0, d = 0, e = 0;
#pragma omp simd reduction(+ : a, b, d, e)
    for (Eigen::Index i = begin; i < end; ++i) {
      s[i] = static_cast<float>(x[i] - lx[i]), y[i] = static_cast<float>(g[i] - lg[i]);
      z[i] = static_cast<float>(h0g[i] - lh[i]);
      const double si = s[i], yi = y[i];
      a += si * yi, b += si * si, d += yi * yi, e += yi * z[i];
      lx[i] = x[i], lg[i] = g[i], lh[i] = h0g[i];
    }
    sum[0] = a, sum[1] = b, sum[2] = d, sum[3] = e;
  });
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

double Lbfgs::apply(const Eigen::VectorXd& v, const Eigen::VectorXd& h0v, Eigen::VectorXd& out, ThreadPool* pool) {
  out.resize(size_);
  double* r = out.data();
  if (count_ == 0) {  // the local-global step, unscaled
    return blocks<1>(pool, [&](Eigen::Index begin, Eigen::Index end, double* sum) {
      double a = 0;
#pragma omp simd reduction(+ : a)
      for (Eigen::Index i = begin; i < end; ++i) r[i] = h0v[i], a += v[i] * r[i];
      sum[0] = a;
    })[0];
  }
  // Pair k = 0 is the newest. Newest to oldest: alpha_k = rho_k s_k . q, q -= alpha_k y_k (q starting at v);
  // then r = gamma H0 q = gamma (H0 v - sum alpha_k z_k); then oldest to newest: beta = rho_k y_k . r,
  // r += (alpha_k - beta) s_k. Each pass is one of the updates with the next dot fused into it.
  const auto pair = [&](int k) { return (next_ - 1 - k + 2 * history_) % history_; };
  const auto col = [](const Eigen::MatrixXf& m, int j) { return m.col(j).data(); };
  double* q = q_.data();
  alpha_[pair(0)] = rho_[pair(0)] * blocks<1>(pool, [&](Eigen::Index begin, Eigen::Index end, double* sum) {
    const float* s0 = col(s_, pair(0));
    double a = 0;
#pragma omp simd reduction(+ : a)
    for (Eigen::Index i = begin; i < end; ++i) a += s0[i] * v[i];
    sum[0] = a;
  })[0];
  for (int k = 0; k + 1 < count_; ++k) {  // (the last q is not needed)
    const double* from = k == 0 ? v.data() : q;
    const float *y = col(y_, pair(k)), *s = col(s_, pair(k + 1));
    const double a = alpha_[pair(k)];
    alpha_[pair(k + 1)] = rho_[pair(k + 1)] * blocks<1>(pool, [&](Eigen::Index begin, Eigen::Index end, double* sum) {
      double d = 0;
#pragma omp simd reduction(+ : d)
      for (Eigen::Index i = begin; i < end; ++i) q[i] = from[i] - a * y[i], d += s[i] * q[i];
      sum[0] = d;
    })[0];
  }
  // r, its block streamed once for all the pairs' z.
  double beta = rho_[pair(count_ - 1)] * blocks<1>(pool, [&](Eigen::Index begin, Eigen::Index end, double* sum) {
    const Eigen::Index n = end - begin;
    double* rb = r + begin;
    for (Eigen::Index i = 0; i < n; ++i) rb[i] = h0v[begin + i];
    for (int k = 0; k < count_; ++k) {
      const float* z = col(z_, pair(k)) + begin;
      const double a = alpha_[pair(k)];
#pragma omp simd
      for (Eigen::Index i = 0; i < n; ++i) rb[i] -= a * z[i];
    }
    const float* y = col(y_, pair(count_ - 1)) + begin;
    double d = 0;
#pragma omp simd reduction(+ : d)
    for (Eigen::Index i = 0; i < n; ++i) rb[i] *= gamma_, d += y[i] * rb[i];
    sum[0] = d;
  })[0];
  double vr = 0.0;
  for (int k = count_ - 1; k >= 0; --k) {
    const float* s = col(s_, pair(k));
    const float* next = k > 0 ? col(y_, pair(k - 1)) : nullptr;
    const double a = alpha_[pair(k)] - beta;
    const double d = blocks<1>(pool, [&](Eigen::Index begin, Eigen::Index end, double* sum) {
      double e = 0;
      if (next) {
#pragma omp simd reduction(+ : e)
        for (Eigen::Index i = begin; i < end; ++i) r[i] += a * s[i], e += next[i] * r[i];
      } else {  // the last pass: v . H v
#pragma omp simd reduction(+ : e)
        for (Eigen::Index i = begin; i < end; ++i) r[i] += a * s[i], e += v[i] * r[i];
      }
      sum[0] = e;
    })[0];
    if (k > 0) beta = rho_[pair(k - 1)] * d;
    else vr = d;
  }
  return vr;
}

}  // namespace arap
