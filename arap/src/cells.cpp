#include "cells.h"

#include <algorithm>

namespace arap {

using Eigen::Vector3d;

Cells::Cells(Energy energy, const Mesh& rest, const CornerWeights& c) {
  const int n = rest.vertex_count(), nf = rest.triangle_count();
  const bool spokes = energy == Energy::spokes;
  spokes_ = spokes;
  const double cells_per_term = spokes ? 2.0 : 3.0;
  half_k_ = cells_per_term / 2.0;
  // The triangles around each vertex.
  std::vector<int> tri_start(static_cast<std::size_t>(n) + 1, 0), tris(static_cast<std::size_t>(nf) * 3);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++tri_start[static_cast<std::size_t>(rest.triangles(f, k)) + 1];
  for (int v = 0; v < n; ++v) tri_start[static_cast<std::size_t>(v) + 1] += tri_start[static_cast<std::size_t>(v)];
  std::vector<int> fill(tri_start.begin(), tri_start.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) tris[static_cast<std::size_t>(fill[static_cast<std::size_t>(rest.triangles(f, k))]++)] = f;

  auto p = [&](int v) -> Vector3d { return rest.positions.row(v).transpose(); };
  start_.assign(static_cast<std::size_t>(n) + 1, 0);
  neighbour_.reserve(static_cast<std::size_t>(nf) * 3);
  if (spokes) {
    weight_.reserve(static_cast<std::size_t>(nf) * 3);
    rest_.resize(static_cast<std::size_t>(n));
    for (int v = 0; v < n; ++v)
      rest_[static_cast<std::size_t>(v)] = Vec4{rest.positions(v, 0), rest.positions(v, 1), rest.positions(v, 2), 0.0};
  } else {
    self_v_.assign(static_cast<std::size_t>(n), {});
    covariance_.reserve(static_cast<std::size_t>(nf) * 3);
    rhs_.reserve(static_cast<std::size_t>(nf) * 3);
  }
  std::vector<Neighbour> ring;
  // Each vertex's place in the current ring, or -1: a search of the ring instead made a vertex of valence k
  // cost k^2 (a cone's apex of 40,000 triangles: 0.8 s).
  std::vector<int> place(static_cast<std::size_t>(n), -1);
  for (int i = 0; i < n; ++i) {
    Vector3d self = Vector3d::Zero();
    for (const Neighbour& nb : ring) place[static_cast<std::size_t>(nb.m)] = -1;
    ring.clear();
    auto slot = [&](int m) {  // m's place in the ring, added if new; -1 for i itself
      if (m == i) return -1;
      int& at = place[static_cast<std::size_t>(m)];
      if (at < 0) {
        at = static_cast<int>(ring.size());
        ring.push_back({m, 0.0, Vector3d::Zero(), Vector3d::Zero()});
      }
      return at;
    };
    for (int q = tri_start[static_cast<std::size_t>(i)]; q < tri_start[static_cast<std::size_t>(i) + 1]; ++q) {
      const int f = tris[static_cast<std::size_t>(q)];
      const int t[3] = {rest.triangles(f, 0), rest.triangles(f, 1), rest.triangles(f, 2)};
      const int at[3] = {slot(t[0]), slot(t[1]), slot(t[2])};
      for (int k = 0; k < 3; ++k) {
        // Edge k is opposite corner k, from b = corner k+2 to a = corner k+1, with weight w.
        const int ka = (k + 1) % 3, kb = (k + 2) % 3, a = t[ka], b = t[kb];
        const double w = c(f, k);
        const Vector3d e = p(a) - p(b);
        const bool spoke = a == i || b == i;
        if (spoke) {
          if (a != b) ring[static_cast<std::size_t>(a == i ? at[kb] : at[ka])].w += w;
          rest_sq_ += 0.5 * cells_per_term * w * e.squaredNorm();  // each end adds half of the edge's terms
        }
        if (!spokes) {
          // Cell i owns the term w e (p'_a - p'_b)^T = w e ((p'_a - p'_i) - (p'_b - p'_i))^T.
          if (a != i) ring[static_cast<std::size_t>(at[ka])].u += w * e;
          if (b != i) ring[static_cast<std::size_t>(at[kb])].u -= w * e;
          // Right-hand side: vertex i at an end of edge k gets 1/3 w (R_0 + R_1 + R_2) (p_i - p_other).
          if (spoke) {
            const Vector3d g = (w / 3.0) * (a == i ? e : Vector3d(-e));
            for (int r = 0; r < 3; ++r) {
              if (at[r] < 0) self += g;
              else ring[static_cast<std::size_t>(at[r])].v += g;
            }
          }
        }
      }
    }
    std::sort(ring.begin(), ring.end(), [](const Neighbour& x, const Neighbour& y) { return x.m < y.m; });
    for (const Neighbour& nb : ring) {
      neighbour_.push_back(nb.m);
      weight_.push_back(nb.w);
      if (spokes) continue;
      covariance_.push_back(Vec4{nb.u.x(), nb.u.y(), nb.u.z(), nb.w});
      rhs_.push_back({nb.v.x(), nb.v.y(), nb.v.z()});
    }
    if (!spokes) self_v_[static_cast<std::size_t>(i)] = {self.x(), self.y(), self.z()};
    start_[static_cast<std::size_t>(i) + 1] = static_cast<int>(neighbour_.size());
  }
}

namespace {

// Lane `lane` of the batch's covariance from its three rows.
ARAP_INLINE void store_covariance(RotationBatch& batch, int lane, Vec4 s0, Vec4 s1, Vec4 s2) {
  batch.s[0][lane] = s0[0], batch.s[1][lane] = s0[1], batch.s[2][lane] = s0[2];
  batch.s[3][lane] = s1[0], batch.s[4][lane] = s1[1], batch.s[5][lane] = s1[2];
  batch.s[6][lane] = s2[0], batch.s[7][lane] = s2[1], batch.s[8][lane] = s2[2];
}

// S_i = sum u (p_m - p_i)^T row by row: row r is sum u_r d, with the fourth lane of (u, w) weighing |d|^2.
ARAP_SIMD_CLONES void gather_covariances(int first, int count, const int* start, const int* neighbour, const Vec4* terms,
                                         const Vec4* p, double half_k, RotationBatch& batch, double* deformed_sq) {
  for (int lane = 0; lane < count; ++lane) {
    const int i = first + lane;
    const Vec4 pi = p[i];
    Vec4 s0 = {}, s1 = {}, s2 = {}, sq = {};
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const Vec4 d = p[neighbour[q]] - pi;
      const Vec4 t = terms[q];
      s0 += t[0] * d;
      s1 += t[1] * d;
      s2 += t[2] * d;
      sq += t[3] * (d * d);
    }
    store_covariance(batch, lane, s0, s1, s2);
    deformed_sq[lane] = half_k * sum3(sq);
  }
}

// Spokes: u_im = w_im e_im with the rest edge e_im = p_m - p_i, so row r of S_i is sum e_r (w d).
ARAP_SIMD_CLONES void gather_spoke_covariances(int first, int count, const int* start, const int* neighbour, const double* weight,
                                               const Vec4* rest, const Vec4* p, RotationBatch& batch, double* deformed_sq) {
  for (int lane = 0; lane < count; ++lane) {
    const int i = first + lane;
    const Vec4 pi = p[i], ri = rest[i];
    Vec4 s0 = {}, s1 = {}, s2 = {}, sq = {};
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const int m = neighbour[q];
      const Vec4 d = p[m] - pi;
      const Vec4 e = rest[m] - ri;
      const Vec4 a = weight[q] * d;
      s0 += e[0] * a;
      s1 += e[1] * a;
      s2 += e[2] * a;
      sq += a * d;
    }
    store_covariance(batch, lane, s0, s1, s2);
    deformed_sq[lane] = sum3(sq);
  }
}

