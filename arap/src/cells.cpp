#include "cells.h"

namespace arap {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Per-vertex lists in compressed rows: items of vertex v are [start[v], start[v+1]).
template <class Item>
struct Rows {
  std::vector<int> start;
  std::vector<Item> items;
};

// Spokes: a vertex's terms are its half-edges, gathered per vertex so that the loops run in parallel
// without write conflicts.
class Spokes final : public Cells {
 public:
  Spokes(const Mesh& rest, const CornerWeights& c) {
    const int n = rest.vertex_count();
    // Undirected edge weights w_ij = sum of the half-cotangents of the triangles on ij.
    std::vector<std::vector<std::pair<int, double>>> adj(static_cast<std::size_t>(n));
    for (int f = 0; f < rest.triangle_count(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int i = rest.triangles(f, (k + 1) % 3), j = rest.triangles(f, (k + 2) % 3);
        adj[static_cast<std::size_t>(i)].push_back({j, c(f, k)});
        adj[static_cast<std::size_t>(j)].push_back({i, c(f, k)});
      }
    rows_.start.assign(static_cast<std::size_t>(n) + 1, 0);
    sum_h_.resize(n, 3);
    sum_h_.setZero();
    for (int i = 0; i < n; ++i) {
      auto& a = adj[static_cast<std::size_t>(i)];
      std::sort(a.begin(), a.end(), [](auto& x, auto& y) { return x.first < y.first; });
      for (std::size_t q = 0; q < a.size();) {  // merge the two triangles of an edge
        std::size_t r = q;
        double w = 0.0;
        while (r < a.size() && a[r].first == a[q].first) w += a[r++].second;
        const int j = a[q].first;
        const Vector3d e = rest.positions.row(i) - rest.positions.row(j);
        HalfEdge h{j, w, w * e};
        rows_.items.push_back(h);
        sum_h_.row(i) += h.h.transpose();
        rest_sq_ += w * e.squaredNorm();
        q = r;
      }
      rows_.start[static_cast<std::size_t>(i) + 1] = static_cast<int>(rows_.items.size());
    }
  }

  void covariances(const Positions& p, Matrix3dList& s, Eigen::VectorXd& deformed_sq, ThreadPool& pool) override {
    pool.parallel_for(static_cast<std::size_t>(p.rows()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        const Vector3d pi = p.row(static_cast<Eigen::Index>(i));
        Matrix3d acc = Matrix3d::Zero();
        double sq = 0.0;
        for (int q = rows_.start[i]; q < rows_.start[i + 1]; ++q) {
          const HalfEdge& h = rows_.items[static_cast<std::size_t>(q)];
          const Vector3d d = pi - p.row(h.j).transpose();
          acc.noalias() += h.h * d.transpose();
          sq += h.w * d.squaredNorm();
        }
        s[i] = acc;
        deformed_sq[static_cast<Eigen::Index>(i)] = sq;
      }
    });
  }

  // b_i = 1/2 sum_j w_ij (R_i + R_j) e_ij = 1/2 (R_i sum_j h_ij + sum_j R_j h_ij).
  void rhs(const Matrix3dList& r, Positions& b, ThreadPool& pool) override {
    pool.parallel_for(static_cast<std::size_t>(b.rows()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) {
        Vector3d acc = r[i] * sum_h_.row(static_cast<Eigen::Index>(i)).transpose();
        for (int q = rows_.start[i]; q < rows_.start[i + 1]; ++q) {
          const HalfEdge& h = rows_.items[static_cast<std::size_t>(q)];
          acc.noalias() += r[static_cast<std::size_t>(h.j)] * h.h;
        }
        b.row(static_cast<Eigen::Index>(i)) = 0.5 * acc.transpose();
      }
    });
  }

 private:
  struct HalfEdge {
    int j;
    double w;
    Vector3d h;  // w_ij (p_i - p_j)
  };
  Rows<HalfEdge> rows_;
  Positions sum_h_;  // sum_j h_ij per vertex
};

