// Anderson acceleration: the extrapolation against a closed form (on a linear map it is GMRES, exact after
// as many steps as unknowns), and the accelerated solver against the plain one: the same fixed point, a
// monotone energy, fewer iterations, the same result on any thread count, warm starts. Newton's method
// against the same: the same minimum, monotone, and the few steps of a second-order method (which a wrong
// Hessian loses). L-BFGS's recursion against the dense BFGS update, and its solver against the plain one.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

#include "anderson.h"
#include "lbfgs.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "test_support.h"

namespace arap {
namespace {

TEST(Anderson, SolvesALinearFixedPointInAsManyStepsAsUnknowns) {
  // G(x) = A x + b with |A| < 1: the plain iteration converges linearly; Anderson with a history of n
  // spans the Krylov space after n pairs and lands on x* = (I - A)^-1 b.
  constexpr int n = 6;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = 0.15 * u(rng);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng);
  const Eigen::VectorXd exact = (Eigen::MatrixXd::Identity(n, n) - a).lu().solve(b);
  Anderson anderson(n, n);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), plain = x, next;
  for (int k = 0; k < n + 2; ++k) {
    const Eigen::VectorXd g = a * x + b;
    x = anderson.step(x, g, next) ? next : g;
    plain = a * plain + b;
  }
  EXPECT_LT((x - exact).norm(), 1e-8 * exact.norm());  // the ridge and the normal equations cost digits
  EXPECT_GT((plain - exact).norm(), 1e3 * (x - exact).norm());  // the plain iteration is far behind
  EXPECT_EQ(anderson.pairs(), n);
}

TEST(Anderson, KeepsOnlyTheLastPairsAndRestartsEmpty) {
  Anderson anderson(3, 2);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3), next;
  EXPECT_FALSE(anderson.step(x, Eigen::VectorXd::Constant(3, 1.0), next));  // no pair yet
  for (int k = 0; k < 4; ++k) anderson.step(x, Eigen::VectorXd::Constant(3, 0.5 + k), next);
  EXPECT_EQ(anderson.pairs(), 2);
  anderson.restart();
  EXPECT_EQ(anderson.pairs(), 0);
  EXPECT_TRUE(anderson.step(x, Eigen::VectorXd::Constant(3, 2.0), next));  // a pair with the last point
}

// The dense BFGS update of an inverse Hessian by one pair (Nocedal & Wright, eq. 6.17):
// H+ = (I - rho s y^T) H (I - rho y s^T) + rho s s^T, rho = 1 / y^T s.
Eigen::MatrixXd bfgs_update(const Eigen::MatrixXd& h, const Eigen::VectorXd& s, const Eigen::VectorXd& y) {
  const double rho = 1.0 / y.dot(s);
  const Eigen::MatrixXd v = Eigen::MatrixXd::Identity(h.rows(), h.cols()) - rho * y * s.transpose();
  return v.transpose() * h * v + rho * s * s.transpose();
}

TEST(Lbfgs, IsTheDenseBfgsUpdateOfTheLastPairsOnAScaledH0) {
  // Secant pairs of a convex quadratic (gradient A x - b) from five points; with a history of 3 the
  // two-loop recursion must apply exactly the updates by the last three pairs to gamma H0, H0 a diagonal
  // that is not a multiple of I (as L_w^-1 is not) and gamma = s^T y / y^T H0 y of the newest pair.
  constexpr int n = 7;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd c(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c(i, j) = u(rng);
  // Softer than H0^-1 along some directions, as the reduced Hessian is softer than L_w: gamma is in (1, 2).
  const Eigen::MatrixXd a = 0.1 * c.transpose() * c + 0.5 * Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd b(n), d0(n), v(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng), d0[i] = 1.0 + 0.2 * u(rng), v[i] = u(rng);
  const Eigen::MatrixXd h0 = d0.asDiagonal();
  Lbfgs lbfgs(n, 3);
  std::vector<Eigen::VectorXd> xs, gs;
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x[i] = u(rng);
    xs.push_back(x);
    gs.push_back(a * x - b);
    lbfgs.record(xs.back(), gs.back(), h0 * gs.back());
  }
  EXPECT_EQ(lbfgs.pairs(), 3);
  // (The pairs are stored in single precision: the reference takes them rounded the same way.)
  const auto rounded = [](const Eigen::VectorXd& v) -> Eigen::VectorXd { return v.cast<float>().cast<double>(); };
  const Eigen::VectorXd s4 = rounded(xs[4] - xs[3]), y4 = rounded(gs[4] - gs[3]);
  const double gamma = s4.dot(y4) / y4.dot(h0 * y4);
  ASSERT_GT(gamma, 1.0);
  ASSERT_LT(gamma, 2.0);
  EXPECT_NEAR(lbfgs.scale(), gamma, 1e-6 * gamma);
  Eigen::MatrixXd h = gamma * h0;
  for (int k = 2; k < 5; ++k) h = bfgs_update(h, rounded(xs[k] - xs[k - 1]), rounded(gs[k] - gs[k - 1]));
  Eigen::VectorXd out;
  lbfgs.apply(v, h0 * v, out);
  // (H0 y_j is stored in single precision too, as differences of H0 g: about 1e-7 of it.)
  EXPECT_LT((out - h * v).norm(), 1e-6 * (h * v).norm());
  // The secant equation of the newest pair: H y = s.
  lbfgs.apply(y4, h0 * y4, out);
  EXPECT_LT((out - s4).norm(), 1e-6 * s4.norm());
  // Without pairs the result is H0 v itself, unscaled: the local-global step.
  lbfgs.restart();
  lbfgs.record(xs[0], gs[0], h0 * gs[0]);
  lbfgs.apply(v, h0 * v, out);
  EXPECT_EQ(out, Eigen::VectorXd(h0 * v));
}

