#include "rotation_batch.h"

#include <algorithm>
#include <cmath>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "simd.h"

namespace arap {

namespace {

// A 3x3 matrix in named scalars (row-major), so that the lane loop has no inner loops or arrays and
// vectorises whole.
struct M3 {
  double a00, a01, a02, a10, a11, a12, a20, a21, a22;
};

// The rotation matrix of a unit quaternion.
ARAP_INLINE M3 to_matrix(double w, double x, double y, double z) {
  const double xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  return {1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy), 2.0 * (xy + wz),      1.0 - 2.0 * (xx + zz),
          2.0 * (yz - wx),       2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)};
}

// One Newton step of fit_rotation (rotation.cpp has the derivation), without branches: q moves by the
// step, `ok` clears when M is not clearly positive definite, and the squared step length is returned.
ARAP_INLINE double newton_step(const M3& s, double& w, double& x, double& y, double& z, double& ok) {
  const M3 r = to_matrix(w, x, y, z);
  // B = R^T S^T: B_ij = sum_k R_ki S_jk; only its symmetric part and the differences below are needed.
  const double b00 = r.a00 * s.a00 + r.a10 * s.a01 + r.a20 * s.a02;
  const double b01 = r.a00 * s.a10 + r.a10 * s.a11 + r.a20 * s.a12;
  const double b02 = r.a00 * s.a20 + r.a10 * s.a21 + r.a20 * s.a22;
  const double b10 = r.a01 * s.a00 + r.a11 * s.a01 + r.a21 * s.a02;
  const double b11 = r.a01 * s.a10 + r.a11 * s.a11 + r.a21 * s.a12;
  const double b12 = r.a01 * s.a20 + r.a11 * s.a21 + r.a21 * s.a22;
  const double b20 = r.a02 * s.a00 + r.a12 * s.a01 + r.a22 * s.a02;
  const double b21 = r.a02 * s.a10 + r.a12 * s.a11 + r.a22 * s.a12;
  const double b22 = r.a02 * s.a20 + r.a12 * s.a21 + r.a22 * s.a22;
  // Not normalised: the determinant (S's scale cubed) stays in range for meshes from about 1e-30 to 1e30
  // across; beyond, the test below fails (an underflow to 0, an overflow to inf) and the scalar fit, which
  // normalises, takes the cell. Normalising here cost 7% of armadillo's local step.
  const double g0 = b21 - b12, g1 = b02 - b20, g2 = b10 - b01;
  const double t = b00 + b11 + b22;
  const double m00 = t - b00, m11 = t - b11, m22 = t - b22;
  const double m01 = -0.5 * (b01 + b10), m02 = -0.5 * (b02 + b20), m12 = -0.5 * (b12 + b21);
  const double scale = std::fabs(m00) + std::fabs(m11) + std::fabs(m22);
  const double eps = 1e-10 * scale;
  const double c00 = m11 * m22 - m12 * m12, c01 = m02 * m12 - m01 * m22, c02 = m01 * m12 - m02 * m11;
  const double det = m00 * c00 + m01 * c01 + m02 * c02;
  const double minor2 = m00 * m11 - m01 * m01;
  const bool spd = (m00 > eps) & (minor2 > eps * scale) & (det > eps * scale * scale);
  ok = spd ? ok : 0.0;
  const double inv = spd ? 1.0 / det : 0.0;
  const double c11 = m00 * m22 - m02 * m02, c12 = m02 * m01 - m00 * m12;
  const double d0 = (c00 * g0 + c01 * g1 + c02 * g2) * inv;
  const double d1 = (c01 * g0 + c11 * g1 + c12 * g2) * inv;
  const double d2 = (c02 * g0 + c12 * g1 + minor2 * g2) * inv;
  // q <- q (1, d/2), normalised.
  const double hx = 0.5 * d0, hy = 0.5 * d1, hz = 0.5 * d2;
  const double nw = w - x * hx - y * hy - z * hz;
  const double nx = x + w * hx + y * hz - z * hy;
  const double ny = y + w * hy + z * hx - x * hz;
  const double nz = z + w * hz + x * hy - y * hx;
  const double norm = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
  w = nw * norm, x = nx * norm, y = ny * norm, z = nz * norm;
  return d0 * d0 + d1 * d1 + d2 * d2;
}

constexpr int max_steps = 8;

}  // namespace

namespace {

ARAP_INLINE M3 lane_covariance(const RotationBatch& batch, int lane) {
  return {batch.s[0][lane], batch.s[1][lane], batch.s[2][lane], batch.s[3][lane], batch.s[4][lane],
          batch.s[5][lane], batch.s[6][lane], batch.s[7][lane], batch.s[8][lane]};
}

}  // namespace

