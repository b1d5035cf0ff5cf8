// The two-level map's coarse space (coarse.h) against independent references: it reproduces affine maps
// exactly (its weights are a partition of unity), its L_w part is the dense Galerkin product P^T L_w P with
// the dense reference's Laplacian, and with the rest curvatures the whole A_c is the energy's second
// difference along coarse directions (dense reference energy, SVD rotations).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "arap/mesh_io.h"
#include "cells.h"
#include "coarse.h"
#include "dense_arap.h"
#include "test_support.h"

namespace arap {
namespace {

struct Space {
  Mesh mesh;
  CornerWeights weights;
  Cells cells;
  CoarseSpace coarse;
  std::vector<char> held;
  Space(Mesh m, int nodes)
      : mesh(std::move(m)),
        weights(corner_weights(mesh, Weights::cotangent)),
        cells(Energy::spokes_and_rims, mesh, weights),
        coarse(mesh, cells, nodes, 3),
        held(static_cast<std::size_t>(mesh.vertex_count()), 0) {
    for (int v = 0; v < mesh.vertex_count(); v += 7) held[static_cast<std::size_t>(v)] = 1;
    coarse.set_free(held, cells);
  }
  // P densely: column j is the prolongation of unit vector j (3 rows per vertex).
  Eigen::MatrixXd dense_p() const {
    const int n = mesh.vertex_count(), cols = 12 * coarse.nodes();
    Eigen::MatrixXd p(3 * n, cols);
    for (int j = 0; j < cols; ++j) {
      Vec4Array z(static_cast<std::size_t>(n), Vec4{});
      coarse.prolong_add(Eigen::VectorXd::Unit(cols, j), z.data());
      for (int v = 0; v < n; ++v)
        for (int c = 0; c < 3; ++c) p(3 * v + c, j) = z[static_cast<std::size_t>(v)][c];
    }
    return p;
  }
  Eigen::MatrixXd coarse_matrix() const {
    return Eigen::MatrixXd(Eigen::SparseMatrix<double>(coarse.matrix().selfadjointView<Eigen::Lower>()));
  }
};

Mesh cactus() { return load_mesh(test::source_dir() / "assets/cactus.obj").mesh; }

TEST(CoarseSpace, ProlongsAnAffineMapExactlyAndHoldsTheConstrainedVertices) {
  const Space s(cactus(), 12);
  ASSERT_EQ(s.coarse.nodes(), 12);
  const Eigen::Matrix3d m = (Eigen::Matrix3d() << 0.3, -0.2, 0.1, 0.05, 0.7, -0.4, 0.2, 0.1, -0.6).finished();
  const Eigen::Vector3d t(1.5, -2.0, 0.25);
  // Node a's map in its own frame: linear part m * spacing on (p - p_a) / spacing, translation m p_a + t.
  Eigen::VectorXd y(12 * s.coarse.nodes());
  for (int a = 0; a < s.coarse.nodes(); ++a) {
    const Eigen::Vector3d at = s.mesh.positions.row(s.coarse.node_vertex(a)).transpose();
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) y[12 * a + 4 * c + k] = m(c, k) * s.coarse.spacing();
      y[12 * a + 4 * c + 3] = m.row(c).dot(at) + t[c];
    }
  }
  Vec4Array z(static_cast<std::size_t>(s.mesh.vertex_count()), Vec4{});
  s.coarse.prolong_add(y, z.data());
  double largest = 0;
  for (int v = 0; v < s.mesh.vertex_count(); ++v) {
    const Eigen::Vector3d want = s.held[static_cast<std::size_t>(v)] ? Eigen::Vector3d::Zero()
                                                                   : Eigen::Vector3d(m * s.mesh.positions.row(v).transpose() + t);
    for (int c = 0; c < 3; ++c) largest = std::max(largest, std::abs(z[static_cast<std::size_t>(v)][c] - want[c]));
  }
  EXPECT_LT(largest, 1e-12 * (1 + t.norm()));
}

