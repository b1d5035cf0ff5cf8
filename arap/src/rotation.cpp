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

// Solves M x = g for a symmetric 3x3 M by LDL^T; false when a pivot is not clearly positive relative to
// M's size (M is not positive definite: the start is not near the maximum).
bool solve_spd(const Eigen::Matrix3d& m, const Eigen::Vector3d& g, Eigen::Vector3d& x) {
  const double eps = 1e-10 * (std::abs(m(0, 0)) + std::abs(m(1, 1)) + std::abs(m(2, 2)));
  const double d0 = m(0, 0);
  if (!(d0 > eps)) return false;
  const double i0 = 1.0 / d0;
  const double l10 = m(1, 0) * i0, l20 = m(2, 0) * i0;
  const double d1 = m(1, 1) - l10 * m(1, 0);
  if (!(d1 > eps)) return false;
  const double i1 = 1.0 / d1;
  const double l21 = (m(2, 1) - l20 * m(1, 0)) * i1;
  const double d2 = m(2, 2) - l20 * m(2, 0) - l21 * l21 * d1;
  if (!(d2 > eps)) return false;
  const double y0 = g[0], y1 = g[1] - l10 * y0, y2 = g[2] - l20 * y0 - l21 * y1;
  x[2] = y2 / d2;
  x[1] = y1 * i1 - l21 * x[2];
  x[0] = y0 * i0 - l10 * x[1] - l20 * x[2];
  return true;
}

}  // namespace

// Newton's method on f(R) = tr(R^T A), A = S^T, over rotations R = R0 exp([d]x): with B = R0^T A,
// f ~ tr B + g.d - 1/2 d^T M d where g = (B21 - B12, B02 - B20, B10 - B01) and M = tr(B) I - sym(B).
// M is positive definite exactly at the maximum (its eigenvalues are the pairwise sums of sym(B)'s), so
// a failed LDL^T means "not near the maximum" and sends the cell to the SVD. The step d is invariant to
// the scale of S, so S needs no normalisation.
Eigen::Matrix3d fit_rotation(const Eigen::Matrix3d& covariance, Eigen::Quaterniond& warm) {
  if (!covariance.allFinite()) return fit_rotation_svd(covariance);
  if (covariance.isZero(0.0)) return warm.toRotationMatrix();  // every rotation is optimal
  Eigen::Quaterniond q = warm;
  for (int iteration = 0; iteration < 8; ++iteration) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Eigen::Matrix3d b = r.transpose() * covariance.transpose();
    const Eigen::Vector3d g(b(2, 1) - b(1, 2), b(0, 2) - b(2, 0), b(1, 0) - b(0, 1));
    const double t = b.trace();
    Eigen::Matrix3d m;
    m << t - b(0, 0), -0.5 * (b(0, 1) + b(1, 0)), -0.5 * (b(0, 2) + b(2, 0)),
        -0.5 * (b(0, 1) + b(1, 0)), t - b(1, 1), -0.5 * (b(1, 2) + b(2, 1)),
        -0.5 * (b(0, 2) + b(2, 0)), -0.5 * (b(1, 2) + b(2, 1)), t - b(2, 2);
    Eigen::Vector3d d;
    if (!solve_spd(m, g, d)) break;
    const double step2 = d.squaredNorm();
    if (step2 < 1e-26) {  // already at the maximum to 1e-13 rad
      warm = q;
      return r;
    }
    // q <- q (1, d/2), normalised: the rotation by d to second order, which keeps Newton quadratic.
    q = q * Eigen::Quaterniond(1.0, 0.5 * d.x(), 0.5 * d.y(), 0.5 * d.z());
    q.normalize();
    if (step2 < 1e-12) {  // a step below 1e-6 rad leaves an error of order 1e-12 (Newton is quadratic)
      warm = q;
      return q.toRotationMatrix();
    }
  }
  const Eigen::Matrix3d r = fit_rotation_svd(covariance);
  warm = Eigen::Quaterniond(r);
  return r;
}

}  // namespace arap