ARAP_SIMD_CLONES void fit_rotations(RotationBatch& batch, int count) {
  // The first step for every lane; `trace` holds its squared length until the end.
#pragma omp simd
  for (int lane = 0; lane < count; ++lane) {
    const M3 s = lane_covariance(batch, lane);
    // The warm start w (p* w), p* w being the last change.
    const double qw = batch.q[0][lane], qx = batch.q[1][lane], qy = batch.q[2][lane], qz = batch.q[3][lane];
    const double pw = batch.p[0][lane], px = -batch.p[1][lane], py = -batch.p[2][lane], pz = -batch.p[3][lane];
    const double cw = pw * qw - px * qx - py * qy - pz * qz;
    const double cx = pw * qx + qw * px + py * qz - pz * qy;
    const double cy = pw * qy + qw * py + pz * qx - px * qz;
    const double cz = pw * qz + qw * pz + px * qy - py * qx;
    double w = qw * cw - qx * cx - qy * cy - qz * cz;
    double x = qw * cx + cw * qx + qy * cz - qz * cy;
    double y = qw * cy + cw * qy + qz * cx - qx * cz;
    double z = qw * cz + cw * qz + qx * cy - qy * cx;
    batch.p[0][lane] = w, batch.p[1][lane] = x, batch.p[2][lane] = y, batch.p[3][lane] = z;
    double ok = 1.0;
    batch.trace[lane] = newton_step(s, w, x, y, z, ok);
    batch.q[0][lane] = w, batch.q[1][lane] = x, batch.q[2][lane] = y, batch.q[3][lane] = z;
    batch.accepted[lane] = ok;
  }
  // Newton converges quadratically: a step below 1e-6 rad leaves an error of order 1e-12. When every
  // lane's first step was that small (late iterations, whose warm starts are close), the batch is done;
  // otherwise the lanes still moving take more steps, up to max_steps in all as the scalar fit does
  // (early iterations, far from their warm starts, need three to six), and each is accepted once a step
  // is that small. A lane that fails the positive-definiteness test stops, not accepted; so does one
  // still moving when the batch stops.
  bool done = true;
  for (int lane = 0; lane < count; ++lane) done &= batch.accepted[lane] != 0.0 && batch.trace[lane] < 1e-12;
  if (!done) {
    alignas(64) double moving[RotationBatch::size];
#pragma omp simd
    for (int lane = 0; lane < count; ++lane) moving[lane] = batch.accepted[lane] != 0.0 && batch.trace[lane] >= 1e-12 ? 1.0 : 0.0;
    for (int step = 1; step < max_steps; ++step) {
      // The first two steps go to every lane; later ones only while an eighth of them still moves
      // (early iterations): a step costs the whole batch, and the scalar fit takes a few lanes for less.
      int still = 0;
      for (int lane = 0; lane < count; ++lane) still += moving[lane] != 0.0;
      if (still == 0 || (step > 1 && 8 * still < count)) break;
#pragma omp simd
      for (int lane = 0; lane < count; ++lane) {
        const M3 s = lane_covariance(batch, lane);
        double w = batch.q[0][lane], x = batch.q[1][lane], y = batch.q[2][lane], z = batch.q[3][lane];
        double ok = 1.0;
        const double last = newton_step(s, w, x, y, z, ok);
        const bool move = moving[lane] != 0.0;
        batch.q[0][lane] = move ? w : batch.q[0][lane], batch.q[1][lane] = move ? x : batch.q[1][lane];
        batch.q[2][lane] = move ? y : batch.q[2][lane], batch.q[3][lane] = move ? z : batch.q[3][lane];
        batch.accepted[lane] = move ? ok : batch.accepted[lane];
        moving[lane] = move && ok != 0.0 && last >= 1e-12 ? 1.0 : 0.0;
      }
    }
#pragma omp simd
    for (int lane = 0; lane < count; ++lane) batch.accepted[lane] = moving[lane] != 0.0 ? 0.0 : batch.accepted[lane];
  }
#pragma omp simd
  for (int lane = 0; lane < count; ++lane) {
    const M3 s = lane_covariance(batch, lane);
    const M3 r = to_matrix(batch.q[0][lane], batch.q[1][lane], batch.q[2][lane], batch.q[3][lane]);
    batch.r[0][lane] = r.a00, batch.r[1][lane] = r.a01, batch.r[2][lane] = r.a02;
    batch.r[3][lane] = r.a10, batch.r[4][lane] = r.a11, batch.r[5][lane] = r.a12;
    batch.r[6][lane] = r.a20, batch.r[7][lane] = r.a21, batch.r[8][lane] = r.a22;
    // tr(R S) = sum_ij R_ij S_ji.
    batch.trace[lane] = r.a00 * s.a00 + r.a01 * s.a10 + r.a02 * s.a20 + r.a10 * s.a01 + r.a11 * s.a11 + r.a12 * s.a21 +
                        r.a20 * s.a02 + r.a21 * s.a12 + r.a22 * s.a22;
  }
}

