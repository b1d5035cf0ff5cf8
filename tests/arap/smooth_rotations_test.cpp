// Smooth-rotation ARAP (Levi & Gotsman 2014) against the plain reference in dense_arap.h: its energy with
// the solver's own rotations, the local step as the exact minimum over each rotation with its neighbours
// held (at convergence every rotation is that minimum), the global step, monotone energy with and
// without Anderson, one fixed point for both, the rotation field's step, the spokes energy at alpha = 0, and
// threads.
#include <gtest/gtest.h>

#include <algorithm>

#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "dense_arap.h"
#include "test_support.h"

namespace arap {
namespace {

Mesh cactus() { return load_mesh(test::source_dir() / "assets/cactus.obj").mesh; }

struct Bend {
  std::vector<int> fixed, handles;
  Positions targets;
};

Bend bend(const Mesh& m) {
  Bend b;
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (m.positions(v, 1) < 0.05) b.fixed.push_back(v);
    else if (m.positions(v, 1) > 2.4) b.handles.push_back(v);
  }
  b.targets.resize(static_cast<Eigen::Index>(b.handles.size()), 3);
  for (std::size_t h = 0; h < b.handles.size(); ++h)
    b.targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(b.handles[h]) + Eigen::RowVector3d(0.9, -0.3, 0.2);
  return b;
}

SolveResult solve(const Mesh& m, SolverOptions o, Solver** keep = nullptr) {
  static std::unique_ptr<Solver> kept;
  kept = std::make_unique<Solver>(m, o);
  const Bend b = bend(m);
  kept->set_constraints(b.fixed, b.handles);
  kept->set_targets(b.targets);
  if (keep) *keep = kept.get();
  return kept->solve();
}

SolverOptions smooth(double alpha, Acceleration a = Acceleration::none) {
  SolverOptions o;
  o.energy = Energy::smooth_rotations;
  o.smoothness = alpha;
  o.acceleration = a;
  o.tolerance = 1e-13;
  o.max_iterations = 20000;
  return o;
}

TEST(SmoothRotations, ConvergesToTheReferencesStationaryPoint) {
  const Mesh m = cactus();
  Solver* solver = nullptr;
  const SolveResult r = solve(m, smooth(0.02, Acceleration::anderson), &solver);
  ASSERT_TRUE(r.converged) << r.iterations;
  const std::vector<Eigen::Matrix3d> rotations = solver->rotations();
  test::DenseSmooth dense(m, 0.02);
  // The reported energy is the reference's energy of the pose with the solver's rotations.
  const double e = dense.energy(r.positions, rotations);
  EXPECT_NEAR(r.energy.back(), e, 1e-9 * e);
  // Each rotation is the best one for its cell with its neighbours' held (the local step's formula).
  double worst = 0;
  for (int v = 0; v < m.vertex_count(); ++v)
    worst = std::max(worst, (dense.best_rotation(v, r.positions, rotations) - rotations[static_cast<std::size_t>(v)]).norm());
  EXPECT_LT(worst, 1e-5);
  // The pose is the global step's for those rotations (the same factor and right-hand side as spokes).
  test::DenseArap& global = dense.spokes;
  global.rotations = rotations;
  global.constrained.assign(static_cast<std::size_t>(m.vertex_count()), 0);
  const Bend b = bend(m);
  for (int v : b.fixed) global.constrained[static_cast<std::size_t>(v)] = 1;
  for (int v : b.handles) global.constrained[static_cast<std::size_t>(v)] = 1;
  EXPECT_LT((global.global_step(r.positions) - r.positions).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(SmoothRotations, EnergyNeverRisesAndBothMethodsMeet) {
  const Mesh m = cactus();
  double final_energy[2] = {0, 0};
  int iterations[2] = {0, 0};
  for (Acceleration a : {Acceleration::none, Acceleration::anderson}) {
    SolverOptions o = smooth(0.05, a);
    o.tolerance = 1e-10;
    const SolveResult r = solve(m, o);
    ASSERT_TRUE(r.converged) << to_string(a);
    for (std::size_t k = 1; k < r.energy.size(); ++k)
      ASSERT_LE(r.energy[k], r.energy[k - 1] * (1 + 1e-13)) << to_string(a) << " iteration " << k;
    final_energy[a == Acceleration::anderson] = r.energy.back();
    iterations[a == Acceleration::anderson] = r.iterations;
  }
  EXPECT_NEAR(final_energy[1], final_energy[0], 1e-6 * final_energy[0]);
  // (Anderson settled three times sooner until the rotation field's step; now both take tens of iterations.)
  EXPECT_LE(std::max(iterations[0], iterations[1]), 60) << iterations[0] << " " << iterations[1];
}

TEST(SmoothRotations, TheRotationFieldStepCarriesTheSmoothnessAcrossTheMesh) {
  // At a large alpha the sweeps carry the coupling one ring each: without the rotation field's step the
  // cactus needed 98 iterations to within 1e-3 of its minimum (4 with it). The end is the reference's
  // stationary point (above), so the step changes the path, not the minimum.
  const Mesh m = cactus();
  const SolveResult r = solve(m, smooth(0.2, Acceleration::anderson));
  ASSERT_TRUE(r.converged) << r.iterations;
  const double minimum = *std::min_element(r.energy.begin(), r.energy.end());
  int to_1e3 = 0;
  while (r.energy[static_cast<std::size_t>(to_1e3)] > minimum * (1 + 1e-3)) ++to_1e3;
  EXPECT_LE(to_1e3, 15);
  for (std::size_t k = 1; k < r.energy.size(); ++k) ASSERT_LE(r.energy[k], r.energy[k - 1] * (1 + 1e-13)) << k;
}

TEST(SmoothRotations, ZeroSmoothnessIsTheSpokesEnergy) {
  const Mesh m = cactus();
  SolverOptions spokes;
  spokes.energy = Energy::spokes;
  spokes.acceleration = Acceleration::none;
  spokes.tolerance = 1e-12;
  spokes.max_iterations = 5000;
  const SolveResult a = solve(m, spokes);
  const SolveResult b = solve(m, smooth(0.0));
  EXPECT_NEAR(b.energy.back(), a.energy.back(), 1e-8 * std::abs(a.energy.back()));
  EXPECT_LT((a.positions - b.positions).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(SmoothRotations, SmoothnessSmoothsTheRotations) {
  // More alpha, less difference between neighbouring rotations (the bending sum without its weight).
  const Mesh m = cactus();
  double last = 1e300;
  for (double alpha : {0.0, 0.02, 0.2}) {
    Solver* solver = nullptr;
    const SolveResult r = solve(m, smooth(alpha, Acceleration::anderson), &solver);
    test::DenseSmooth unit(m, 1.0);
    const std::vector<Eigen::Matrix3d> rotations = solver->rotations();
    const double bending = unit.energy(r.positions, rotations) - unit.spokes.energy(r.positions);
    EXPECT_LT(bending, last) << "alpha " << alpha;
    last = bending;
  }
}

TEST(SmoothRotations, ThreadsGiveIdenticalIterates) {
  const Mesh m = cactus();
  SolverOptions one = smooth(0.02, Acceleration::anderson), two = one;
  one.max_iterations = two.max_iterations = 40;
  two.threads = 2;
  const SolveResult a = solve(m, one);
  const SolveResult b = solve(m, two);
  EXPECT_EQ(a.energy, b.energy);
  EXPECT_EQ(a.positions, b.positions);
}

TEST(SmoothRotations, ABadSmoothnessIsRefused) {
  const Mesh m = cactus();
  for (double alpha : {-0.1, std::nan(""), HUGE_VAL}) {
    SolverOptions o = smooth(alpha);
    EXPECT_THROW(Solver(m, o), Error) << alpha;
  }
}

}  // namespace
}  // namespace arap
