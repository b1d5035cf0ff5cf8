#pragma once
// An independent ARAP reference: its own weights, an explicit list of energy terms, Eigen's JacobiSVD for
// the rotations, and the constrained system solved densely (small meshes) or by Eigen's SimplicialLDLT
// (larger ones). Slow and plain on purpose; the solver's iterates must match it.
#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <map>
#include <vector>

#include "arap/mesh.h"
#include "arap/solver.h"

namespace arap::test {

struct DenseArap {
  struct Term {
    int cell, j, k;
    double c;
  };
  const Mesh& rest;
  std::vector<Term> terms;
  std::vector<int> constrained;  // per vertex: 0 free, 1 constrained
  std::vector<Eigen::Matrix3d> rotations;

  DenseArap(const Mesh& m, Energy energy, Weights weights = Weights::cotangent) : rest(m) {
    for (int f = 0; f < m.triangle_count(); ++f)
      for (int corner = 0; corner < 3; ++corner) {
        const int a = m.triangles(f, corner), j = m.triangles(f, (corner + 1) % 3), k = m.triangles(f, (corner + 2) % 3);
        const Eigen::Vector3d u = m.positions.row(j) - m.positions.row(a), v = m.positions.row(k) - m.positions.row(a);
        double c = 0.5 * u.dot(v) / u.cross(v).norm();  // half the cotangent of the angle opposite jk
        if (weights == Weights::cotangent_clamped) c = std::max(c, 0.0);
        if (weights == Weights::uniform) c = 0.5;
        if (energy == Energy::spokes) {
          terms.push_back({j, j, k, c});
          terms.push_back({k, j, k, c});
        } else {
          for (int r : {a, j, k}) terms.push_back({r, j, k, c});
        }
      }
    rotations.assign(static_cast<std::size_t>(m.vertex_count()), Eigen::Matrix3d::Identity());
  }

  Eigen::Vector3d edge(const Positions& p, int j, int k) const { return (p.row(j) - p.row(k)).transpose(); }

  void fit_rotations(const Positions& deformed) {
    std::vector<Eigen::Matrix3d> s(rotations.size(), Eigen::Matrix3d::Zero());
    for (const Term& t : terms)
      s[static_cast<std::size_t>(t.cell)] += t.c * edge(rest.positions, t.j, t.k) * edge(deformed, t.j, t.k).transpose();
    for (std::size_t i = 0; i < s.size(); ++i) {
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(s[i], Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d u = svd.matrixU();
      if ((svd.matrixV() * u.transpose()).determinant() < 0) u.col(2) *= -1;
      rotations[i] = svd.matrixV() * u.transpose();
    }
  }

  double energy(const Positions& deformed) const {
    double e = 0;
    for (const Term& t : terms)
      e +=
          t.c *
          (edge(deformed, t.j, t.k) - rotations[static_cast<std::size_t>(t.cell)] * edge(rest.positions, t.j, t.k)).squaredNorm();
    return e;
  }

  // The global step: minimise E over the free vertices for the current rotations (dense normal equations).
  Positions global_step(const Positions& deformed) const {
    const int n = rest.vertex_count();
    Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, n);
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 3);
    for (const Term& t : terms) {
      l(t.j, t.j) += t.c, l(t.k, t.k) += t.c, l(t.j, t.k) -= t.c, l(t.k, t.j) -= t.c;
      const Eigen::Vector3d g = t.c * rotations[static_cast<std::size_t>(t.cell)] * edge(rest.positions, t.j, t.k);
      b.row(t.j) += g.transpose();
      b.row(t.k) -= g.transpose();
    }
    std::vector<int> free;
    for (int v = 0; v < n; ++v)
      if (!constrained[static_cast<std::size_t>(v)]) free.push_back(v);
    const int nf = static_cast<int>(free.size());
    Eigen::MatrixXd lff(nf, nf), rhs(nf, 3);
    for (int a = 0; a < nf; ++a) {
      rhs.row(a) = b.row(free[static_cast<std::size_t>(a)]);
      for (int v = 0; v < n; ++v)
        if (constrained[static_cast<std::size_t>(v)]) rhs.row(a) -= l(free[static_cast<std::size_t>(a)], v) * deformed.row(v);
      for (int c = 0; c < nf; ++c) lff(a, c) = l(free[static_cast<std::size_t>(a)], free[static_cast<std::size_t>(c)]);
    }
    const Eigen::MatrixXd x = lff.ldlt().solve(rhs);
    Positions out = deformed;
    for (int a = 0; a < nf; ++a) out.row(free[static_cast<std::size_t>(a)]) = x.row(a);
    return out;
  }

