#pragma once
// The local step's rotation fits, many cells at a time. The scalar fit (arap/rotation.h) takes 1.3
// Newton steps on average and mispredicts the branch that decides how many; here the cells of a batch
// take their steps together, in structure-of-arrays lanes that the compiler turns into SIMD (AVX2 or
// AVX-512 where the CPU has them, chosen at run time): one step for all from the warm start, and while
// some lane still moves, another for those lanes, up to the scalar fit's eight. A lane is accepted once
// a step below 1e-6 rad passed the positive-definiteness test (Newton is quadratic, so the error left is
// of order 1e-12, the scalar fit's own acceptance). Lanes that are not accepted (outside the region
// where Newton's M is positive definite, a zero or non-finite covariance) are marked for the scalar fit.
#include <cstddef>
#include <vector>

#include "simd.h"

namespace arap {

struct RotationBatch {
  static constexpr int size = 64;
  // In: the covariances S (row-major: s[3 * row + col]), the last rotations q and the ones before, p, as
  // quaternions (w, x, y, z).
  alignas(64) double s[9][size];
  alignas(64) double q[4][size];
  alignas(64) double p[4][size];
  // Out: the fitted rotation (row-major), its quaternion in q, the warm start in p, tr(R S), and whether
  // the lane was accepted.
  alignas(64) double r[9][size];
  alignas(64) double trace[size];
  alignas(64) double accepted[size];  // 1 or 0
};

// Fits lanes [0, count) of the batch, each from the warm start w (p* w): the last rotation w advanced
// by the last change from the one before, p (rotations drift smoothly over the iterations).
void fit_rotations(RotationBatch& batch, int count);

// Quaternions stored the way batches read them: per batch, `size` w's, then as many x's, y's and z's
// (single precision). A batch's last rotations and the ones before into q and p, all lanes.
void load_quaternions(const float* last, const float* before, RotationBatch& batch);
// Lanes [0, count) of a fitted batch: its quaternions over `quaternions`, its rotations to r[0 .. count-1]
// and tr(R S) to traces. Lanes the batch did not accept are written too (the caller refits them).
void store_rotations(const RotationBatch& batch, int count, float* quaternions, Rotation* r, double* traces);
// Newton's Hessian product, lanes [0, count) of a batch holding the covariances dS of a direction:
// N = R [T a]x with a = vee(R^T dS^T - dS R), from each cell's rotation r[lane] and curvature T
// (t + 9 lane, column-major).
void rotation_responses(const RotationBatch& batch, int count, const Rotation* r, const double* t, Rotation* n);
// Copies a batch's rotations out past the caches when it is whole (the local step writes 72 bytes per
// cell that the right-hand side reads only after all of them, so reading the lines in before writing
// them is wasted traffic): `out` must start on a cache line. A thread calls stream_fence before others
// read what it streamed.
void stream_rotations(const Rotation* fitted, int count, Rotation* out);
void stream_fence();
// The identity for `batches` batches of cells.
std::vector<float> identity_quaternions(std::size_t batches);

}  // namespace arap