TEST(Lbfgs, GivesTheSameResultsOnAnyPool) {
  // Enough unknowns for many blocks, so that the pool splits the passes: the sums go block by block in
  // order, whatever the threads, and each pass covers every unknown once.
  constexpr Eigen::Index n = 150001;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto random = [&] {
    Eigen::VectorXd v(n);
    for (Eigen::Index i = 0; i < n; ++i) v[i] = u(rng);
    return v;
  };
  Eigen::VectorXd d0 = random(), center = random(), v = random();
  d0 = d0.array() * 0.2 + 1.0;  // H0: a diagonal
  std::vector<Eigen::VectorXd> xs;
  for (int k = 0; k < 7; ++k) xs.push_back(random());
  const auto gradient = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd { return 0.7 * (x - center); };
  ThreadPool one(1), three(3);
  std::vector<Eigen::VectorXd> results;
  std::vector<double> products;
  for (ThreadPool* pool : {static_cast<ThreadPool*>(nullptr), &one, &three}) {
    Lbfgs lbfgs(n, 4);
    for (const Eigen::VectorXd& x : xs) lbfgs.record(x, gradient(x), d0.asDiagonal() * gradient(x), pool);
    ASSERT_EQ(lbfgs.pairs(), 4);
    Eigen::VectorXd out;
    products.push_back(lbfgs.apply(v, d0.asDiagonal() * v, out, pool));
    results.push_back(out);
  }
  EXPECT_EQ(results[0], results[1]);
  EXPECT_EQ(results[0], results[2]);
  EXPECT_EQ(products[0], products[2]);
  EXPECT_NEAR(products[0], v.dot(results[0]), 1e-10 * std::abs(products[0]));
  // On a quadratic with Hessian 0.7 I the pairs make H exact along them: H y = s for the newest pair.
  Lbfgs lbfgs(n, 4);
  for (const Eigen::VectorXd& x : xs) lbfgs.record(x, gradient(x), d0.asDiagonal() * gradient(x), &three);
  const Eigen::VectorXd s = (xs[6] - xs[5]).cast<float>().cast<double>(), y = (gradient(xs[6]) - gradient(xs[5])).cast<float>().cast<double>();
  Eigen::VectorXd out;
  lbfgs.apply(y, d0.asDiagonal() * y, out, &three);
  EXPECT_LT((out - s).norm(), 1e-5 * s.norm());
}

TEST(Lbfgs, ClampsTheScaleOfH0) {
  // gamma = s^T y / y^T H0 y outside [1, 2] is clamped: H = L_w^-1 is exact on the reduced Hessian's
  // stiff modes, so a step under it or past twice it would not converge there.
  for (const double curvature : {0.1, 0.8, 3.0}) {  // H0 = I, the Hessian c I: gamma = 1 / c
    Lbfgs lbfgs(2, 2);
    const Eigen::Vector2d x0(0, 0), x1(1, 0.5);
    lbfgs.record(x0, Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0));
    lbfgs.record(x1, curvature * x1, curvature * x1);
    ASSERT_EQ(lbfgs.pairs(), 1);
    EXPECT_NEAR(lbfgs.scale(), std::clamp(1.0 / curvature, 1.0, 2.0), 1e-6) << curvature;
  }
}

TEST(Lbfgs, ARejectedPairInAFullHistoryCostsItsOldestPair) {
  // The new pair is written into the oldest pair's slot before its curvature is known: when it is
  // rejected, the recursion must go on with the newer pairs only, not with the rejected s and y under the
  // oldest pair's rho.
  Lbfgs lbfgs(3, 2);
  const auto record = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& g) { lbfgs.record(x, g, g); };  // H0 = I
  const Eigen::Matrix3d a = Eigen::Vector3d(0.7, 0.9, 0.6).asDiagonal();  // gradient a x
  const Eigen::Vector3d x0(0, 0, 0), x1(1, 0.2, 0), x2(1.3, 1, -0.5), x3(0.5, 1.5, 0), v(0.3, -0.2, 0.5);
  record(x0, a * x0), record(x1, a * x1), record(x2, a * x2);
  ASSERT_EQ(lbfgs.pairs(), 2);
  record(x3, a * x2 - (x3 - x2));  // y = -s: rejected
  EXPECT_EQ(lbfgs.pairs(), 1);
  const Eigen::Vector3d s = x2 - x1, y = a * s;
  const double gamma = std::clamp(s.dot(y) / y.dot(y), 1.0, 2.0);  // the newest accepted pair's
  const Eigen::MatrixXd h = bfgs_update(gamma * Eigen::MatrixXd::Identity(3, 3), s, y);
  Eigen::VectorXd out;
  lbfgs.apply(v, v, out);
  EXPECT_LT((out - h * v).norm(), 1e-6 * (h * v).norm());
}