TEST(CoarseSpace, ItsLaplacianPartIsTheDenseGalerkinProduct) {
  const Space s(cactus(), 10);
  const int n = s.mesh.vertex_count();
  std::vector<Rotation, CacheAligned<Rotation>> r(static_cast<std::size_t>(n) + 1, Rotation{{1, 0, 0, 0, 1, 0, 0, 0, 1}});
  const std::vector<Eigen::Matrix3d> none(static_cast<std::size_t>(n), Eigen::Matrix3d::Zero());  // no rotation term
  ThreadPool pool(1);
  ASSERT_TRUE(const_cast<CoarseSpace&>(s.coarse).assemble(s.cells, r.data(), none.data(), s.cells.cells_per_term(), pool));
  // The dense reference's matrix sums c over every term, kappa times L_w.
  const test::DenseArap dense(s.mesh, Energy::spokes_and_rims);
  std::vector<Eigen::Triplet<double>> entries;
  for (const auto& term : dense.terms)
    for (int c = 0; c < 3; ++c) {
      const int j = 3 * term.j + c, k = 3 * term.k + c;
      const double w = term.c / s.cells.cells_per_term();
      entries.insert(entries.end(), {{j, j, w}, {k, k, w}, {j, k, -w}, {k, j, -w}});
    }
  Eigen::SparseMatrix<double> l(3 * n, 3 * n);
  l.setFromTriplets(entries.begin(), entries.end());
  const Eigen::MatrixXd p = s.dense_p();
  const Eigen::MatrixXd want = p.transpose() * (l * p), got = s.coarse_matrix();
  EXPECT_LT((got - want).norm(), 1e-8 * want.norm());
}

TEST(CoarseSpace, AtRestItIsTheEnergysSecondDifferenceAlongCoarseDirections) {
  Space s(cactus(), 10);
  const int n = s.mesh.vertex_count();
  std::vector<Rotation, CacheAligned<Rotation>> r(static_cast<std::size_t>(n) + 1, Rotation{{1, 0, 0, 0, 1, 0, 0, 0, 1}});
  // At rest R_i = I and the rotation's stiffness is K0_i = tr(S_i) I - sym(S_i), so T_i = K0_i^-1.
  Vec4Array rest(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) rest[static_cast<std::size_t>(v)] = Vec4{s.mesh.positions(v, 0), s.mesh.positions(v, 1), s.mesh.positions(v, 2), 0};
  std::vector<Eigen::Matrix3d> t(static_cast<std::size_t>(n));
  for (int first = 0; first < n; first += RotationBatch::size) {
    RotationBatch batch;
    double sq[RotationBatch::size];
    const int count = std::min(RotationBatch::size, n - first);
    s.cells.covariances(first, count, rest.data(), batch, sq);
    for (int lane = 0; lane < count; ++lane) {
      Eigen::Matrix3d cov;
      for (int k = 0; k < 9; ++k) cov(k / 3, k % 3) = batch.s[k][lane];
      const Eigen::Matrix3d y = 0.5 * (cov + cov.transpose());
      t[static_cast<std::size_t>(first + lane)] = (y.trace() * Eigen::Matrix3d::Identity() - y).inverse();
    }
  }
  ThreadPool pool(1);
  ASSERT_TRUE(s.coarse.assemble(s.cells, r.data(), t.data(), s.cells.cells_per_term(), pool));
  const Eigen::MatrixXd a = s.coarse_matrix(), p = s.dense_p();
  test::DenseArap dense(s.mesh, Energy::spokes_and_rims);
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd y(a.rows());
    for (Eigen::Index k = 0; k < y.size(); ++k) y[k] = normal(rng);
    const Eigen::VectorXd d = p * y;
    const double h = 1e-4 / d.cwiseAbs().maxCoeff();  // displacements of 1e-4 (the cactus is about 1 across)
    const auto energy = [&](double step) {
      Positions pose = s.mesh.positions;
      for (int v = 0; v < n; ++v)
        for (int c = 0; c < 3; ++c) pose(v, c) += step * d[3 * v + c];
      dense.fit_rotations(pose);
      return dense.energy(pose);
    };
    // E(rest + h d) = h^2 kappa y^T A_c y + O(h^4) on both sides: E is 0 at rest with zero gradient.
    const double second = (energy(h) + energy(-h)) / (2 * h * h), want = s.cells.cells_per_term() * y.dot(a * y);
    EXPECT_NEAR(second, want, 1e-5 * want) << "trial " << trial;
  }
}

}  // namespace
}  // namespace arap
