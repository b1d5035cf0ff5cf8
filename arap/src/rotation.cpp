#include "arap/rotation.h"

#include <Eigen/SVD>
#include <cmath>

#include "arap/weights.h"

namespace arap {

Eigen::Matrix3d fit_rotation_svd(const Eigen::Matrix3d& covariance) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  if ((v * u.transpose()).determinant() < 0) u.col(2) = -u.col(2);  // the smallest singular value's column
  return v * u.transpose();
}

namespace {

// Solves M x = g for a symmetric 3x3 M by Cramer's rule (one division); false when M is not clearly
// positive definite by Sylvester's criterion (leading minors relative to M's size): then the start is not
// near the maximum.
// M and g are divided by M's size first: x is the same, and the determinant (the size cubed) cannot
// underflow or overflow.
bool solve_spd(Eigen::Matrix3d m, Eigen::Vector3d g, Eigen::Vector3d& x) {
  const double size = std::abs(m(0, 0)) + std::abs(m(1, 1)) + std::abs(m(2, 2));
  if (!(size > 0.0)) return false;
  m /= size, g /= size;
  const double scale = std::abs(m(0, 0)) + std::abs(m(1, 1)) + std::abs(m(2, 2));
  const double eps = 1e-10 * scale;
  const double c00 = m(1, 1) * m(2, 2) - m(1, 2) * m(1, 2);
  const double c01 = m(0, 2) * m(1, 2) - m(0, 1) * m(2, 2);
  const double c02 = m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1);
  const double det = m(0, 0) * c00 + m(0, 1) * c01 + m(0, 2) * c02;
  const double minor2 = m(0, 0) * m(1, 1) - m(0, 1) * m(0, 1);
  if (!(m(0, 0) > eps) || !(minor2 > eps * scale) || !(det > eps * scale * scale)) return false;
  const double c11 = m(0, 0) * m(2, 2) - m(0, 2) * m(0, 2);
  const double c12 = m(0, 2) * m(0, 1) - m(0, 0) * m(1, 2);
  const double inv = 1.0 / det;
  x[0] = (c00 * g[0] + c01 * g[1] + c02 * g[2]) * inv;
  x[1] = (c01 * g[0] + c11 * g[1] + c12 * g[2]) * inv;
  x[2] = (c02 * g[0] + c12 * g[1] + minor2 * g[2]) * inv;
  return true;
}

}  // namespace

// Newton's method on f(R) = tr(R^T A), A = S^T, over rotations R = R0 exp([d]x): with B = R0^T A,
// f ~ tr B + g.d - 1/2 d^T M d where g = (B21 - B12, B02 - B20, B10 - B01) and M = tr(B) I - sym(B).
// M is positive definite exactly at the maximum (its eigenvalues are the pairwise sums of sym(B)'s), so
// a failed positive-definiteness test means "not near the maximum" and sends the cell to the SVD. The step d is invariant to
// the scale of S; solve_spd normalises M only so that its determinant stays in range.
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
    m << t - b(0, 0), -0.5 * (b(0, 1) + b(1, 0)), -0.5 * (b(0, 2) + b(2, 0)), -0.5 * (b(0, 1) + b(1, 0)), t - b(1, 1),
        -0.5 * (b(1, 2) + b(2, 1)), -0.5 * (b(0, 2) + b(2, 0)), -0.5 * (b(1, 2) + b(2, 1)), t - b(2, 2);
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

std::vector<Eigen::Matrix3d> vertex_rotations(const Mesh& rest, const Positions& pose) {
  // Clamped weights: a negative cotangent (an obtuse corner) cannot turn a covariance the wrong way.
  const CornerWeights w = corner_weights(rest, Weights::cotangent_clamped);
  std::vector<Eigen::Matrix3d> s(static_cast<std::size_t>(rest.vertex_count()), Eigen::Matrix3d::Zero());
  for (int f = 0; f < rest.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = rest.triangles(f, (k + 1) % 3), b = rest.triangles(f, (k + 2) % 3);
      const Eigen::Vector3d e = (rest.positions.row(a) - rest.positions.row(b)).transpose();
      const Eigen::Vector3d d = (pose.row(a) - pose.row(b)).transpose();
      const Eigen::Matrix3d term = w(f, k) * e * d.transpose();
      for (int c = 0; c < 3; ++c) s[static_cast<std::size_t>(rest.triangles(f, c))] += term;  // the rims too
    }
  std::vector<Eigen::Matrix3d> r(s.size());
  for (std::size_t v = 0; v < s.size(); ++v) {
    Eigen::Quaterniond warm = Eigen::Quaterniond::Identity();  // a pose near rest: the local step's fast fit
    r[v] = fit_rotation(s[v], warm);
  }
  return r;
}

}  // namespace arap
