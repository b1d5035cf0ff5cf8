#include "cells.h"

#include <algorithm>

namespace arap {

using Eigen::Vector3d;

Cells::Cells(Energy energy, const Mesh& rest, const CornerWeights& c) {
  const int n = rest.vertex_count(), nf = rest.triangle_count();
  const bool spokes = energy == Energy::spokes;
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
  self_v_.assign(static_cast<std::size_t>(n), Vector3d::Zero());
  covariance_.reserve(static_cast<std::size_t>(nf) * 3);
  rhs_.reserve(static_cast<std::size_t>(nf) * 3);
  std::vector<Neighbour> ring;
  for (int i = 0; i < n; ++i) {
    ring.clear();
    auto at = [&](int m) -> Neighbour& {
      for (Neighbour& nb : ring)
        if (nb.m == m) return nb;
      ring.push_back({m, 0.0, Vector3d::Zero(), Vector3d::Zero()});
      return ring.back();
    };
    Vector3d& self = self_v_[static_cast<std::size_t>(i)];
    for (int q = tri_start[static_cast<std::size_t>(i)]; q < tri_start[static_cast<std::size_t>(i) + 1]; ++q) {
      const int f = tris[static_cast<std::size_t>(q)];
      const int t[3] = {rest.triangles(f, 0), rest.triangles(f, 1), rest.triangles(f, 2)};
      for (int k = 0; k < 3; ++k) {
        // Edge k is opposite corner k, from b = corner k+2 to a = corner k+1, with weight w.
        const int a = t[(k + 1) % 3], b = t[(k + 2) % 3];
        const double w = c(f, k);
        const Vector3d e = p(a) - p(b);
        const bool spoke = a == i || b == i;
        if (spoke) {
          const int m = a == i ? b : a;
          const Vector3d out = a == i ? e : Vector3d(-e);  // p_i - p_m
          at(m).w += w;
          rest_sq_ += 0.5 * cells_per_term * w * e.squaredNorm();  // each end adds half of the edge's terms
          if (spokes) {
            // Cell i holds w (p_i - p_m)(p'_i - p'_m)^T = -w out (p'_m - p'_i)^T; the right-hand side
            // 1/2 w (R_i + R_m) out.
            at(m).u -= w * out;
            at(m).v += 0.5 * w * out;
            self += 0.5 * w * out;
          }
        }
        if (!spokes) {
          // Cell i owns the term w e (p'_a - p'_b)^T = w e ((p'_a - p'_i) - (p'_b - p'_i))^T.
          if (a != i) at(a).u += w * e;
          if (b != i) at(b).u -= w * e;
          // Right-hand side: vertex i at an end of edge k gets 1/3 w (R_0 + R_1 + R_2) (p_i - p_other).
          if (spoke) {
            const Vector3d g = (w / 3.0) * (a == i ? e : Vector3d(-e));
            for (int r : t) {
              if (r == i) self += g;
              else at(r).v += g;
            }
          }
        }
      }
    }
    std::sort(ring.begin(), ring.end(), [](const Neighbour& x, const Neighbour& y) { return x.m < y.m; });
    for (const Neighbour& nb : ring) {
      covariance_.push_back({nb.m, nb.w, nb.u});
      rhs_.push_back({nb.v, nb.m});
    }
    start_[static_cast<std::size_t>(i) + 1] = static_cast<int>(covariance_.size());
  }
}

}  // namespace arap
