// The fast rotation fits (scalar and batched) against JacobiSVD, reflections and degenerate covariances
// included.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "arap/rotation.h"
#include "rotation_batch.h"

namespace arap {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

void expect_rotation(const Eigen::Matrix3d& r) {
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(Rotation, MatchesSvdOnRandomCovariances) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> scale(0.01, 10);
  int reflections = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // S = U diag(s) V^T with a sign flip on some: det(S) < 0 asks for the reflection-free answer.
    Eigen::Vector3d s(scale(rng), scale(rng), scale(rng));
    if (trial % 3 == 0) s[2] = -s[2];
    if (trial % 7 == 0) s[2] = 0.0;  // rank 2, as for a flat cell
    reflections += s[2] < 0;
    const Eigen::Matrix3d cov = random_rotation(rng) * s.asDiagonal() * random_rotation(rng) * std::pow(10.0, n(rng));
    Eigen::Quaterniond warm = trial % 2 ? Eigen::Quaterniond::Identity() : Eigen::Quaterniond(random_rotation(rng));
    const Eigen::Matrix3d fast = fit_rotation(cov, warm), svd = fit_rotation_svd(cov);
    expect_rotation(fast);
    EXPECT_LT((fast - svd).cwiseAbs().maxCoeff(), 1e-10) << "trial " << trial << "\n" << cov;
    EXPECT_LT((warm.toRotationMatrix() - svd).cwiseAbs().maxCoeff(), 1e-10) << "the warm start is updated";
  }
  EXPECT_GT(reflections, 5000);
}