// Spokes: b_i = sum 1/2 w_im (R_i + R_m)(p_i - p_m) = -1/2 (R_i g + sum R_m (w e)), g = sum w e, with the
// rest edges e = p_m - p_i. With `gradient`, L-BFGS's gradient over 2 kappa instead: sum_m w_im (p_i - p_m)
// over every neighbour, less b_i without the held neighbours' coupling (which the first sum holds: L_w over
// the free block times p' is it less that coupling). The same gather, so one body for both.
template <bool gradient>
ARAP_INLINE void spoke_rows(const int* rows, std::size_t count, const int* start, const int* neighbour, const double* weight,
                            const Vec4* rest, const Rotation* r, const int* coupling_start, const Coupling* coupling,
                            const Vec4* p, Vec4* out) {
  for (std::size_t k = 0; k < count; ++k) {
    const int i = rows[k];
    const Vec4 ri = rest[i], pi = p[i];
    // One accumulator per column of R, so that consecutive multiply-adds do not wait on each other.
    Vec4 a0 = {}, a1 = {}, a2 = {}, g = {}, c = {}, l = {};
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const int m = neighbour[q];
      const Vec4 we = weight[q] * (rest[m] - ri);
      const Rotation& rm = r[m];
      if constexpr (gradient) l += weight[q] * (pi - p[m]);
      g += we;
      a0 += rm.column(0) * we[0];
      a1 += rm.column(1) * we[1];
      a2 += rm.column(2) * we[2];
    }
    a0 += r[i].column(0) * g[0];
    a1 += r[i].column(1) * g[1];
    a2 += r[i].column(2) * g[2];
    Vec4 b;
    if constexpr (gradient) {
      b = l + 0.5 * (a0 + a1 + a2);
    } else {
      for (int q = coupling_start[k]; q < coupling_start[k + 1]; ++q) c += coupling[q].w * p[coupling[q].vertex];
      b = c - 0.5 * (a0 + a1 + a2);
    }
    b[3] = 0.0;  // the rotations' loads carried other values there
    out[i] = b;
  }
}