TEST(Lbfgs, SkipsAPairOfNegativeCurvatureAndRestartsEmpty) {
  Lbfgs lbfgs(3, 4);
  const Eigen::Vector3d x0(0, 0, 0), x1(1, 0, 0), x2(1, 1, 0), v(0.3, -0.2, 0.5);
  const auto record = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& g) { lbfgs.record(x, g, g); };  // H0 = I
  record(x0, Eigen::Vector3d(1, 1, 1));
  record(x1, Eigen::Vector3d(0, 1, 1) + Eigen::Vector3d(2, 0, 0));  // y = (1, 0, 0): s^T y = 1, gamma 1
  EXPECT_EQ(lbfgs.pairs(), 1);
  record(x2, Eigen::Vector3d(2, 0, 1));  // s = (0, 1, 0), y = (0, -1, 0): s^T y = -1, dropped
  EXPECT_EQ(lbfgs.pairs(), 1);
  Eigen::VectorXd out;
  lbfgs.apply(v, v, out);
  const Eigen::MatrixXd h = bfgs_update(Eigen::MatrixXd::Identity(3, 3), x1 - x0, Eigen::Vector3d(1, 0, 0));
  EXPECT_LT((out - h * v).norm(), 1e-14);
  lbfgs.restart();
  EXPECT_EQ(lbfgs.pairs(), 0);
  record(x0, Eigen::Vector3d(5, 5, 5));  // the first point again: no pair with the forgotten one
  EXPECT_EQ(lbfgs.pairs(), 0);
  lbfgs.apply(v, v, out);
  EXPECT_EQ(out, Eigen::VectorXd(v));
}

struct Bent {
  Mesh mesh;
  std::vector<int> fixed, handles;
  Positions targets;
};

// The bench protocol: the lowest 5% fixed, the highest 2% moved by a quarter of the diagonal in x.
Bent bent(const std::filesystem::path& path) {
  Bent b{load_mesh(path).mesh, {}, {}, {}};
  const Mesh& m = b.mesh;
  std::vector<int> order(static_cast<std::size_t>(m.vertex_count()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return m.positions(x, 1) < m.positions(y, 1); });
  const int n = m.vertex_count(), nf = std::max(1, n * 5 / 100), nh = std::max(1, n * 2 / 100);
  b.fixed.assign(order.begin(), order.begin() + nf);
  b.handles.assign(order.end() - nh, order.end());
  const double diagonal = (m.positions.colwise().maxCoeff() - m.positions.colwise().minCoeff()).norm();
  b.targets.resize(nh, 3);
  for (int h = 0; h < nh; ++h)
    b.targets.row(h) = m.positions.row(b.handles[static_cast<std::size_t>(h)]) + Eigen::RowVector3d(0.25 * diagonal, 0, 0);
  return b;
}

SolveResult solve(const Bent& b, SolverOptions o, Solver** keep = nullptr) {
  static std::unique_ptr<Solver> last;
  last = std::make_unique<Solver>(b.mesh, o);
  last->set_constraints(b.fixed, b.handles);
  last->set_targets(b.targets);
  if (keep) *keep = last.get();
  return last->solve();
}

SolverOptions method(Acceleration a, Energy e = Energy::spokes_and_rims, double tolerance = 1e-12, int iterations = 5000) {
  SolverOptions o;
  o.acceleration = a;
  o.energy = e;
  o.tolerance = tolerance;
  o.max_iterations = iterations;
  return o;
}

// The first iteration whose energy is within eps of e_star (relative), or -1.
int settle_at(const SolveResult& r, double e_star, double eps = 1e-3) {
  for (std::size_t k = 0; k < r.energy.size(); ++k)
    if (r.energy[k] <= e_star + eps * std::abs(e_star)) return static_cast<int>(k);
  return -1;
}

// One entry per iteration, each no higher than the one before (the safeguards' promise).
void expect_monotone(const SolveResult& r) {
  ASSERT_EQ(r.energy.size(), static_cast<std::size_t>(r.iterations) + 1);
  for (std::size_t k = 1; k < r.energy.size(); ++k) EXPECT_LE(r.energy[k], r.energy[k - 1]) << "iteration " << k;
}

// The accelerated solve reached the plain one's energy (to 1e-8 of E*, the lower of the two) monotonically;
// returns E*.
double expect_plain_minimum(const SolveResult& plain, const SolveResult& fast) {
  const double e_star = std::min(plain.energy.back(), fast.energy.back());
  EXPECT_NEAR(fast.energy.back(), plain.energy.back(), 1e-8 * std::abs(e_star));
  expect_monotone(fast);
  return e_star;
}

// The same iterates on one and two threads, for `iterations` iterations.
void expect_same_on_two_threads(const Bent& b, Acceleration a, int iterations) {
  SolverOptions one = method(a, Energy::spokes_and_rims, 0, iterations), two = one;
  two.threads = 2;
  const SolveResult x = solve(b, one), y = solve(b, two);
  EXPECT_EQ(x.energy, y.energy);
  EXPECT_EQ(x.rejected_steps, y.rejected_steps);
  EXPECT_EQ(x.linear_solves, y.linear_solves);
  EXPECT_EQ(x.positions, y.positions);
}

