// The cells of the energy (cells.h) against the dense reference's explicit list of terms: the edge
// weights of the one-rings, the rest-pose sum, each cell's covariance S_i and sum of c |e'|^2 for a
// random pose, and the right-hand side b_i for random rotations, for both energies.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>
#include <random>
#include <tuple>

#include "arap/generate.h"
#include "cells.h"
#include "dense_arap.h"

namespace arap {
namespace {

// A mesh with irregular triangles (obtuse ones included) and a boundary, so that every kind of weight and
// one-ring shows up.
Mesh irregular_mesh() {
  Mesh m = make_grid(5);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> jitter(-0.12, 0.12);
  for (int v = 0; v < m.vertex_count(); ++v) {
    m.positions(v, 0) += jitter(rng);
    m.positions(v, 1) += jitter(rng);
    m.positions(v, 2) = 0.3 * std::sin(2.0 * m.positions(v, 0)) + jitter(rng);
  }
  return m;
}

// Two cones on a jittered ring of 300 vertices, base to base: two apexes of valence 300, which each cell's
// ring must hold (the build once searched the ring for each corner: quadratic in the valence).
Mesh double_cone() {
  const int rim = 300;
  Mesh m;
  m.positions.resize(rim + 2, 3);
  m.triangles.resize(2 * rim, 3);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  for (int k = 0; k < rim; ++k) {
    const double a = 2.0 * M_PI * (k + 0.3 * jitter(rng)) / rim, r = 1.0 + jitter(rng);
    m.positions.row(k) << r * std::cos(a), r * std::sin(a), jitter(rng);
  }
  m.positions.row(rim) << 0.1, -0.05, 0.6;
  m.positions.row(rim + 1) << -0.05, 0.1, -0.5;
  for (int k = 0; k < rim; ++k) {
    m.triangles.row(k) << rim, k, (k + 1) % rim;
    m.triangles.row(rim + k) << rim + 1, (k + 1) % rim, k;
  }
  return m;
}

Vec4Array padded(const Positions& p) {
  Vec4Array out(static_cast<std::size_t>(p.rows()) + 1);  // one more: gathers may read a lane past the end
  for (Eigen::Index v = 0; v < p.rows(); ++v) out[static_cast<std::size_t>(v)] = Vec4{p(v, 0), p(v, 1), p(v, 2), 0.0};
  return out;
}

class CellsVersusTerms : public ::testing::TestWithParam<std::tuple<Energy, bool>> {  // the energy; the double cone
 protected:
  CellsVersusTerms()
      : mesh(std::get<1>(GetParam()) ? double_cone() : irregular_mesh()),
        dense(mesh, energy()),
        cells(energy(), mesh, corner_weights(mesh, Weights::cotangent)) {}
  static Energy energy() { return std::get<0>(GetParam()); }
  Mesh mesh;
  test::DenseArap dense;
  Cells cells;
};

TEST_P(CellsVersusTerms, WeightsAreTheCotangentFormulaOfEachEdge) {
  // w_ij = 1/2 (cot alpha + cot beta) over the edge's triangles, from the angles opposite the edge.
  std::map<std::pair<int, int>, double> expected;
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles(f, k), i = mesh.triangles(f, (k + 1) % 3), j = mesh.triangles(f, (k + 2) % 3);
      const Eigen::Vector3d u = mesh.positions.row(i) - mesh.positions.row(a), v = mesh.positions.row(j) - mesh.positions.row(a);
      const double half_cot = 0.5 / std::tan(std::atan2(u.cross(v).norm(), u.dot(v)));
      expected[{std::min(i, j), std::max(i, j)}] += half_cot;
    }
  int seen = 0;
  cells.for_each_neighbour([&](int i, int m, double w) {
    ++seen;
    const auto it = expected.find({std::min(i, m), std::max(i, m)});
    ASSERT_NE(it, expected.end()) << i << "-" << m << " is not an edge";
    EXPECT_NEAR(w, it->second, 1e-12) << "edge " << i << "-" << m;
  });
  EXPECT_EQ(seen, 2 * static_cast<int>(expected.size())) << "each edge once from each end";
}

TEST_P(CellsVersusTerms, RestSumCovariancesAndDeformedSums) {
  double rest_sq = 0;
  for (const auto& t : dense.terms) rest_sq += t.c * dense.edge(mesh.positions, t.j, t.k).squaredNorm();
  EXPECT_NEAR(cells.rest_sq(), rest_sq, 1e-12 * rest_sq);

  Positions pose = mesh.positions;
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (int v = 0; v < pose.rows(); ++v)
    for (int k = 0; k < 3; ++k) pose(v, k) += noise(rng);
  std::vector<Eigen::Matrix3d> s(static_cast<std::size_t>(mesh.vertex_count()), Eigen::Matrix3d::Zero());
  std::vector<double> deformed(static_cast<std::size_t>(mesh.vertex_count()), 0.0);
  for (const auto& t : dense.terms) {
    s[static_cast<std::size_t>(t.cell)] += t.c * dense.edge(mesh.positions, t.j, t.k) * dense.edge(pose, t.j, t.k).transpose();
    deformed[static_cast<std::size_t>(t.cell)] += t.c * dense.edge(pose, t.j, t.k).squaredNorm();
  }
  const Vec4Array p = padded(pose);
  double total = 0, expected_total = 0;
  for (double d : deformed) expected_total += d;
  for (int first = 0; first < mesh.vertex_count(); first += RotationBatch::size) {
    const int count = std::min(RotationBatch::size, mesh.vertex_count() - first);
    RotationBatch batch{};
    double deformed_sq[RotationBatch::size];
    cells.covariances(first, count, p.data(), batch, deformed_sq);
    for (int lane = 0; lane < count; ++lane) {
      const int i = first + lane;
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 3; ++col)
          EXPECT_NEAR(batch.s[3 * row + col][lane], s[static_cast<std::size_t>(i)](row, col), 1e-12) << "S of cell " << i;
      // Per cell only for spokes (a spoke belongs to the cells of its ends); with rims, the sums agree.
      if (energy() == Energy::spokes) {
        EXPECT_NEAR(deformed_sq[lane], deformed[static_cast<std::size_t>(i)], 1e-12) << "cell " << i;
      }
      total += deformed_sq[lane];
    }
  }
  EXPECT_NEAR(total, expected_total, 1e-12 * expected_total) << "sum over the cells of c |e'|^2";
}