ARAP_SIMD_CLONES void gather_spoke_rhs(const int* rows, std::size_t count, const int* start, const int* neighbour,
                                       const double* weight, const Vec4* rest, const Rotation* r, const int* coupling_start,
                                       const Coupling* coupling, const Vec4* p, Vec4* out) {
  spoke_rows<false>(rows, count, start, neighbour, weight, rest, r, coupling_start, coupling, p, out);
}

ARAP_SIMD_CLONES void gather_spoke_gradient(const int* rows, std::size_t count, const int* start, const int* neighbour,
                                            const double* weight, const Vec4* rest, const Rotation* r, const Vec4* p, Vec4* out) {
  spoke_rows<true>(rows, count, start, neighbour, weight, rest, r, nullptr, nullptr, p, out);
}

// Spokes and rims, b_i or (with `gradient`) the gradient as above, which streams w_im from its own array.
template <bool gradient>
ARAP_INLINE void rows_of_b(const int* rows, std::size_t count, const int* start, const int* neighbour, const double* weight,
                           const Vec3* terms, const Vec3* self, const Rotation* r, const int* coupling_start,
                           const Coupling* coupling, const Vec4* p, Vec4* out) {
  for (std::size_t k = 0; k < count; ++k) {
    const int i = rows[k];
    const Vec4 pi = p[i];
    // One accumulator per column of R, so that consecutive multiply-adds do not wait on each other.
    Vec4 a0 = r[i].column(0) * self[i].x, a1 = r[i].column(1) * self[i].y, a2 = r[i].column(2) * self[i].z, l = {};
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const int m = neighbour[q];
      const Rotation& rm = r[m];
      if constexpr (gradient) l += weight[q] * (pi - p[m]);
      a0 += rm.column(0) * terms[q].x;
      a1 += rm.column(1) * terms[q].y;
      a2 += rm.column(2) * terms[q].z;
    }
    if constexpr (!gradient)
      for (int q = coupling_start[k]; q < coupling_start[k + 1]; ++q) a0 += coupling[q].w * p[coupling[q].vertex];
    Vec4 b = a0 + a1 + a2;
    if constexpr (gradient) b = l - b;
    b[3] = 0.0;  // the rotations' loads carried other values there
    out[i] = b;
  }
}

ARAP_SIMD_CLONES void gather_gradient(const int* rows, std::size_t count, const int* start, const int* neighbour,
                                      const double* weight, const Vec3* terms, const Vec3* self, const Rotation* r,
                                      const Vec4* p, Vec4* out) {
  rows_of_b<true>(rows, count, start, neighbour, weight, terms, self, r, nullptr, nullptr, p, out);
}

ARAP_SIMD_CLONES void gather_rhs(const int* rows, std::size_t count, const int* start, const int* neighbour, const Vec3* terms,
                                 const Vec3* self, const Rotation* r, const int* coupling_start, const Coupling* coupling,
                                 const Vec4* p, Vec4* out) {
  rows_of_b<false>(rows, count, start, neighbour, nullptr, terms, self, r, coupling_start, coupling, p, out);
}

// Newton: out_i = sum_q w_q (v_i - v_m) - scale (sum_q N_m u_mi - N_i sum_q u_im).
ARAP_SIMD_CLONES void gather_hessian_rows(const int* rows, std::size_t count, const int* start, const int* neighbour,
                                          const double* weight, const Vec3* reverse_u, const Vec3* own_u, const Rotation* n,
                                          const Vec4* v, double scale, Vec4* out) {
  for (std::size_t k = 0; k < count; ++k) {
    const int i = rows[k];
    const Vec4 vi = v[i];
    Vec4 lv = {}, a0 = {}, a1 = {}, a2 = {};
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const int m = neighbour[q];
      lv += weight[q] * (vi - v[m]);
      const Rotation& nm = n[m];
      a0 += nm.column(0) * reverse_u[q].x;
      a1 += nm.column(1) * reverse_u[q].y;
      a2 += nm.column(2) * reverse_u[q].z;
    }
    a0 -= n[i].column(0) * own_u[i].x;
    a1 -= n[i].column(1) * own_u[i].y;
    a2 -= n[i].column(2) * own_u[i].z;
    Vec4 o = lv - scale * (a0 + a1 + a2);
    o[3] = 0.0;
    out[i] = o;
  }
}