// A second solve from the converged pose stays there.
void expect_warm_start_stays(const Bent& b, Acceleration a) {
  Solver* solver = nullptr;
  const SolveResult first = solve(b, method(a), &solver);
  ASSERT_TRUE(first.converged);
  const SolveResult again = solver->solve();
  EXPECT_TRUE(again.converged);
  EXPECT_LE(again.iterations, 2);
  EXPECT_NEAR(again.energy.back(), first.energy.back(), 1e-10 * first.energy.back());
}

struct Case {
  const char* file;
  bool external;
  Energy energy;
  friend std::ostream& operator<<(std::ostream& os, const Case& c) { return os << c.file << " " << to_string(c.energy); }
};

class Accelerated : public ::testing::TestWithParam<Case> {
 protected:
  Bent load() {
    const Case c = GetParam();
    std::filesystem::path path = test::source_dir() / "assets" / c.file;
    if (c.external) path = test::source_dir() / "assets/external" / c.file;
    if (!std::filesystem::exists(path)) ADD_FAILURE() << path << " is missing: run tools/fetch-meshes";
    return bent(path);
  }
};

TEST_P(Accelerated, ReachesThePlainFixedPointMonotonicallyAndSooner) {
  const Bent b = load();
  const SolveResult plain = solve(b, method(Acceleration::none, GetParam().energy));
  const SolveResult fast = solve(b, method(Acceleration::anderson, GetParam().energy));
  ASSERT_TRUE(plain.converged && fast.converged);
  const double e_star = expect_plain_minimum(plain, fast);
  EXPECT_LE(fast.rejected_steps, fast.iterations);
  // Within 1e-3 of E* in fewer iterations than the plain method.
  EXPECT_LT(settle_at(fast, e_star), settle_at(plain, e_star));
  EXPECT_GT(settle_at(fast, e_star), 0);
}

INSTANTIATE_TEST_SUITE_P(Meshes, Accelerated,
                         ::testing::Values(Case{"cactus.obj", false, Energy::spokes_and_rims},
                                           Case{"bar.obj", false, Energy::spokes_and_rims},
                                           Case{"cactus.obj", false, Energy::spokes},
                                           Case{"cow.off", true, Energy::spokes_and_rims}));

TEST(Accelerated, ThreadsGiveTheSameIterates) {
  expect_same_on_two_threads(bent(test::source_dir() / "assets/cactus.obj"), Acceleration::anderson, 40);
}

TEST(Accelerated, AWarmStartAtTheSolutionStaysThere) {
  expect_warm_start_stays(bent(test::source_dir() / "assets/cactus.obj"), Acceleration::anderson);
}

TEST(Accelerated, BacksOffAfterARejectionOnBunny00) {
  // bunny00 under the bench protocol rejects many extrapolations. Restarting and extrapolating again at once
  // took 183 iterations to 1e-3 of the converged energy (323 rejections); taking plain steps while the
  // history rebuilds takes 119 (68).
  const Mesh m = load_mesh(test::source_dir() / "assets/external/bunny00.off").mesh;
  std::vector<int> order(static_cast<std::size_t>(m.vertex_count()));
  for (int v = 0; v < m.vertex_count(); ++v) order[static_cast<std::size_t>(v)] = v;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return m.positions(a, 1) < m.positions(b, 1); });
  const std::size_t n = order.size();
  const std::vector<int> fixed(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n * 5 / 100));
  const std::vector<int> handles(order.end() - static_cast<std::ptrdiff_t>(n * 2 / 100), order.end());
  const double diagonal = (m.positions.colwise().maxCoeff() - m.positions.colwise().minCoeff()).norm();
  Positions targets(static_cast<Eigen::Index>(handles.size()), 3);
  for (std::size_t h = 0; h < handles.size(); ++h)
    targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(handles[h]) + Eigen::RowVector3d(0.25 * diagonal, 0, 0);
  SolverOptions o;
  o.acceleration = Acceleration::anderson;
  o.tolerance = 1e-12;
  o.max_iterations = 3000;
  Solver solver(m, o);
  solver.set_constraints(fixed, handles);
  solver.set_targets(targets);
  const SolveResult r = solver.solve();
  ASSERT_TRUE(r.converged);
  const double e_star = r.energy.back();
  const auto settled = std::find_if(r.energy.begin(), r.energy.end(), [&](double e) { return e <= e_star * (1 + 1e-3); });
  EXPECT_LE(settled - r.energy.begin(), 130);
  EXPECT_LT(r.rejected_steps, 150);
}

// The cases whose energy is bounded below, for the second-order methods. (Spokes on the cactus and the cow
// go below zero, where cotangent weights are negative: no method settles there, docs/ARCHITECTURE.md; the
// bar's spokes energy is bounded.)
const Case bounded[] = {{"cactus.obj", false, Energy::spokes_and_rims},
                        {"bar.obj", false, Energy::spokes_and_rims},
                        {"bar.obj", false, Energy::spokes},
                        {"cow.off", true, Energy::spokes_and_rims}};

class Newton : public Accelerated {};

