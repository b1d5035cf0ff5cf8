// Solver faults, each with a defined result: nothing free, one free vertex, targets far away or beyond
// reach, an energy that overflows, and weights that could make the system indefinite. No solve may
// publish a non-finite position or report a non-finite energy.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "arap/generate.h"
#include "arap/solver.h"
#include "arap/weights.h"
#include "dense_arap.h"

namespace arap {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

double diagonal(const Mesh& m) { return (m.positions.colwise().maxCoeff() - m.positions.colwise().minCoeff()).norm(); }

SolverOptions with(Acceleration a, int iterations = 200, double tolerance = 1e-12) {
  SolverOptions o;
  o.acceleration = a;
  o.max_iterations = iterations;
  o.tolerance = tolerance;
  return o;
}

// The grid's corners are handles moved in z; every other vertex is fixed except `free`.
struct Pins {
  std::vector<int> fixed, handles;
  Positions targets;
};
Pins all_but(const Mesh& m, const std::vector<int>& free) {
  Pins s;
  const int n = m.vertex_count();
  const std::vector<int> corners = {0, static_cast<int>(std::sqrt(n)) - 1, n - static_cast<int>(std::sqrt(n)), n - 1};
  for (int v = 0; v < n; ++v) {
    if (std::find(free.begin(), free.end(), v) != free.end()) continue;
    if (std::find(corners.begin(), corners.end(), v) != corners.end()) s.handles.push_back(v);
    else s.fixed.push_back(v);
  }
  s.targets.resize(static_cast<Eigen::Index>(s.handles.size()), 3);
  for (std::size_t h = 0; h < s.handles.size(); ++h)
    s.targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(s.handles[h]) + Eigen::RowVector3d(0.1, -0.2, 0.7);
  return s;
}

Solver make(const Mesh& m, const Pins& s, const SolverOptions& o) {
  Solver solver(m, o);
  solver.set_constraints(s.fixed, s.handles);
  solver.set_targets(s.targets);
  return solver;
}

void expect_finite(const SolveResult& r) {
  EXPECT_TRUE(r.positions.allFinite());
  for (double e : r.energy) EXPECT_TRUE(std::isfinite(e)) << e;
}

TEST(SolverFaults, EveryVertexConstrainedGivesTheConstraintsAndTheirEnergy) {
  const Mesh m = make_grid(4);
  const Pins s = all_but(m, {});
  test::DenseArap reference(m, Energy::spokes_and_rims);
  Positions expected = m.positions;
  for (std::size_t h = 0; h < s.handles.size(); ++h) expected.row(s.handles[h]) = s.targets.row(static_cast<Eigen::Index>(h));
  reference.fit_rotations(expected);
  for (Acceleration a : accelerations) {
    Solver solver = make(m, s, with(a));
    const SolveResult r = solver.solve();
    expect_finite(r);
    EXPECT_TRUE(r.positions == expected) << to_string(a);
    EXPECT_TRUE(r.converged) << to_string(a);
    EXPECT_NEAR(r.energy.back(), reference.energy(expected), 1e-12 * reference.energy(expected)) << to_string(a);
  }
}

TEST(SolverFaults, OneFreeVertexReachesTheDenseMinimum) {
  const Mesh m = make_grid(4);
  const int centre = 12;
  const Pins s = all_but(m, {centre});
  test::DenseArap reference(m, Energy::spokes_and_rims);
  reference.constrained.assign(static_cast<std::size_t>(m.vertex_count()), 1);
  reference.constrained[centre] = 0;
  Positions x = m.positions;
  for (std::size_t h = 0; h < s.handles.size(); ++h) x.row(s.handles[h]) = s.targets.row(static_cast<Eigen::Index>(h));
  for (int it = 0; it < 2000; ++it) {
    reference.fit_rotations(x);
    x = reference.global_step(x);
  }
  ASSERT_GT((x.row(centre) - m.positions.row(centre)).norm(), 0.02);  // the free vertex does move
  for (Acceleration a : accelerations) {
    Solver solver = make(m, s, with(a, 2000, 1e-14));
    const SolveResult r = solver.solve();
    expect_finite(r);
    EXPECT_LT((r.positions.row(centre) - x.row(centre)).norm(), 1e-7) << to_string(a);
    EXPECT_TRUE((r.positions.array() == x.array()).rowwise().all().count() == m.vertex_count() - 1) << to_string(a);
  }
}

TEST(SolverFaults, AHandleAMillionMeshSizesAwayGivesAFinitePoseThatMeetsIt) {
  const Mesh m = make_cactus();
  std::vector<int> fixed, handles;
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (m.positions(v, 1) < m.positions.col(1).minCoeff() + 0.1) fixed.push_back(v);
    if (m.positions(v, 1) > m.positions.col(1).maxCoeff() - 0.05) handles.push_back(v);
  }
  ASSERT_FALSE(fixed.empty());
  ASSERT_FALSE(handles.empty());
  Positions targets(static_cast<Eigen::Index>(handles.size()), 3);
  const double far = 1e6 * diagonal(m);
  for (std::size_t h = 0; h < handles.size(); ++h)
    targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(handles[h]) + Eigen::RowVector3d(far, 0, 0);
  for (Acceleration a : accelerations) {
    Solver solver(m, with(a, 100, 1e-6));
    solver.set_constraints(fixed, handles);
    solver.set_targets(targets);
    const SolveResult r = solver.solve();
    expect_finite(r);
    for (std::size_t h = 0; h < handles.size(); ++h)
      EXPECT_EQ(r.positions.row(handles[h]), targets.row(static_cast<Eigen::Index>(h))) << to_string(a);
    for (int v : fixed) EXPECT_EQ(r.positions.row(v), m.positions.row(v)) << to_string(a);
    for (std::size_t k = 1; k < r.energy.size(); ++k) EXPECT_LE(r.energy[k], r.energy[k - 1] * (1 + 1e-12)) << to_string(a);
    // Stretched a million times, the mesh lies along the line from the fixed base to the handles.
    EXPECT_GT(r.positions.col(0).maxCoeff() - r.positions.col(0).minCoeff(), 0.99 * far) << to_string(a);
  }
}