TEST_P(CellsVersusTerms, RightHandSidesForGivenRotations) {
  std::mt19937 rng(8);
  std::normal_distribution<double> n;
  const int nv = mesh.vertex_count();
  std::vector<Rotation> r(static_cast<std::size_t>(nv) + 1);  // one more for the last column's load
  for (int v = 0; v < nv; ++v) {
    dense.rotations[static_cast<std::size_t>(v)] =
        Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    Eigen::Map<Eigen::Matrix3d>(r[static_cast<std::size_t>(v)].c) = dense.rotations[static_cast<std::size_t>(v)];  // column-major
  }
  // The normal equations of the terms are K L_w p' = K b (each term is in K = 2 or 3 cells per triangle):
  // b_j = 1/K sum over the terms with an end at j of +-c R_cell (p_j - p_k), no constrained neighbours.
  Positions expected = Positions::Zero(nv, 3);
  for (const auto& t : dense.terms) {
    const Eigen::RowVector3d g =
        (t.c * dense.rotations[static_cast<std::size_t>(t.cell)] * dense.edge(mesh.positions, t.j, t.k)).transpose();
    expected.row(t.j) += g;
    expected.row(t.k) -= g;
  }
  const double cells_per_term = energy() == Energy::spokes ? 2.0 : 3.0;
  std::vector<int> rows(static_cast<std::size_t>(nv)), coupling_start(static_cast<std::size_t>(nv) + 1, 0);
  for (int v = 0; v < nv; ++v) rows[static_cast<std::size_t>(v)] = v;
  const Vec4Array p = padded(mesh.positions);
  Vec4Array out(static_cast<std::size_t>(nv) + 1);
  cells.right_hand_sides(rows.data(), rows.size(), r.data(), coupling_start.data(), nullptr, p.data(), out.data());
  for (int v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(out[static_cast<std::size_t>(v)][k], expected(v, k) / cells_per_term, 1e-12) << "b of vertex " << v;
}

INSTANTIATE_TEST_SUITE_P(Energies, CellsVersusTerms,
                         ::testing::Combine(::testing::Values(Energy::spokes, Energy::spokes_and_rims), ::testing::Bool()),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param) == Energy::spokes ? "spokes" : "spokes_and_rims") +
                                  (std::get<1>(info.param) ? "_double_cone" : "_irregular_grid");
                         });

}  // namespace
}  // namespace arap