TEST_P(Newton, ReachesThePlainMinimumMonotonicallyInFewSteps) {
  const Bent b = load();
  const SolveResult plain = solve(b, method(Acceleration::none, GetParam().energy));
  const SolveResult newton = solve(b, method(Acceleration::newton, GetParam().energy));
  ASSERT_TRUE(plain.converged && newton.converged);
  expect_plain_minimum(plain, newton);
  // To a relative change of 1e-12 in a few steps: the local-global iteration converges linearly and needs
  // hundreds; a Newton step with a wrong Hessian falls back to it.
  EXPECT_LE(newton.iterations, 30);
  EXPECT_LT(newton.iterations * 5, plain.iterations);
  EXPECT_GT(newton.linear_solves, newton.iterations);  // the CG steps' back-substitutions are counted
  EXPECT_EQ(plain.linear_solves, plain.iterations);
}

INSTANTIATE_TEST_SUITE_P(Meshes, Newton, ::testing::ValuesIn(bounded));

class TwoLevel : public Accelerated {};

TEST_P(TwoLevel, ReachesThePlainMinimumMonotonicallyInFewerIterationsThanAnderson) {
  const Bent b = load();
  const SolveResult plain = solve(b, method(Acceleration::none, GetParam().energy));
  const SolveResult anderson = solve(b, method(Acceleration::anderson, GetParam().energy));
  const SolveResult two = solve(b, method(Acceleration::two_level, GetParam().energy));
  ASSERT_TRUE(plain.converged && two.converged);
  const double e_star = std::min({plain.energy.back(), anderson.energy.back(), two.energy.back()});
  EXPECT_NEAR(two.energy.back(), plain.energy.back(), 1e-8 * std::abs(e_star));
  expect_monotone(two);
  EXPECT_EQ(two.linear_solves, two.iterations);  // the coarse step solves only the coarse system
  // The coarse step corrects the slow, smooth part of the error that Anderson extrapolates slowly: a wrong
  // coarse matrix is rejected by the safeguard and leaves Anderson's count.
  EXPECT_LT(settle_at(two, e_star), settle_at(anderson, e_star));
  EXPECT_GT(settle_at(two, e_star), 0);
}

INSTANTIATE_TEST_SUITE_P(Meshes, TwoLevel, ::testing::ValuesIn(bounded));

TEST(TwoLevelMethod, ThreadsGiveTheSameIteratesAndAWarmStartStays) {
  const Bent b = bent(test::source_dir() / "assets/cactus.obj");
  expect_same_on_two_threads(b, Acceleration::two_level, 25);
  expect_warm_start_stays(b, Acceleration::two_level);
}

TEST(TwoLevelMethod, SettlesArmadilloInAFewIterations) {
  // Anderson takes 41 iterations to 1e-3 of E*; with the coarse step 19 (6 steps dropped over the solve
  // to 1e-12), and 25 when A_c is never reassembled (104 dropped).
  const Bent b = bent(test::source_dir() / "assets/external/armadillo.off");
  const SolveResult first = solve(b, method(Acceleration::two_level));
  ASSERT_TRUE(first.converged);
  EXPECT_LE(settle_at(first, first.energy.back()), 22);
  EXPECT_LE(first.rejected_steps, 30);
}

TEST(TwoLevelMethod, StaysMonotoneWhenTheTargetSwingsAndTheCoarseMatrixIsStale) {
  // After a swing the first coarse steps use the last solve's A_c, and some raise the energy: the safeguard
  // drops them. Kept, they raise it past what the local-global step recovers (the cactus: by 0.3-0.6 of the
  // final energy at swings of 0.5 and 1 diagonal, the cow by 3% at 1; armadillo's swing showed no rise).
  for (const char* name : {"assets/cactus.obj", "assets/external/cow.off"}) {
    for (double swing : {0.5, 1.0}) {
      SCOPED_TRACE(std::string(name) + ", swing " + std::to_string(swing));
      Bent b = bent(test::source_dir() / name);
      Solver* solver = nullptr;
      ASSERT_TRUE(solve(b, method(Acceleration::two_level), &solver).converged);
      const double diagonal = (b.mesh.positions.colwise().maxCoeff() - b.mesh.positions.colwise().minCoeff()).norm();
      for (Eigen::Index h = 0; h < b.targets.rows(); ++h) b.targets(h, 0) -= swing * diagonal;
      solver->set_targets(b.targets);
      const SolveResult swung = solver->solve();
      ASSERT_TRUE(swung.converged);
      expect_monotone(swung);
    }
  }
}

TEST(TwoLevelMethod, RefusesACoarseSpaceOutOfRange) {
  const Bent b = bent(test::source_dir() / "assets/bar.obj");
  SolverOptions o = method(Acceleration::two_level);
  for (int nodes : {0, -3, 1025}) {
    o.coarse_nodes = nodes;
    EXPECT_THROW(Solver(b.mesh, o), Error) << nodes;
  }
  o.coarse_nodes = 1;  // one node: a single affine map, still a valid (small) coarse space
  const SolveResult r = solve(b, o);
  EXPECT_TRUE(r.converged);
}