// Spokes and rims: a triangle's three edges belong to the cells of its three corners, so the per-
// triangle sums are formed once (in parallel over triangles) and gathered per vertex.
class SpokesAndRims final : public Cells {
 public:
  SpokesAndRims(const Mesh& rest, const CornerWeights& c) : tris_(rest.triangles), weights_(c) {
    const int n = rest.vertex_count(), nf = rest.triangle_count();
    edges_.resize(static_cast<std::size_t>(nf));
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        // Edge k is opposite corner k and runs from corner k+2 to corner k+1.
        const Vector3d e = rest.positions.row(tris_(f, (k + 1) % 3)) - rest.positions.row(tris_(f, (k + 2) % 3));
        edges_[static_cast<std::size_t>(f)][static_cast<std::size_t>(k)] = e;
        rest_sq_ += 3.0 * c(f, k) * e.squaredNorm();
      }
    // Incidence: the (triangle, corner) pairs of each vertex.
    corners_.start.assign(static_cast<std::size_t>(n) + 1, 0);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) ++corners_.start[static_cast<std::size_t>(tris_(f, k)) + 1];
    for (int v = 0; v < n; ++v) corners_.start[static_cast<std::size_t>(v) + 1] += corners_.start[static_cast<std::size_t>(v)];
    corners_.items.resize(static_cast<std::size_t>(nf) * 3);
    std::vector<int> fill(corners_.start.begin(), corners_.start.end() - 1);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) corners_.items[static_cast<std::size_t>(fill[static_cast<std::size_t>(tris_(f, k))]++)] = 3 * f + k;
    tri_s_.resize(static_cast<std::size_t>(nf));
    tri_sq_.resize(nf);
    tri_b_.resize(static_cast<std::size_t>(nf));
  }

  void covariances(const Positions& p, Matrix3dList& s, Eigen::VectorXd& deformed_sq, ThreadPool& pool) override {
    pool.parallel_for(static_cast<std::size_t>(tris_.rows()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t f = begin; f < end; ++f) {
        const auto t = static_cast<Eigen::Index>(f);
        Matrix3d acc = Matrix3d::Zero();
        double sq = 0.0;
        for (int k = 0; k < 3; ++k) {
          const Vector3d d = p.row(tris_(t, (k + 1) % 3)) - p.row(tris_(t, (k + 2) % 3));
          const double w = weights_(t, k);
          acc.noalias() += (w * edges_[f][static_cast<std::size_t>(k)]) * d.transpose();
          sq += w * d.squaredNorm();
        }
        tri_s_[f] = acc;
        tri_sq_[t] = sq;
      }
    });
    pool.parallel_for(static_cast<std::size_t>(p.rows()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        Matrix3d acc = Matrix3d::Zero();
        double sq = 0.0;
        for (int q = corners_.start[v]; q < corners_.start[v + 1]; ++q) {
          const int f = corners_.items[static_cast<std::size_t>(q)] / 3;
          acc += tri_s_[static_cast<std::size_t>(f)];
          sq += tri_sq_[f];
        }
        s[v] = acc;
        deformed_sq[static_cast<Eigen::Index>(v)] = sq;
      }
    });
  }

  // L_w p' = b with b_j = 1/3 sum over the triangles t at j of sum over t's edges jk of c_jk (R_a + R_b + R_c) e_jk.
  void rhs(const Matrix3dList& r, Positions& b, ThreadPool& pool) override {
    pool.parallel_for(static_cast<std::size_t>(tris_.rows()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t f = begin; f < end; ++f) {
        const auto t = static_cast<Eigen::Index>(f);
        const Matrix3d sum = r[static_cast<std::size_t>(tris_(t, 0))] + r[static_cast<std::size_t>(tris_(t, 1))] +
                             r[static_cast<std::size_t>(tris_(t, 2))];
        Vector3d g[3];
        for (int k = 0; k < 3; ++k) g[k] = (weights_(t, k) / 3.0) * (sum * edges_[f][static_cast<std::size_t>(k)]);
        // Edge k runs from corner k+2 to corner k+1: corner m is the head of edge m+2, the tail of edge m+1.
        for (int m = 0; m < 3; ++m) tri_b_[f][static_cast<std::size_t>(m)] = g[(m + 2) % 3] - g[(m + 1) % 3];
      }
    });
    pool.parallel_for(static_cast<std::size_t>(b.rows()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        Vector3d acc = Vector3d::Zero();
        for (int q = corners_.start[v]; q < corners_.start[v + 1]; ++q) {
          const int item = corners_.items[static_cast<std::size_t>(q)];
          acc += tri_b_[static_cast<std::size_t>(item / 3)][static_cast<std::size_t>(item % 3)];
        }
        b.row(static_cast<Eigen::Index>(v)) = acc.transpose();
      }
    });
  }

 private:
  Triangles tris_;
  CornerWeights weights_;
  std::vector<std::array<Vector3d, 3>> edges_;   // rest edge vectors per triangle
  Rows<int> corners_;                            // 3 * triangle + corner, per vertex
  Matrix3dList tri_s_;                           // per-triangle covariance
  Eigen::VectorXd tri_sq_;                       // per-triangle sum c |e'|^2
  std::vector<std::array<Vector3d, 3>> tri_b_;   // per-triangle right-hand-side share of each corner
};

}  // namespace

std::unique_ptr<Cells> Cells::make(Energy energy, const Mesh& rest, const CornerWeights& weights) {
  if (energy == Energy::spokes) return std::make_unique<Spokes>(rest, weights);
  return std::make_unique<SpokesAndRims>(rest, weights);
}

}  // namespace arap
