#include "arap/rotation.h"

#include <Eigen/SVD>
#include <cmath>

namespace arap {

Eigen::Matrix3d fit_rotation_svd(const Eigen::Matrix3d& covariance) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  if ((v * u.transpose()).determinant() < 0) u.col(2) = -u.col(2);  // the smallest singular value's column
  return v * u.transpose();
}

namespace {

// Solves M x = g for a symmetric 3x3 M by Cholesky; false when M is not clearly positive definite.
bool solve_spd(const Eigen::Matrix3d& m, const Eigen::Vector3d& g, Eigen::Vector3d& x) {
  constexpr double eps = 1e-10;  // M is O(1): the covariance is normalised
  const double l00 = m(0, 0);
  if (!(l00 > eps)) return false;
  const double a = std::sqrt(l00);
  const double l10 = m(1, 0) / a, l20 = m(2, 0) / a;
  const double d1 = m(1, 1) - l10 * l10;
  if (!(d1 > eps)) return false;
  const double b = std::sqrt(d1);
  const double l21 = (m(2, 1) - l20 * l10) / b;
  const double d2 = m(2, 2) - l20 * l20 - l21 * l21;
  if (!(d2 > eps)) return false;
  const double c = std::sqrt(d2);
  const double y0 = g[0] / a, y1 = (g[1] - l10 * y0) / b, y2 = (g[2] - l20 * y0 - l21 * y1) / c;
  x[2] = y2 / c;
  x[1] = (y1 - l21 * x[2]) / b;
  x[0] = (y0 - l10 * x[1] - l20 * x[2]) / a;
  return true;
}

}  // namespace

// Newton's method on f(R) = tr(R^T A), A = S^T, over rotations R = R0 exp([d]x): with B = R0^T A,
// f ~ tr B + g.d - 1/2 d^T M d where g = (B21 - B12, B02 - B20, B10 - B01) and M = tr(B) I - sym(B).
// M is positive definite exactly at the maximum (its eigenvalues are the pairwise sums of sym(B)'s), so
// a Cholesky failure means "not near the maximum" and sends the cell to the SVD.
Eigen::Matrix3d fit_rotation(const Eigen::Matrix3d& covariance, Eigen::Quaterniond& warm) {
  const double norm = covariance.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return warm.toRotationMatrix();  // every rotation is optimal
  const Eigen::Matrix3d a = covariance.transpose() / norm;
  Eigen::Quaterniond q = warm;
  for (int iteration = 0; iteration < 8; ++iteration) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Eigen::Matrix3d b = r.transpose() * a;
    const Eigen::Vector3d g(b(2, 1) - b(1, 2), b(0, 2) - b(2, 0), b(1, 0) - b(0, 1));
    Eigen::Matrix3d m = -0.5 * (b + b.transpose());
    m.diagonal().array() += b.trace();
    Eigen::Vector3d d;
    if (!solve_spd(m, g, d)) break;
    // q <- q (1, d/2), normalised: the rotation by d to second order, which keeps Newton quadratic.
    q = q * Eigen::Quaterniond(1.0, 0.5 * d.x(), 0.5 * d.y(), 0.5 * d.z());
    q.normalize();
    if (d.squaredNorm() < 1e-18) {  // the step was below 1e-9 rad: the error left is below 1e-16
      warm = q;
      return q.toRotationMatrix();
    }
  }
  const Eigen::Matrix3d r = fit_rotation_svd(covariance);
  warm = Eigen::Quaterniond(r);
  return r;
}

}  // namespace arap