  // The same global step assembled sparse and solved by Eigen's SimplicialLDLT, for meshes too large for
  // the dense one; the factor is kept while the constrained set stays the same.
  Positions sparse_global_step(const Positions& deformed) {
    const int n = rest.vertex_count();
    if (index.empty()) {
      index.assign(static_cast<std::size_t>(n), -1);
      int nf = 0;
      for (int v = 0; v < n; ++v)
        if (!constrained[static_cast<std::size_t>(v)]) index[static_cast<std::size_t>(v)] = nf++;
      std::vector<Eigen::Triplet<double>> entries;
      for (const Term& t : terms) {
        const int a = index[static_cast<std::size_t>(t.j)], b = index[static_cast<std::size_t>(t.k)];
        if (a >= 0) entries.emplace_back(a, a, t.c);
        if (b >= 0) entries.emplace_back(b, b, t.c);
        if (a >= 0 && b >= 0) entries.emplace_back(a, b, -t.c), entries.emplace_back(b, a, -t.c);
      }
      Eigen::SparseMatrix<double> l(nf, nf);
      l.setFromTriplets(entries.begin(), entries.end());
      ldlt.compute(l);
    }
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(ldlt.rows(), 3);
    for (const Term& t : terms) {
      const Eigen::RowVector3d g =
          (t.c * rotations[static_cast<std::size_t>(t.cell)] * edge(rest.positions, t.j, t.k)).transpose();
      const int a = index[static_cast<std::size_t>(t.j)], b = index[static_cast<std::size_t>(t.k)];
      // Free rows get the rotated edge; a constrained neighbour's coupling moves to the right-hand side.
      if (a >= 0) rhs.row(a) += g + (b < 0 ? Eigen::RowVector3d(t.c * deformed.row(t.k)) : Eigen::RowVector3d::Zero());
      if (b >= 0) rhs.row(b) += -g + (a < 0 ? Eigen::RowVector3d(t.c * deformed.row(t.j)) : Eigen::RowVector3d::Zero());
    }
    const Eigen::MatrixXd x = ldlt.solve(rhs);
    Positions out = deformed;
    for (int v = 0; v < n; ++v)
      if (index[static_cast<std::size_t>(v)] >= 0) out.row(v) = x.row(index[static_cast<std::size_t>(v)]);
    return out;
  }
  std::vector<int> index;  // per vertex: its row among the free vertices, or -1
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
};

// Smooth rotations (Levi & Gotsman) written out plainly: the spokes terms plus alpha A sum over the
// edges ij (each once) of w_ij |R_i - R_j|^2, with w_ij the sum of the terms' weights on the edge and A
// the rest area.
struct DenseSmooth {
  DenseArap spokes;
  std::map<std::pair<int, int>, double> edge_weight;  // (i, j), i < j
  double bend = 0;

  DenseSmooth(const Mesh& m, double alpha, Weights weights = Weights::cotangent) : spokes(m, Energy::spokes, weights) {
    for (const auto& t : spokes.terms)
      if (t.cell == t.j) edge_weight[{std::min(t.j, t.k), std::max(t.j, t.k)}] += t.c;  // each term twice: count one
    double area = 0;
    for (int f = 0; f < m.triangle_count(); ++f) {
      const Eigen::Vector3d a = m.positions.row(m.triangles(f, 0)), b = m.positions.row(m.triangles(f, 1)),
                            c = m.positions.row(m.triangles(f, 2));
      area += 0.5 * (b - a).cross(c - a).norm();
    }
    bend = alpha * area;
  }

  double energy(const Positions& deformed, const std::vector<Eigen::Matrix3d>& r) {
    spokes.rotations = r;
    double e = spokes.energy(deformed);
    for (const auto& [ij, w] : edge_weight) e += bend * w * (r[static_cast<std::size_t>(ij.first)] - r[static_cast<std::size_t>(ij.second)]).squaredNorm();
    return e;
  }

  // The rotation of cell i that minimises the energy with every other rotation held: the SVD fit of
  // S_i + bend sum_j w_ij R_j^T.
  Eigen::Matrix3d best_rotation(int i, const Positions& deformed, const std::vector<Eigen::Matrix3d>& r) const {
    Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
    for (const auto& t : spokes.terms)
      if (t.cell == i) s += t.c * spokes.edge(spokes.rest.positions, t.j, t.k) * spokes.edge(deformed, t.j, t.k).transpose();
    for (const auto& [ij, w] : edge_weight) {
      if (ij.first == i) s += bend * w * r[static_cast<std::size_t>(ij.second)].transpose();
      if (ij.second == i) s += bend * w * r[static_cast<std::size_t>(ij.first)].transpose();
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(s, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    if ((svd.matrixV() * u.transpose()).determinant() < 0) u.col(2) *= -1;
    return svd.matrixV() * u.transpose();
  }
};

}  // namespace arap::test
