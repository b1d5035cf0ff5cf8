// Each vertex's share of the ARAP energy (the rigidity heat map) against the dense reference's own terms
// and rotations, closed forms for a uniform scale and a rigid motion, and the sum that is the energy.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "dense_arap.h"
#include "test_support.h"

namespace arap {
namespace {

Mesh cactus() { return load_mesh(test::source_dir() / "assets/cactus.obj").mesh; }

// Bottom fixed, top moved sideways: a bend with every kind of cell.
void bend(Solver& solver, const Mesh& m) {
  std::vector<int> fixed, handles;
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (m.positions(v, 1) < 0.05) fixed.push_back(v);
    else if (m.positions(v, 1) > 2.4) handles.push_back(v);
  }
  Positions targets(static_cast<Eigen::Index>(handles.size()), 3);
  for (std::size_t h = 0; h < handles.size(); ++h)
    targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(handles[h]) + Eigen::RowVector3d(0.8, -0.2, 0.1);
  solver.set_constraints(fixed, handles);
  solver.set_targets(targets);
}

class VertexEnergies : public ::testing::TestWithParam<Energy> {};

TEST_P(VertexEnergies, AreTheReferenceCellsTermsAndSumToTheEnergy) {
  const Mesh m = cactus();
  SolverOptions o;
  o.energy = GetParam();
  o.tolerance = 1e-10;
  o.max_iterations = 2000;
  Solver solver(m, o);
  bend(solver, m);
  const SolveResult r = solver.solve();
  const Eigen::VectorXd e = solver.vertex_energies(false);
  ASSERT_EQ(e.size(), m.vertex_count());
  const double scale = std::abs(r.energy.back());
  EXPECT_NEAR(e.sum(), r.energy.back(), 1e-9 * scale);
  // The reference's cells with its own SVD rotations fitted to the same pose.
  test::DenseArap dense(m, o.energy);
  dense.fit_rotations(r.positions);
  Eigen::VectorXd expected = Eigen::VectorXd::Zero(m.vertex_count());
  for (const auto& t : dense.terms)
    expected[t.cell] += t.c * (dense.edge(r.positions, t.j, t.k) -
                               dense.rotations[static_cast<std::size_t>(t.cell)] * dense.edge(m.positions, t.j, t.k))
                                  .squaredNorm();
  EXPECT_LT((e - expected).cwiseAbs().maxCoeff(), 1e-7 * scale);
  EXPECT_GT(scale, 1e-5) << "a real bend";
}

INSTANTIATE_TEST_SUITE_P(Energies, VertexEnergies, ::testing::Values(Energy::spokes, Energy::spokes_and_rims),
                         [](const auto& info) { return std::string(info.param == Energy::spokes ? "spokes" : "rims"); });

TEST(Rigidity, AUniformScaleGivesSixTimesTheSquaredStretchEverywhere) {
  // Spokes and rims: a triangle's half-cotangent terms sum to A P (P the projector onto its plane), so the
  // fitted rotation of a scaled cell is the identity and its energy (s - 1)^2 2 A per triangle; divided
  // by a third of the triangles' area that is 6 (s - 1)^2, at every vertex, whatever the triangles.
  const Mesh m = cactus();
  Solver solver(m);
  for (double s : {1.0, 1.1, 0.7}) {
    solver.set_pose(s * m.positions);
    solver.refit_rotations();
    const Eigen::VectorXd rigidity = solver.vertex_energies(true);
    for (int v = 0; v < m.vertex_count(); ++v) EXPECT_NEAR(rigidity[v], 6 * (s - 1) * (s - 1), 1e-9) << "vertex " << v << ", s " << s;
  }
}

TEST(Rigidity, ARigidMotionIsRigidEverywhere) {
  // (Spokes with plain cotangent weights are left out: their negative weights let a rotation other than
  // the motion's give a cell a negative energy, see docs/ARCHITECTURE.md.)
  const Mesh m = cactus();
  for (auto [energy, weights] : {std::pair{Energy::spokes, Weights::cotangent_clamped}, std::pair{Energy::spokes_and_rims, Weights::cotangent}}) {
    SolverOptions o;
    o.energy = energy;
    o.weights = weights;
    Solver solver(m, o);
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    Positions moved = (m.positions * turn.transpose()).rowwise() + Eigen::RowVector3d(3, -1, 2);
    solver.set_pose(moved);
    solver.refit_rotations();
    EXPECT_LT(solver.vertex_energies(true).cwiseAbs().maxCoeff(), 1e-10) << to_string(energy);
  }
}

}  // namespace
}  // namespace arap