// A coarse space with more unknowns than the mesh (64 nodes of 12 on a 140-vertex mesh) made each iteration
// tens of milliseconds of dense factorisation, which the fuzzer found as a timeout.
TEST(TwoLevelMethod, TakesAtMostOneNodePerEightVerticesAndStillReachesThePlainMinimum) {
  const Bent grid = bent(test::source_dir() / "assets/grid.obj");
  ASSERT_EQ(grid.mesh.vertex_count(), 441);
  Solver* solver = nullptr;
  const SolveResult two = solve(grid, method(Acceleration::two_level, Energy::spokes_and_rims, 1e-12), &solver);
  EXPECT_EQ(solver->coarse_nodes(), 441 / 8);
  const SolveResult plain = solve(grid, method(Acceleration::none, Energy::spokes_and_rims, 1e-12, 20000));
  ASSERT_TRUE(two.converged && plain.converged);
  EXPECT_NEAR(two.energy.back(), plain.energy.back(), 1e-8 * plain.energy.back());
  const Bent cactus = bent(test::source_dir() / "assets/cactus.obj");  // 1,768 vertices: the 64 asked for
  solve(cactus, method(Acceleration::two_level, Energy::spokes_and_rims, 1e-6), &solver);
  EXPECT_EQ(solver->coarse_nodes(), 64);
}

TEST(NewtonMethod, ThreadsGiveTheSameIteratesAndAWarmStartStays) {
  const Bent b = bent(test::source_dir() / "assets/cactus.obj");
  expect_same_on_two_threads(b, Acceleration::newton, 12);
  expect_warm_start_stays(b, Acceleration::newton);
}

TEST(NewtonMethod, SmoothRotationsUseAnderson) {
  const Bent b = bent(test::source_dir() / "assets/cactus.obj");
  const SolveResult newton = solve(b, method(Acceleration::newton, Energy::smooth_rotations, 1e-8, 2000));
  const SolveResult anderson = solve(b, method(Acceleration::anderson, Energy::smooth_rotations, 1e-8, 2000));
  EXPECT_EQ(newton.energy, anderson.energy);
  EXPECT_EQ(newton.linear_solves, newton.iterations);
}

// The energies E_0 .. E_n of the decreases d (E_0 = start), and the first k at which the detector,
// fed E_0 .. E_k after each iteration, says Anderson creeps (-1: never).
std::vector<double> energies(double start, const std::vector<double>& d) {
  std::vector<double> e{start};
  for (double x : d) e.push_back(e.back() - x);
  return e;
}
int first_creep(const std::vector<double>& e, double tolerance) {
  CreepDetector creeping(tolerance);
  for (std::size_t k = 0; k < e.size(); ++k)
    if (creeping(std::vector<double>(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(k) + 1))) return static_cast<int>(k);
  return -1;
}

TEST(CreepDetector, FindsASteadyRateNearOneThatHoldsForThreeChecks) {
  const auto geometric = [](double rate, int n) {
    std::vector<double> d;
    for (int k = 0; k < n; ++k) d.push_back(std::pow(rate, k));
    return d;
  };
  // A constant decrease: steady from the first full pair of windows (k = 10), so the third check, k = 12.
  EXPECT_EQ(first_creep(energies(100, std::vector<double>(40, 1.0)), 1e-6), 12);
  // Rates per iteration of 0.995 (0.975 over a window) creep; 0.98 (0.904) and 0.7 converge.
  EXPECT_EQ(first_creep(energies(100, geometric(0.995, 40)), 1e-6), 12);
  EXPECT_EQ(first_creep(energies(100, geometric(0.98, 40)), 1e-6), -1);
  EXPECT_EQ(first_creep(energies(100, geometric(0.7, 40)), 1e-6), -1);
  // A growing decrease, 1.02 per iteration (1.104 over a window), is not a steady one either.
  EXPECT_EQ(first_creep(energies(1e6, geometric(1.02, 40)), 1e-6), -1);
  // Two steady checks, then a jump at iteration 12: the count starts again once both windows are past it
  // (k = 22), and reaches three at k = 24.
  std::vector<double> jump(40, 1.0);
  jump[11] = 10.0;
  EXPECT_EQ(first_creep(energies(100, jump), 1e-6), 24);
  // Near the tolerance it is not worth Newton's steps: a steady decrease of 5 tolerances per iteration
  // stays with Anderson, one of 11 does not.
  EXPECT_EQ(first_creep(energies(1.0, std::vector<double>(40, 5e-6)), 1e-6), -1);
  EXPECT_EQ(first_creep(energies(1.0, std::vector<double>(40, 11e-6)), 1e-6), 12);
}

class Hybrid : public Accelerated {};

TEST_P(Hybrid, FromRestIsAnderson) {
  // Under the bench protocol Anderson never creeps, so the hybrid is Anderson to the end (1e-12).
  const Bent b = load();
  const SolveResult anderson = solve(b, method(Acceleration::anderson, GetParam().energy));
  const SolveResult hybrid = solve(b, method(Acceleration::hybrid, GetParam().energy));
  ASSERT_TRUE(anderson.converged);
  EXPECT_EQ(hybrid.energy, anderson.energy);
  EXPECT_EQ(hybrid.linear_solves, hybrid.iterations);
}

INSTANTIATE_TEST_SUITE_P(Meshes, Hybrid, ::testing::ValuesIn(bounded));