// out_i = sum_q w_q (v_i - v_m): L_w v over the rows.
ARAP_SIMD_CLONES void gather_laplacian_rows(const int* rows, std::size_t count, const int* start, const int* neighbour,
                                            const double* weight, const Vec4* v, Vec4* out) {
  for (std::size_t k = 0; k < count; ++k) {
    const int i = rows[k];
    const Vec4 vi = v[i];
    Vec4 lv = {};
    for (int q = start[i]; q < start[i + 1]; ++q) lv += weight[q] * (vi - v[neighbour[q]]);
    lv[3] = 0.0;
    out[i] = lv;
  }
}

}  // namespace

// u_im of entry q (cell i): spokes w_im (p_m - p_i), spokes and rims the stored vector.
Vec4 Cells::term(int i, int q) const {
  const auto k = static_cast<std::size_t>(q);
  Vec4 u = spokes_ ? weight_[k] * (rest_[static_cast<std::size_t>(neighbour_[k])] - rest_[static_cast<std::size_t>(i)])
                   : covariance_[k];
  u[3] = 0.0;
  return u;
}

void Cells::prepare_hessian() {
  if (!reverse_u_.empty() || neighbour_.empty()) return;
  const std::size_t n = start_.size() - 1, entries = neighbour_.size();
  reverse_u_.resize(entries);
  own_u_.assign(n, Vec3{0, 0, 0});
  for (std::size_t i = 0; i < n; ++i)
    for (int q = start_[i]; q < start_[i + 1]; ++q) {
      const auto k = static_cast<std::size_t>(q);
      const auto m = static_cast<std::size_t>(neighbour_[k]);
      const Vec4 u = term(static_cast<int>(i), q);
      own_u_[i].x += u[0], own_u_[i].y += u[1], own_u_[i].z += u[2];
      // The rings are symmetric (the vertices of the triangles around a vertex) and sorted.
      const auto first = neighbour_.begin() + start_[m], last = neighbour_.begin() + start_[m + 1];
      const int back = static_cast<int>(std::lower_bound(first, last, static_cast<int>(i)) - neighbour_.begin());
      const Vec4 r = term(static_cast<int>(m), back);
      reverse_u_[k] = {r[0], r[1], r[2]};
    }
}

void Cells::hessian_rows(const int* rows, std::size_t count, const Vec4* v, const Rotation* n, double scale, Vec4* out) const {
  gather_hessian_rows(rows, count, start_.data(), neighbour_.data(), weight_.data(), reverse_u_.data(), own_u_.data(), n, v,
                      scale, out);
}

void Cells::laplacian_rows(const int* rows, std::size_t count, const Vec4* v, Vec4* out) const {
  gather_laplacian_rows(rows, count, start_.data(), neighbour_.data(), weight_.data(), v, out);
}

void Cells::covariances(int first, int count, const Vec4* p, RotationBatch& batch, double* deformed_sq) const {
  if (spokes_)
    return gather_spoke_covariances(first, count, start_.data(), neighbour_.data(), weight_.data(), rest_.data(), p, batch,
                                    deformed_sq);
  gather_covariances(first, count, start_.data(), neighbour_.data(), covariance_.data(), p, half_k_, batch, deformed_sq);
}

void Cells::right_hand_sides(const int* rows, std::size_t count, const Rotation* r, const int* coupling_start,
                             const Coupling* coupling, const Vec4* p, Vec4* out) const {
  if (spokes_)
    return gather_spoke_rhs(rows, count, start_.data(), neighbour_.data(), weight_.data(), rest_.data(), r, coupling_start,
                            coupling, p, out);
  gather_rhs(rows, count, start_.data(), neighbour_.data(), rhs_.data(), self_v_.data(), r, coupling_start, coupling, p, out);
}

void Cells::gradient_rows(const int* rows, std::size_t count, const Rotation* r, const Vec4* p, Vec4* out) const {
  if (spokes_) return gather_spoke_gradient(rows, count, start_.data(), neighbour_.data(), weight_.data(), rest_.data(), r, p, out);
  gather_gradient(rows, count, start_.data(), neighbour_.data(), weight_.data(), rhs_.data(), self_v_.data(), r, p, out);
}

}  // namespace arap