TEST(SolverFaults, TargetsBeyondReachAreRefusedAndTheLastOnesKept) {
  const Mesh m = make_grid(4);
  const Pins s = all_but(m, {6, 7, 8, 11, 12, 13, 16, 17, 18});
  Solver solver = make(m, s, with(Acceleration::anderson));
  Solver fresh = make(m, s, with(Acceleration::anderson));
  for (double far : {1e300, 2e12 * diagonal(m)}) {
    Positions bad = s.targets;
    bad(1, 0) = far;
    const std::string message = error_of([&] { solver.set_targets(bad); });
    EXPECT_NE(message.find("of handle vertex 4 lies"), std::string::npos) << message;
    EXPECT_NE(message.find("mesh diagonals from the mesh; targets must lie within 1e+12 diagonals"), std::string::npos)
        << message;
  }
  Positions near = s.targets;
  near(1, 0) = 1e11 * diagonal(m);
  EXPECT_NO_THROW(fresh.set_targets(near));
  expect_finite(fresh.solve());
  // The refused targets left the earlier ones in place.
  fresh.set_targets(s.targets);
  fresh.reset();
  EXPECT_LT((solver.solve().positions - fresh.solve().positions).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SolverFaults, CoordinatesTooLargeForTheArithmeticAreRefused) {
  // Near 1e155 the coordinates are finite but squared lengths overflow (the weights would be NaN).
  Mesh m = make_grid(4);
  m.positions *= 1e155;
  const std::string message = error_of([&] { Solver solver(m); });
  EXPECT_NE(message.find("the rest mesh's coordinates reach 1e+155; the solver accepts up to 1e+100"), std::string::npos)
      << message;
  m.positions *= 1e-60;  // 1.4e95 is accepted, and so is a target 1e11 diagonals away
  const Pins s = all_but(m, {6, 7, 8, 11, 12, 13, 16, 17, 18});
  Pins far = s;
  far.targets(1, 0) = 1e11 * diagonal(m);
  for (Acceleration a : accelerations) expect_finite(make(m, far, with(a, 30)).solve());
}

TEST(SolverFaults, TheSolutionScalesWithTheMeshFromTinyToHuge) {
  const Mesh unit = make_grid(4);
  const Pins s = all_but(unit, {6, 7, 8, 11, 12, 13, 16, 17, 18});
  const Positions expected = make(unit, s, with(Acceleration::none, 40, 0)).solve().positions;
  for (double scale : {1e-90, 1e-30, 1e30, 1e95}) {
    Mesh m = unit;
    m.positions *= scale;
    Pins scaled = s;
    scaled.targets *= scale;
    const SolveResult r = make(m, scaled, with(Acceleration::none, 40, 0)).solve();
    expect_finite(r);
    EXPECT_LT((r.positions / scale - expected).cwiseAbs().maxCoeff(), 1e-9) << scale;
  }
}

// Cotangent weights are negative at obtuse angles, but each triangle's weights form a positive
// semi-definite Dirichlet form, so the assembled system cannot be indefinite: on a jittered grid with
// many negative weights, the solver factors, and an independent dense assembly has no negative eigenvalue.
TEST(SolverFaults, NegativeCotangentWeightsNeverMakeTheSystemIndefinite) {
  Mesh m = make_grid(6);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.13, 0.13);
  for (int v = 0; v < m.vertex_count(); ++v) m.positions(v, 0) += jitter(rng), m.positions(v, 1) += jitter(rng);
  const CornerWeights w = corner_weights(m, Weights::cotangent);
  ASSERT_GT((w.array() < 0).count(), 5);
  for (Energy e : {Energy::spokes, Energy::spokes_and_rims}) {
    test::DenseArap reference(m, e);
    const int n = m.vertex_count();
    Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, n);
    for (const auto& t : reference.terms)
      l(t.j, t.j) += t.c, l(t.k, t.k) += t.c, l(t.j, t.k) -= t.c, l(t.k, t.j) -= t.c;
    const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(l).eigenvalues()[0];
    EXPECT_GT(smallest, -1e-12 * l.diagonal().maxCoeff()) << to_string(e);
    SolverOptions o = with(Acceleration::anderson, 50, 0);
    o.energy = e;
    Solver solver = make(m, all_but(m, {8, 9, 10, 15, 16, 17, 22, 23, 24, 29, 30, 31}), o);
    expect_finite(solver.solve());
  }
}

}  // namespace
}  // namespace arap