// The cactus pressed down by 0.9 of its height and pushed 0.3 of it aside: it buckles, and Anderson
// creeps at a steady rate from iteration 74 to 460 iterations (to a relative change of 1e-12).
const Bent& pressed() {
  static const Bent b = [] {
    Bent c = bent(test::source_dir() / "assets/cactus.obj");
    const double height = c.mesh.positions.col(1).maxCoeff() - c.mesh.positions.col(1).minCoeff();
    for (Eigen::Index h = 0; h < c.targets.rows(); ++h)
      c.targets.row(h) = c.mesh.positions.row(c.handles[static_cast<std::size_t>(h)]) + Eigen::RowVector3d(0.3, -0.9, 0) * height;
    return c;
  }();
  return b;
}

// The iterations before a and b first differ.
int common_prefix(const SolveResult& a, const SolveResult& b) {
  const std::size_t n = std::min(a.energy.size(), b.energy.size());
  std::size_t k = 0;
  while (k < n && a.energy[k] == b.energy[k]) ++k;
  return static_cast<int>(k) - 1;
}

TEST(HybridMethod, SwitchesToNewtonWhereAndersonCreeps) {
  const SolveResult anderson = solve(pressed(), method(Acceleration::anderson));
  const SolveResult hybrid = solve(pressed(), method(Acceleration::hybrid));
  ASSERT_TRUE(anderson.converged && hybrid.converged);
  expect_monotone(hybrid);
  EXPECT_NEAR(hybrid.energy.back(), anderson.energy.back(), 1e-8 * anderson.energy.back());
  // Anderson's iterates until the detector, replayed on Anderson's energies, first fires; Newton's steps
  // (more back-substitutions than iterations) after it, to the same minimum in far fewer iterations.
  const int k = common_prefix(anderson, hybrid);
  EXPECT_EQ(k, first_creep(anderson.energy, 1e-12));
  EXPECT_GE(k, 50);
  EXPECT_GT(hybrid.linear_solves, hybrid.iterations);
  EXPECT_LT(3 * hybrid.iterations, anderson.iterations);
}

TEST(HybridMethod, AtTheEditorsToleranceItStopsAtTheMinimumWhereAndersonStopsShort) {
  // The relative change of one iteration falls below 1e-6 during Anderson's creep, well above the
  // minimum; Newton's steps do not creep.
  const double e_star = solve(pressed(), method(Acceleration::hybrid)).energy.back();
  const SolveResult anderson = solve(pressed(), method(Acceleration::anderson, Energy::spokes_and_rims, 1e-6));
  const SolveResult hybrid = solve(pressed(), method(Acceleration::hybrid, Energy::spokes_and_rims, 1e-6));
  ASSERT_TRUE(anderson.converged && hybrid.converged);
  EXPECT_GT(anderson.energy.back(), e_star * (1 + 1e-4));
  EXPECT_LT(hybrid.energy.back(), e_star * (1 + 1e-6));
  EXPECT_LT(hybrid.iterations, anderson.iterations);
}

TEST(HybridMethod, ThreadsGiveTheSameIteratesAndAWarmStartStays) {
  expect_same_on_two_threads(pressed(), Acceleration::hybrid, 90);  // past the switch at 74
  expect_warm_start_stays(pressed(), Acceleration::hybrid);
}

TEST(HybridMethod, SmoothRotationsUseAnderson) {
  const Bent b = bent(test::source_dir() / "assets/cactus.obj");
  const SolveResult hybrid = solve(b, method(Acceleration::hybrid, Energy::smooth_rotations, 1e-8, 2000));
  const SolveResult anderson = solve(b, method(Acceleration::anderson, Energy::smooth_rotations, 1e-8, 2000));
  EXPECT_EQ(hybrid.energy, anderson.energy);
}

class Quasi : public Accelerated {};

TEST_P(Quasi, LbfgsReachesThePlainMinimumMonotonicallyAndSooner) {
  const Bent b = load();
  const SolveResult plain = solve(b, method(Acceleration::none, GetParam().energy));
  const SolveResult lbfgs = solve(b, method(Acceleration::lbfgs, GetParam().energy));
  ASSERT_TRUE(plain.converged && lbfgs.converged);
  const double e_star = expect_plain_minimum(plain, lbfgs);
  // Without pairs the direction is the local-global step (H0 is the global step's solve, in single
  // precision here) and the full step is taken.
  EXPECT_NEAR(lbfgs.energy[1], plain.energy[1], 1e-6 * std::abs(plain.energy[1]));
  EXPECT_LT(settle_at(lbfgs, e_star), settle_at(plain, e_star));
  EXPECT_GT(settle_at(lbfgs, e_star), 0);
  // One back-substitution per iteration, one more for each local-global step after a failed line search.
  EXPECT_GE(lbfgs.linear_solves, lbfgs.iterations);
  EXPECT_LE(lbfgs.linear_solves, lbfgs.iterations + lbfgs.rejected_steps);
}

INSTANTIATE_TEST_SUITE_P(Meshes, Quasi, ::testing::ValuesIn(bounded));

TEST(LbfgsMethod, ThreadsGiveTheSameIteratesAndAWarmStartStays) {
  expect_same_on_two_threads(pressed(), Acceleration::lbfgs, 60);
  expect_warm_start_stays(pressed(), Acceleration::lbfgs);
}