TEST(Rotation, WarmStartFromTheAnswerAndFromItsOpposite) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Matrix3d r = random_rotation(rng);
    const Eigen::Matrix3d cov = (r * Eigen::Vector3d(3, 2, 1).asDiagonal()).transpose();  // tr(R S) is largest at r
    Eigen::Quaterniond exact(r);
    EXPECT_LT((fit_rotation(cov, exact) - r).cwiseAbs().maxCoeff(), 1e-12);
    // A start rotated by 180 degrees about a principal axis is a critical point, not the maximum.
    Eigen::Quaterniond opposite(r * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix());
    EXPECT_LT((fit_rotation(cov, opposite) - r).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// The batch fits from w (p* w); whatever it accepts must be the SVD's answer, and near starts must be
// accepted (that is the fast path).
TEST(RotationBatch, AcceptsOnlyTheMaximumAndExtrapolatesTheWarmStart) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> scale(0.01, 10), angle(0.0, 1.0);
  int accepted_near = 0, near = 0, accepted_far = 0, far = 0, degenerate_lanes = 0, rejected_degenerate = 0;
  int close = 0, accepted_close = 0, mid = 0, accepted_mid = 0;
  auto rotation_about = [&](double radians) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(radians, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()));
  };
  for (int round = 0; round < 200; ++round) {
    RotationBatch batch;
    const int count = 1 + round % RotationBatch::size;
    // Every fourth batch starts all its lanes within 1e-8 rad of the answer: one Newton step settles it.
    const bool close_round = round % 4 == 3;
    std::vector<Eigen::Matrix3d> cov(static_cast<std::size_t>(count));
    std::vector<Eigen::Quaterniond> start(static_cast<std::size_t>(count));
    for (int lane = 0; lane < count; ++lane) {
      Eigen::Vector3d s(scale(rng), scale(rng), scale(rng));
      if (lane % 3 == 0) s[2] = -s[2];  // det S < 0: the answer is still a rotation
      Eigen::Matrix3d& c = cov[static_cast<std::size_t>(lane)];
      c = random_rotation(rng) * s.asDiagonal() * random_rotation(rng) * std::pow(10.0, n(rng));
      const Eigen::Quaterniond answer(fit_rotation_svd(c));  // before the degenerate lanes spoil c
      if (lane == 5 && !close_round) c.setZero();
      if (lane == 6 && !close_round) c(1, 2) = std::numeric_limits<double>::quiet_NaN();
      // The last rotation q and the one before p, so that q (p* q) lands `off` radians from the answer.
      // Lanes alternate near (1e-3 rad), then middling (0.05-0.5 rad: three to six Newton steps) or far
      // (up to 3 rad: often outside the region where Newton's M is positive definite).
      const double off = close_round     ? 1e-8 * angle(rng)
                         : lane % 2      ? 1e-3 * angle(rng)
                         : lane % 4 == 2 ? 0.05 + 0.45 * angle(rng)
                                         : 3.0 * angle(rng);
      const Eigen::Quaterniond step = rotation_about(0.05 * angle(rng));
      const Eigen::Quaterniond target = answer * rotation_about(off);
      const Eigen::Quaterniond q = target * step.conjugate(), p = q * step.conjugate();
      start[static_cast<std::size_t>(lane)] = q * (p.conjugate() * q);
      const double qs[4] = {q.w(), q.x(), q.y(), q.z()}, ps[4] = {p.w(), p.x(), p.y(), p.z()};
      for (int k = 0; k < 4; ++k) batch.q[k][lane] = qs[k], batch.p[k][lane] = ps[k];
      for (int k = 0; k < 9; ++k) batch.s[k][lane] = c(k / 3, k % 3);
    }
    fit_rotations(batch, count);
    for (int lane = 0; lane < count; ++lane) {
      const Eigen::Matrix3d& c = cov[static_cast<std::size_t>(lane)];
      const Eigen::Quaterniond& st = start[static_cast<std::size_t>(lane)];
      EXPECT_LT(
          std::abs(std::abs(st.dot(Eigen::Quaterniond(batch.p[0][lane], batch.p[1][lane], batch.p[2][lane], batch.p[3][lane]))) -
                   1.0),
          1e-12)
          << "the start is reported: round " << round << " lane " << lane;
      const bool degenerate = !close_round && (lane == 5 || lane == 6);
      if (degenerate) {
        ++degenerate_lanes;
        rejected_degenerate += batch.accepted[lane] == 0.0;
        continue;
      }
      const bool is_near = lane % 2 == 1, is_mid = lane % 4 == 2;
      if (close_round) ++close;
      else (is_near ? near : is_mid ? mid : far) += 1;
      if (batch.accepted[lane] == 0.0) continue;
      if (close_round) ++accepted_close;
      else (is_near ? accepted_near : is_mid ? accepted_mid : accepted_far) += 1;
      Eigen::Matrix3d r;
      for (int k = 0; k < 9; ++k) r(k / 3, k % 3) = batch.r[k][lane];
      expect_rotation(r);
      const Eigen::Matrix3d svd = fit_rotation_svd(c);
      EXPECT_LT((r - svd).cwiseAbs().maxCoeff(), 1e-10) << "round " << round << " lane " << lane << "\n" << c;
      const Eigen::Quaterniond q(batch.q[0][lane], batch.q[1][lane], batch.q[2][lane], batch.q[3][lane]);
      EXPECT_LT((q.toRotationMatrix() - r).cwiseAbs().maxCoeff(), 1e-14);
      EXPECT_NEAR(batch.trace[lane], r.cwiseProduct(c.transpose()).sum(), 1e-12 * c.norm());
    }
  }
  EXPECT_EQ(rejected_degenerate, degenerate_lanes) << "zero and non-finite covariances go to the scalar fit";
  EXPECT_GT(accepted_near, 0.95 * near);
  EXPECT_EQ(accepted_close, close);
  // (Not all: a batch stops when fewer than an eighth of its lanes still move, leaving them to the scalar fit.)
  EXPECT_GT(accepted_mid, 0.9 * mid) << "the batch takes the steps a middling start needs";
  EXPECT_LT(accepted_far, far) << "far starts are sent to the scalar fit, at least sometimes";
}