ARAP_SIMD_CLONES void load_quaternions(const float* last, const float* before, RotationBatch& batch) {
  constexpr int n = RotationBatch::size;
  for (int c = 0; c < 4; ++c) {
#pragma omp simd
    for (int lane = 0; lane < n; ++lane) {
      batch.q[c][lane] = last[c * n + lane];
      batch.p[c][lane] = before[c * n + lane];
    }
  }
}

ARAP_SIMD_CLONES void store_rotations(const RotationBatch& batch, int count, float* quaternions, Rotation* r, double* traces) {
  constexpr int n = RotationBatch::size;
  for (int c = 0; c < 4; ++c) {
#pragma omp simd
    for (int lane = 0; lane < count; ++lane) quaternions[c * n + lane] = static_cast<float>(batch.q[c][lane]);
  }
  for (int lane = 0; lane < count; ++lane) {
    // Rotation is column-major, batch.r row-major.
    double* out = r[lane].c;
    out[0] = batch.r[0][lane], out[1] = batch.r[3][lane], out[2] = batch.r[6][lane];
    out[3] = batch.r[1][lane], out[4] = batch.r[4][lane], out[5] = batch.r[7][lane];
    out[6] = batch.r[2][lane], out[7] = batch.r[5][lane], out[8] = batch.r[8][lane];
    traces[lane] = batch.trace[lane];
  }
}

ARAP_SIMD_CLONES void rotation_responses(const RotationBatch& batch, int count, const Rotation* r, const double* t, Rotation* n) {
#pragma omp simd
  for (int lane = 0; lane < count; ++lane) {
    const double* q = r[lane].c;  // R(row, col) = q[3 col + row]
    const auto ds = [&](int row, int col) { return batch.s[3 * row + col][lane]; };
    // a = vee(R^T dS^T - dS R), the first-order turn of the best rotation's axis.
    double ax = 0, ay = 0, az = 0;
    for (int k = 0; k < 3; ++k) {
      ax += q[6 + k] * ds(1, k) - q[3 + k] * ds(2, k);
      ay += q[k] * ds(2, k) - q[6 + k] * ds(0, k);
      az += q[3 + k] * ds(0, k) - q[k] * ds(1, k);
    }
    const double* c = t + 9 * lane;  // T, symmetric
    const double tx = c[0] * ax + c[3] * ay + c[6] * az;
    const double ty = c[1] * ax + c[4] * ay + c[7] * az;
    const double tz = c[2] * ax + c[5] * ay + c[8] * az;
    double* out = n[lane].c;  // N = R [t]x, column by column
    for (int k = 0; k < 3; ++k) {
      out[k] = q[3 + k] * tz - q[6 + k] * ty;
      out[3 + k] = q[6 + k] * tx - q[k] * tz;
      out[6 + k] = q[k] * ty - q[3 + k] * tx;
    }
  }
}

void stream_rotations(const Rotation* fitted, int count, Rotation* out) {
  if (count < RotationBatch::size) {
    std::copy_n(fitted, count, out);
    return;
  }
#ifdef __SSE2__
  static_assert(sizeof(Rotation) * RotationBatch::size % 64 == 0, "a batch of rotations is whole cache lines");
  const double* from = fitted[0].c;
  double* to = out[0].c;
  for (std::size_t k = 0; k < sizeof(Rotation) * RotationBatch::size / sizeof(double); k += 2)
    _mm_stream_pd(to + k, _mm_load_pd(from + k));
#else
  std::copy_n(fitted, count, out);
#endif
}

void stream_fence() {
#ifdef __SSE2__
  _mm_sfence();
#endif
}

std::vector<float> identity_quaternions(std::size_t batches) {
  std::vector<float> q(batches * 4 * RotationBatch::size, 0.0f);
  for (std::size_t b = 0; b < batches; ++b)
    std::fill_n(q.begin() + static_cast<std::ptrdiff_t>(b * 4 * RotationBatch::size), RotationBatch::size, 1.0f);
  return q;
}

}  // namespace arap