TEST(LbfgsMethod, SmoothRotationsUseAnderson) {
  const Bent b = bent(test::source_dir() / "assets/cactus.obj");
  const SolveResult lbfgs = solve(b, method(Acceleration::lbfgs, Energy::smooth_rotations, 1e-8, 2000));
  const SolveResult anderson = solve(b, method(Acceleration::anderson, Energy::smooth_rotations, 1e-8, 2000));
  EXPECT_EQ(lbfgs.energy, anderson.energy);
}

TEST(Threads, ALargeMeshGivesTheSameIteratesOnAnyThreadCount) {
  // From 4,096 rows the factors are solved in parts. Planned for Factor::plan_parts whatever the threads,
  // the sums come in one order on one thread or three (when the plan followed the threads, armadillo's
  // energies differed in the 14th digit), for the global step's factor and the rotation field's.
  const Bent b = bent(test::source_dir() / "assets/external/armadillo.off");
  for (Energy e : {Energy::spokes_and_rims, Energy::smooth_rotations}) {
    SolverOptions o = method(e == Energy::smooth_rotations ? Acceleration::anderson : Acceleration::lbfgs, e, 0, 10);
    const SolveResult one = solve(b, o);
    for (int threads : {2, 3}) {
      o.threads = threads;
      const SolveResult r = solve(b, o);
      EXPECT_EQ(r.energy, one.energy) << to_string(e) << ", " << threads << " threads";
      EXPECT_EQ(r.positions, one.positions) << to_string(e) << ", " << threads << " threads";
    }
  }
}

TEST(AndersonMethod, SmoothRotationsExtrapolateTheRotationsWithOneGlobalSolveAnIteration) {
  // Anderson over the rotations alone: G(R) = local(global(R), R), and a state's positions are global(R),
  // so an extrapolation is judged by one global solve and an energy pass, and the local step of the next
  // iteration is G's. So an iteration takes one solve (two when the safeguard drops its extrapolation).
  const Bent b = bent(test::source_dir() / "assets/external/armadillo.off");
  const SolveResult r = solve(b, method(Acceleration::anderson, Energy::smooth_rotations, 1e-10, 500));
  ASSERT_TRUE(r.converged);
  EXPECT_LE(settle_at(r, r.energy.back()), 8);  // (the plain iteration, with the field's step: 23)
  EXPECT_LE(r.rejected_steps, 1);
  EXPECT_EQ(r.linear_solves, r.iterations + r.rejected_steps);
  expect_monotone(r);
}

TEST(AndersonMethod, SmoothRotationsDropTheExtrapolationsThatRaiseTheEnergy) {
  // On the camel some extrapolated rotations raise E: the safeguard drops them for G(R), whose rotations
  // must be restored, and the energy stays monotone on the way to the plain method's minimum.
  const Bent b = bent(test::source_dir() / "assets/external/camel.off");
  const SolveResult fast = solve(b, method(Acceleration::anderson, Energy::smooth_rotations, 1e-10, 2000));
  const SolveResult plain = solve(b, method(Acceleration::none, Energy::smooth_rotations, 1e-10, 2000));
  ASSERT_TRUE(fast.converged && plain.converged);
  EXPECT_GE(fast.rejected_steps, 1);
  expect_monotone(fast);
  EXPECT_NEAR(fast.energy.back(), plain.energy.back(), 1e-6 * plain.energy.back());
}

TEST(LbfgsMethod, WhereAndersonCreepsItStopsAtALocalMinimumAtTheEditorsTolerance) {
  // The pressed cactus buckles and has more than one minimum: Anderson and the hybrid settle at 0.838,
  // L-BFGS at 0.615. Whichever it is, its pose must be a fixed point of the plain local-global map (a
  // stationary point that the plain method, started there, does not leave), and the editor's tolerance
  // must stop near it rather than on a creep.
  const SolveResult anderson = solve(pressed(), method(Acceleration::anderson, Energy::spokes_and_rims, 1e-6));
  const SolveResult lbfgs = solve(pressed(), method(Acceleration::lbfgs, Energy::spokes_and_rims, 1e-6));
  Solver* solver = nullptr;
  const SolveResult exact = solve(pressed(), method(Acceleration::lbfgs), &solver);
  ASSERT_TRUE(anderson.converged && lbfgs.converged && exact.converged);
  expect_monotone(lbfgs);
  expect_monotone(exact);
  const double e_star = exact.energy.back();
  EXPECT_LT(lbfgs.energy.back(), e_star * (1 + 1e-5));
  EXPECT_LT(lbfgs.iterations, anderson.iterations);
  Solver plain(pressed().mesh, method(Acceleration::none));
  plain.set_constraints(pressed().fixed, pressed().handles);
  plain.set_targets(pressed().targets);
  plain.set_pose(exact.positions);
  const SolveResult stay = plain.solve();
  EXPECT_GT(stay.energy.back(), e_star * (1 - 1e-8));
  EXPECT_LT((stay.positions - exact.positions).cwiseAbs().maxCoeff(), 1e-6);  // (the cactus is about 3 high)
}

TEST(Accelerated, AHistoryOutOfRangeIsRefused) {
  const Mesh m = load_mesh(test::source_dir() / "assets/cactus.obj").mesh;
  SolverOptions o;
  o.history = 0;
  EXPECT_THROW(Solver(m, o), Error);
  o.history = 51;
  EXPECT_THROW(Solver(m, o), Error);
}

}  // namespace
}  // namespace arap