// Covariances scale with the square of the mesh's size. The batch keeps its fast path for meshes from
// 1e-30 to 1e30 across (covariances 1e-60 to 1e60); beyond, where its determinant under- or overflows, it
// must refuse the lanes (the scalar fit, which normalises, takes them), never accept a wrong answer.
TEST(RotationBatch, TheFastPathHoldsAcrossScalesAndRefusesBeyond) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> scale(0.5, 2.0);
  for (double size : {1e-180, 1e-60, 1.0, 1e60, 1e190}) {
    RotationBatch batch;
    std::vector<Eigen::Matrix3d> cov(RotationBatch::size);
    for (int lane = 0; lane < RotationBatch::size; ++lane) {
      Eigen::Matrix3d& c = cov[static_cast<std::size_t>(lane)];
      c = random_rotation(rng) * Eigen::Vector3d(scale(rng), scale(rng), scale(rng)).asDiagonal() * random_rotation(rng) * size;
      const Eigen::Quaterniond q(Eigen::Quaterniond(fit_rotation_svd(c)) *
                                 Eigen::Quaterniond(Eigen::AngleAxisd(1e-3, Eigen::Vector3d::UnitY())));
      const double qs[4] = {q.w(), q.x(), q.y(), q.z()};
      for (int k = 0; k < 4; ++k) batch.q[k][lane] = batch.p[k][lane] = qs[k];
      for (int k = 0; k < 9; ++k) batch.s[k][lane] = c(k / 3, k % 3);
    }
    fit_rotations(batch, RotationBatch::size);
    const bool in_range = size >= 1e-60 && size <= 1e60;
    for (int lane = 0; lane < RotationBatch::size; ++lane) {
      const Eigen::Matrix3d& c = cov[static_cast<std::size_t>(lane)];
      if (batch.accepted[lane] == 0.0) {
        EXPECT_FALSE(in_range) << "size " << size << " lane " << lane << " left the fast path";
        Eigen::Quaterniond warm(batch.p[0][lane], batch.p[1][lane], batch.p[2][lane], batch.p[3][lane]);
        EXPECT_LT((fit_rotation(c, warm) - fit_rotation_svd(c)).cwiseAbs().maxCoeff(), 1e-10) << "the scalar fit, " << size;
        continue;
      }
      Eigen::Matrix3d r;
      for (int k = 0; k < 9; ++k) r(k / 3, k % 3) = batch.r[k][lane];
      EXPECT_LT((r - fit_rotation_svd(c)).cwiseAbs().maxCoeff(), 1e-10) << size;
    }
  }
}

TEST(RotationBatch, StreamedRotationsArriveWhole) {
  // A whole batch goes out by non-temporal stores, a partial one by copy; both must land exactly, and
  // leave what follows alone.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Rotation, CacheAligned<Rotation>> out(3 * RotationBatch::size);
  for (const int count : {RotationBatch::size, 17}) {
    alignas(64) Rotation fitted[RotationBatch::size];
    for (Rotation& r : fitted)
      for (double& c : r.c) c = u(rng);
    const Rotation marker{{9, 9, 9, 9, 9, 9, 9, 9, 9}};
    std::fill(out.begin(), out.end(), marker);
    stream_rotations(fitted, count, out.data() + RotationBatch::size);
    stream_fence();
    for (int i = 0; i < 3 * RotationBatch::size; ++i) {
      const bool inside = i >= RotationBatch::size && i < RotationBatch::size + count;
      const Rotation& want = inside ? fitted[i - RotationBatch::size] : marker;
      for (int k = 0; k < 9; ++k) ASSERT_EQ(out[static_cast<std::size_t>(i)].c[k], want.c[k]) << count << " " << i;
    }
  }
}

TEST(Rotation, ZeroCovarianceKeepsTheWarmStart) {
  Eigen::Quaterniond warm(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  const Eigen::Matrix3d r = fit_rotation(Eigen::Matrix3d::Zero(), warm);
  EXPECT_LT((r - warm.toRotationMatrix()).norm(), 1e-15);
}

}  // namespace
}  // namespace arap
