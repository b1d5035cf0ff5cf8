// The ARAP solver against an independent dense reference, closed forms and invariants.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>
#include <random>

#include "arap/diagnostics.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "dense_arap.h"
#include "test_support.h"

namespace arap {
namespace {

double diagonal(const Mesh& m) { return (m.positions.colwise().maxCoeff() - m.positions.colwise().minCoeff()).norm(); }

// Fixed: vertices with y below `low`; handles: y above `high`, moved by `offset`.
struct Pinning {
  std::vector<int> fixed, handles;
  Positions targets;
};

Pinning bend(const Mesh& m, double low, double high, const Eigen::RowVector3d& offset) {
  Pinning s;
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (m.positions(v, 1) < low) s.fixed.push_back(v);
    else if (m.positions(v, 1) > high) s.handles.push_back(v);
  }
  s.targets.resize(static_cast<Eigen::Index>(s.handles.size()), 3);
  for (std::size_t h = 0; h < s.handles.size(); ++h)
    s.targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(s.handles[h]) + offset;
  return s;
}

Solver make_solver(const Mesh& m, const Pinning& s, SolverOptions o = {}) {
  Solver solver(m, o);
  solver.set_constraints(s.fixed, s.handles);
  solver.set_targets(s.targets);
  return solver;
}

struct DenseCase {
  const char* mesh;
  Energy energy;
  Weights weights = Weights::cotangent;
  int threads = 1;
  friend std::ostream& operator<<(std::ostream& os, const DenseCase& c) {
    return os << c.mesh << " " << to_string(c.energy) << " " << to_string(c.weights) << " " << c.threads << " thread(s)";
  }
};

Mesh small_mesh(const std::string& name) {
  if (name == "bar") return make_bar(2, 6, 2, 1.0, 3.0, 1.0);
  if (name == "grid") return make_grid(6);
  if (name == "needle") {
    // The grid with one vertex pushed almost onto its neighbour: a needle (an angle of about a degree,
    // cotangents near 60) and the obtuse triangles beside it, whose cotangents are negative.
    Mesh m = make_grid(6);
    m.positions(16, 0) += 0.97 * (m.positions(17, 0) - m.positions(16, 0));
    m.positions(16, 1) += 0.01;
    return m;
  }
  if (name == "nonmanifold") {
    // The grid with a fin on an inner edge (three triangles there), a triangle hanging from a boundary
    // vertex by that vertex alone (two fans around it), and one triangle turned the other way.
    Mesh m = make_grid(6);
    const auto id = [](int i, int j) { return j * 7 + i; };
    const int base = m.vertex_count();
    m.positions.conservativeResize(base + 3, 3);
    m.positions.row(base) = 0.5 * (m.positions.row(id(3, 3)) + m.positions.row(id(4, 3))) + Eigen::RowVector3d(0.05, 0.1, 0.4);
    m.positions.row(base + 1) = m.positions.row(id(0, 3)) + Eigen::RowVector3d(-0.3, 0.1, 0.2);
    m.positions.row(base + 2) = m.positions.row(id(0, 3)) + Eigen::RowVector3d(-0.25, -0.15, -0.2);
    const int f = m.triangle_count();
    m.triangles.conservativeResize(f + 2, 3);
    m.triangles.row(f) << id(3, 3), id(4, 3), base;
    m.triangles.row(f + 1) << id(0, 3), base + 1, base + 2;
    std::swap(m.triangles(7, 1), m.triangles(7, 2));
    return m;
  }
  Mesh m = make_icosphere(1);  // a slightly irregular sphere, so that cotangents differ
  for (int v = 0; v < m.vertex_count(); ++v) m.positions(v, 0) *= 1.0 + 0.2 * m.positions(v, 1);
  return m;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

// Marks the pinning's vertices constrained in the reference, puts them in place in `start` (fixed at rest,
// handles at their targets) and fits the reference's rotations to that pose, which it returns.
Positions constrain(test::DenseArap& reference, const Pinning& s, Positions start) {
  reference.constrained.assign(static_cast<std::size_t>(start.rows()), 0);
  for (int v : s.fixed) {
    reference.constrained[static_cast<std::size_t>(v)] = 1;
    start.row(v) = reference.rest.positions.row(v);
  }
  for (std::size_t h = 0; h < s.handles.size(); ++h) {
    reference.constrained[static_cast<std::size_t>(s.handles[h])] = 1;
    start.row(s.handles[h]) = s.targets.row(static_cast<Eigen::Index>(h));
  }
  reference.fit_rotations(start);
  return start;
}

class MatchesDenseReference : public ::testing::TestWithParam<DenseCase> {};

TEST_P(MatchesDenseReference, IteratesAndEnergies) {
  const DenseCase c = GetParam();
  const Mesh m = small_mesh(c.mesh);
  const Pinning s =
      bend(m, m.positions.col(1).minCoeff() + 0.3, m.positions.col(1).maxCoeff() - 0.3, Eigen::RowVector3d(0.6, -0.2, 0.3));
  SolverOptions o;
  o.energy = c.energy;
  o.weights = c.weights;
  o.threads = c.threads;
  o.max_iterations = 1;
  o.tolerance = 0;
  o.acceleration = Acceleration::none;  // the plain local-global step, step by step
  Solver solver = make_solver(m, s, o);

  test::DenseArap dense(m, c.energy, c.weights);
  Positions p = constrain(dense, s, m.positions);
  for (int k = 1; k <= 12; ++k) {
    const double e_before = dense.energy(p);
    p = dense.global_step(p);
    dense.fit_rotations(p);
    const double e_after = dense.energy(p);
    const SolveResult r = solver.solve();
    ASSERT_EQ(r.iterations, 1);
    EXPECT_NEAR(r.energy[0], e_before, 1e-9 * std::max(1.0, e_before)) << "iteration " << k;
    EXPECT_NEAR(r.energy[1], e_after, 1e-9 * std::max(1.0, e_after)) << "iteration " << k;
    EXPECT_LT((r.positions - p).cwiseAbs().maxCoeff(), 1e-9) << "iteration " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Small, MatchesDenseReference,
                         ::testing::Values(DenseCase{"bar", Energy::spokes}, DenseCase{"bar", Energy::spokes_and_rims},
                                           DenseCase{"grid", Energy::spokes}, DenseCase{"grid", Energy::spokes_and_rims},
                                           DenseCase{"sphere", Energy::spokes}, DenseCase{"sphere", Energy::spokes_and_rims},
                                           DenseCase{"nonmanifold", Energy::spokes},
                                           DenseCase{"nonmanifold", Energy::spokes_and_rims}, DenseCase{"needle", Energy::spokes},
                                           DenseCase{"needle", Energy::spokes_and_rims},
                                           DenseCase{"needle", Energy::spokes, Weights::cotangent_clamped},
                                           DenseCase{"sphere", Energy::spokes, Weights::cotangent_clamped},
                                           DenseCase{"sphere", Energy::spokes_and_rims, Weights::cotangent_clamped},
                                           DenseCase{"bar", Energy::spokes, Weights::uniform},
                                           DenseCase{"nonmanifold", Energy::spokes_and_rims, Weights::uniform},
                                           DenseCase{"sphere", Energy::spokes, Weights::cotangent, 2},
                                           DenseCase{"needle", Energy::spokes_and_rims, Weights::cotangent, 2},
                                           DenseCase{"bar", Energy::spokes_and_rims, Weights::uniform, 3}));

TEST(MatchesSparseReference, TenThousandVerticesOnTwoThreads) {
  // Large enough for the parallel plan of the factorization and the solve, against Eigen's SimplicialLDLT
  // on the test's own Laplacian.
  Mesh m = make_icosphere(5);
  for (int v = 0; v < m.vertex_count(); ++v) m.positions(v, 0) *= 1.0 + 0.3 * m.positions(v, 1);  // irregular cotangents
  ASSERT_GT(m.vertex_count(), 10000);
  const Pinning s = bend(m, -0.7, 0.7, Eigen::RowVector3d(0.5, -0.2, 0.3));
  SolverOptions o;
  o.threads = 2;
  o.max_iterations = 1;
  o.tolerance = 0;
  o.acceleration = Acceleration::none;  // the plain local-global step, which the reference takes
  Solver solver = make_solver(m, s, o);
  test::DenseArap reference(m, o.energy, o.weights);
  Positions p = constrain(reference, s, m.positions);
  for (int k = 1; k <= 4; ++k) {
    p = reference.sparse_global_step(p);
    reference.fit_rotations(p);
    const double e = reference.energy(p);
    const SolveResult r = solver.solve();
    EXPECT_NEAR(r.energy[1], e, 1e-9 * e) << "iteration " << k;
    EXPECT_LT((r.positions - p).cwiseAbs().maxCoeff(), 1e-8) << "iteration " << k;
  }
}

// The solver's state: reset, set_pose, current_positions, and a progress callback that stops the solve.
class SolverState : public ::testing::Test {
 protected:
  SolverState() : mesh(small_mesh("sphere")), pinning(bend(mesh, -0.5, 0.5, Eigen::RowVector3d(0.4, 0.1, -0.3))) {
    options.max_iterations = 40;
    options.tolerance = 0;
  }
  Mesh mesh;
  Pinning pinning;
  SolverOptions options;
};

TEST_F(SolverState, ResetStartsAgainFromTheRestPose) {
  Solver used = make_solver(mesh, pinning, options);
  used.solve();
  Pinning moved = pinning;
  moved.targets.rowwise() += Eigen::RowVector3d(0.2, 0, 0);
  used.set_targets(moved.targets);
  used.solve();
  used.set_targets(pinning.targets);
  used.reset();
  EXPECT_TRUE((used.current_positions().array() == mesh.positions.array()).all());
  const SolveResult again = used.solve();
  const SolveResult fresh = make_solver(mesh, pinning, options).solve();
  EXPECT_TRUE((again.positions.array() == fresh.positions.array()).all()) << "a reset solver repeats a fresh one";
  EXPECT_EQ(again.energy, fresh.energy);
}

TEST_F(SolverState, SetPoseIsTheNextStart) {
  // A pose from elsewhere: the dense reference's first step from it is the solver's.
  Positions start = mesh.positions;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int v = 0; v < mesh.vertex_count(); ++v)
    for (int k = 0; k < 3; ++k) start(v, k) += noise(rng);
  options.max_iterations = 1;
  options.acceleration = Acceleration::none;  // the plain step, which the reference takes
  Solver solver = make_solver(mesh, pinning, options);
  solver.set_pose(start);
  EXPECT_TRUE((solver.current_positions().array() == start.array()).all());
  test::DenseArap dense(mesh, options.energy);
  Positions p = constrain(dense, pinning, start);
  const double e0 = dense.energy(p);
  p = dense.global_step(p);
  const SolveResult r = solver.solve();
  EXPECT_NEAR(r.energy[0], e0, 1e-9 * e0) << "E_0 is the energy of the given pose with its constraints met";
  EXPECT_LT((r.positions - p).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NE(error_of([&] { solver.set_pose(Positions(3, 3)); }).find("wrong vertex count"), std::string::npos);
  Positions bad = start;
  bad(4, 1) = std::nan("");
  EXPECT_NE(error_of([&] { solver.set_pose(bad); }).find("non-finite"), std::string::npos);
}

TEST_F(SolverState, ProgressSeesEachIterateAndCanStopTheSolve) {
  Solver solver = make_solver(mesh, pinning, options);
  std::vector<Positions> seen;
  std::vector<double> energies;
  const SolveResult r = solver.solve([&](int iteration, double energy) {
    EXPECT_EQ(iteration, static_cast<int>(seen.size()) + 1);
    seen.push_back(solver.current_positions());
    energies.push_back(energy);
    return iteration < 3;
  });
  EXPECT_EQ(r.iterations, 3);
  ASSERT_EQ(r.energy.size(), 4u);
  EXPECT_FALSE(r.converged);
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_TRUE((seen.back().array() == r.positions.array()).all()) << "the callback saw the iterate the solve returned";
  for (std::size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(energies[k], r.energy[k + 1]);
    EXPECT_NEAR(Solver(mesh, options).energy_of(seen[k]), energies[k], 1e-9 * energies[k]) << "iteration " << k + 1;
  }
  // The stopped solve is a warm start: the next solve begins where it stopped.
  const SolveResult more = solver.solve();
  EXPECT_EQ(more.iterations, 40);
  EXPECT_NEAR(more.energy.front(), r.energy.back(), 1e-9 * r.energy.back());
  EXPECT_LT(more.energy.back(), r.energy.back());
}

TEST_F(SolverState, EnergyOfIsTheReferenceEnergy) {
  Solver solver(mesh, options);
  for (Weights w : {Weights::cotangent, Weights::cotangent_clamped, Weights::uniform})
    for (Energy e : {Energy::spokes, Energy::spokes_and_rims}) {
      SolverOptions o = options;
      o.weights = w;
      o.energy = e;
      Positions pose = mesh.positions;
      pose.col(1) *= 1.3;
      pose.col(0) += 0.2 * pose.col(2);
      test::DenseArap dense(mesh, e, w);
      dense.fit_rotations(pose);
      EXPECT_NEAR(Solver(mesh, o).energy_of(pose), dense.energy(pose), 1e-10 * dense.energy(pose))
          << to_string(e) << " " << to_string(w);
    }
}

TEST(Solver, ConstraintsAreMetExactly) {
  const Mesh m = load_mesh(test::source_dir() / "assets/cactus.obj").mesh;
  const Pinning s = bend(m, 0.2, 1.9, Eigen::RowVector3d(0.8, -0.3, 0.2));
  Solver solver = make_solver(m, s);
  const SolveResult r = solver.solve();
  for (int v : s.fixed) EXPECT_EQ(r.positions.row(v), m.positions.row(v)) << v;
  for (std::size_t h = 0; h < s.handles.size(); ++h) {
    const Eigen::RowVector3d target = s.targets.row(static_cast<Eigen::Index>(h));
    EXPECT_LE((r.positions.row(s.handles[h]) - target).norm(), 1e-12 * target.norm());
  }
}

// Energy never increases and stays non-negative for non-negative weights, and for the default pair.
struct MonotoneCase {
  const char* file;  // under assets/ (or assets/external/ when external)
  bool external;
  Energy energy;
  Weights weights;
  friend std::ostream& operator<<(std::ostream& os, const MonotoneCase& c) {
    return os << c.file << " " << to_string(c.energy) << " " << to_string(c.weights);
  }
};

class Monotone : public ::testing::TestWithParam<MonotoneCase> {};

TEST_P(Monotone, EnergyDecreasesAndStaysNonNegative) {
  const MonotoneCase c = GetParam();
  std::filesystem::path path = test::source_dir() / "assets" / c.file;
  if (c.external) {
    ARAP_REQUIRE_EXTERNAL(found, c.file);
    path = found;
  }
  const Mesh m = load_mesh(path).mesh;
  const double lo = m.positions.col(1).minCoeff(), hi = m.positions.col(1).maxCoeff();
  const Pinning s = bend(m, lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo), Eigen::RowVector3d(0.25 * diagonal(m), 0, 0));
  SolverOptions o;
  o.energy = c.energy;
  o.weights = c.weights;
  o.max_iterations = 30;
  o.tolerance = 0;
  Solver solver = make_solver(m, s, o);
  const SolveResult r = solver.solve();
  ASSERT_EQ(r.energy.size(), 31u);
  for (std::size_t k = 1; k < r.energy.size(); ++k) {
    EXPECT_GE(r.energy[k], -1e-9 * r.energy[0]) << "iteration " << k;
    EXPECT_LE(r.energy[k], r.energy[k - 1] + 1e-10 * r.energy[0]) << "iteration " << k;
  }
  EXPECT_LT(r.energy.back(), 0.5 * r.energy.front());
}

INSTANTIATE_TEST_SUITE_P(Meshes, Monotone,
                         ::testing::Values(MonotoneCase{"cactus.obj", false, Energy::spokes, Weights::cotangent_clamped},
                                           MonotoneCase{"cactus.obj", false, Energy::spokes, Weights::uniform},
                                           MonotoneCase{"bar.obj", false, Energy::spokes_and_rims, Weights::uniform},
                                           MonotoneCase{"cactus.obj", false, Energy::spokes_and_rims, Weights::cotangent},
                                           MonotoneCase{"cow.off", true, Energy::spokes_and_rims, Weights::cotangent},
                                           MonotoneCase{"camel.off", true, Energy::spokes_and_rims, Weights::cotangent},
                                           MonotoneCase{"armadillo.off", true, Energy::spokes_and_rims, Weights::cotangent},
                                           MonotoneCase{"cow.off", true, Energy::spokes, Weights::cotangent_clamped}));

TEST(Solver, SpokesWithCotangentWeightsCanGoNegativeOnRealMeshes) {
  // Why spokes-and-rims is the default: the spokes energy with signed cotangents is not a sum of squares.
  ARAP_REQUIRE_EXTERNAL(path, "armadillo.off");
  const Mesh m = load_mesh(path).mesh;
  const double lo = m.positions.col(1).minCoeff(), hi = m.positions.col(1).maxCoeff();
  const Pinning s = bend(m, lo + 0.05 * (hi - lo), hi - 0.02 * (hi - lo), Eigen::RowVector3d(0.25 * diagonal(m), 0, 0));
  SolverOptions o;
  o.energy = Energy::spokes;
  o.max_iterations = 5;
  o.tolerance = 0;
  const SolveResult r = make_solver(m, s, o).solve();
  EXPECT_LT(r.energy.back(), 0.0);
}

TEST(Solver, RigidMotionOfAllConstraintsIsReproduced) {
  Mesh m = make_icosphere(2);  // small, so that the slow linear convergence from far away stays cheap
  for (int v = 0; v < m.vertex_count(); ++v) m.positions(v, 1) *= 1.0 + 0.3 * m.positions(v, 0);
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(1.1, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()).toRotationMatrix();
  const Eigen::RowVector3d shift(0.7, -1.3, 2.1);
  Pinning s;
  for (int v = 0; v < m.vertex_count(); v += 13) s.handles.push_back(v);  // spread over the mesh: not collinear
  s.targets.resize(static_cast<Eigen::Index>(s.handles.size()), 3);
  for (std::size_t h = 0; h < s.handles.size(); ++h)
    s.targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(s.handles[h]) * rot.transpose() + shift;
  // Spokes with signed cotangents is left out: its energy is indefinite, and from such a start it can
  // settle in a non-rigid pose of negative energy (on the cactus, about -0.41), which is why it is not
  // the default.
  for (auto [e, w] : {std::pair{Energy::spokes_and_rims, Weights::cotangent},
                      std::pair{Energy::spokes, Weights::cotangent_clamped}, std::pair{Energy::spokes, Weights::uniform}}) {
    SolverOptions o;
    o.energy = e;
    o.weights = w;
    o.max_iterations = 1000;
    o.tolerance = 0;  // ARAP converges linearly from this far-off start: run every iteration
    Solver solver = make_solver(m, s, o);
    const SolveResult r = solver.solve();
    const Positions expected = (m.positions * rot.transpose()).rowwise() + shift;
    EXPECT_LE((r.positions - expected).rowwise().norm().maxCoeff(), 1e-6 * diagonal(m)) << to_string(e) << " " << to_string(w);
    EXPECT_LE(std::abs(r.energy.back()), 1e-9 * r.energy.front()) << to_string(e) << " " << to_string(w);
  }
}

// A rigid motion's minimum is 0, where a relative change gives nothing to stop on. At the default tolerance
// the solve stops at its first energy in the band recorded as 0 (the stopping floor is 1e-3 tolerance of the
// rest term); a tight tolerance goes on below it, to rounding.
TEST(Solver, ARigidMotionStopsOnceItsEnergyIsIndistinguishableFromZero) {
  Mesh m = make_icosphere(2);
  for (int v = 0; v < m.vertex_count(); ++v) m.positions(v, 1) *= 1.0 + 0.3 * m.positions(v, 0);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 2) / 3.0).toRotationMatrix();
  const Eigen::RowVector3d shift(0.7, -1.3, 2.1);
  Pinning s;
  for (int v = 0; v < m.vertex_count(); ++v)
    if (m.positions(v, 1) > 0.7) s.handles.push_back(v);  // a cap: the rest follows it rigidly
  s.targets.resize(static_cast<Eigen::Index>(s.handles.size()), 3);
  for (std::size_t h = 0; h < s.handles.size(); ++h)
    s.targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(s.handles[h]) * rot.transpose() + shift;
  const Positions expected = (m.positions * rot.transpose()).rowwise() + shift;
  std::map<double, SolveResult> runs;
  for (const double tolerance : {1e-7, 1e-12}) {
    SolverOptions o;
    o.tolerance = tolerance;
    o.max_iterations = 5000;
    runs[tolerance] = make_solver(m, s, o).solve();
    ASSERT_TRUE(runs[tolerance].converged) << tolerance;
  }
  const std::vector<double>& e = runs[1e-7].energy;
  ASSERT_GT(e.size(), 3u);
  EXPECT_EQ(e.back(), 0.0);
  EXPECT_GT(e[e.size() - 2], 0.0) << "the first energy recorded as 0 ends the solve";
  EXPECT_LE((runs[1e-7].positions - expected).rowwise().norm().maxCoeff(), 2e-4 * diagonal(m));
  const SolveResult& tight = runs[1e-12];
  const auto first_zero = std::find(tight.energy.begin(), tight.energy.end(), 0.0) - tight.energy.begin();
  EXPECT_EQ(first_zero, static_cast<long>(e.size()) - 1) << "the same iterates up to there";
  EXPECT_GT(tight.iterations, first_zero + 2) << "a tight tolerance goes on below the band";
  EXPECT_LE((tight.positions - expected).rowwise().norm().maxCoeff(), 1e-6 * diagonal(m));
}

// The z -> -z mirror of each bar vertex.
std::vector<int> mirror_map(const Mesh& m) {
  std::vector<int> mirror(static_cast<std::size_t>(m.vertex_count()), -1);
  for (int a = 0; a < m.vertex_count(); ++a)
    for (int b = 0; b < m.vertex_count(); ++b)
      if (m.positions(a, 0) == m.positions(b, 0) && m.positions(a, 1) == m.positions(b, 1) &&
          m.positions(a, 2) == -m.positions(b, 2))
        mirror[static_cast<std::size_t>(a)] = b;
  return mirror;
}

TEST(Solver, BarBentSymmetricallyStaysSymmetric) {
  const Mesh m = make_bar();
  const std::vector<int> mirror = mirror_map(m);
  for (int v : mirror) ASSERT_GE(v, 0);
  const Pinning s = bend(m, 0.01, 3.99, Eigen::RowVector3d(1.5, -0.5, 0.0));  // the handle moves in the mirror plane
  for (Energy e : {Energy::spokes, Energy::spokes_and_rims}) {
    SolverOptions o;
    o.energy = e;
    const SolveResult r = make_solver(m, s, o).solve();
    double asymmetry = 0;
    for (int v = 0; v < m.vertex_count(); ++v) {
      const Eigen::RowVector3d p = r.positions.row(v), q = r.positions.row(mirror[static_cast<std::size_t>(v)]);
      asymmetry = std::max(asymmetry, (p - Eigen::RowVector3d(q.x(), q.y(), -q.z())).norm());
    }
    EXPECT_LT(asymmetry, 1e-9) << to_string(e);
    EXPECT_GT((r.positions - m.positions).rowwise().norm().maxCoeff(), 1.0) << "the bar did bend";
  }
}

TEST(Solver, WarmStartConvergesQuicklyAfterATinyMove) {
  const Mesh m = load_mesh(test::source_dir() / "assets/cactus.obj").mesh;
  Pinning s = bend(m, 0.2, 1.9, Eigen::RowVector3d(0.6, 0, 0));
  SolverOptions o;
  o.tolerance = 1e-5;
  o.max_iterations = 500;
  Solver solver = make_solver(m, s, o);
  const SolveResult first = solver.solve();
  ASSERT_TRUE(first.converged);
  s.targets.rowwise() += Eigen::RowVector3d(1e-4 * diagonal(m), 0, 0);
  solver.set_targets(s.targets);
  const SolveResult second = solver.solve();
  EXPECT_TRUE(second.converged);
  EXPECT_LE(second.iterations, 3) << "first solve took " << first.iterations;
  EXPECT_LT(second.iterations, first.iterations);
  EXPECT_EQ(solver.factorizations(), 1);
}

TEST(Solver, ConvergenceIsRelativeSoScaleDoesNotMatter) {
  // The stop test is on the relative energy change: the same bend of the cactus at a thousandth and a
  // thousand times its size takes the same iterations (energies scale with the square of the size).
  const Mesh m = load_mesh(test::source_dir() / "assets/cactus.obj").mesh;
  SolverOptions o;
  o.tolerance = 1e-4;
  o.max_iterations = 1000;
  std::vector<int> iterations;
  for (double scale : {1e-3, 1.0, 1e3}) {
    Mesh scaled = m;
    scaled.positions *= scale;
    const Pinning s = bend(scaled, 0.2 * scale, 1.9 * scale, Eigen::RowVector3d(0.8, -0.3, 0.2) * scale);
    const SolveResult r = make_solver(scaled, s, o).solve();
    EXPECT_TRUE(r.converged) << "scale " << scale;
    iterations.push_back(r.iterations);
  }
  EXPECT_GT(iterations[1], 5);
  EXPECT_NEAR(iterations[0], iterations[1], 1);
  EXPECT_NEAR(iterations[2], iterations[1], 1);
}

TEST(Solver, FactorsOnlyWhenTheConstrainedSetChanges) {
  const Mesh m = make_bar();
  const Pinning s = bend(m, 0.01, 3.99, Eigen::RowVector3d(1, 0, 0));
  Solver solver = make_solver(m, s);
  EXPECT_EQ(solver.factorizations(), 1);
  solver.set_targets(s.targets * 1.01);
  solver.solve();
  solver.set_constraints(s.fixed, s.handles);  // the same set
  EXPECT_EQ(solver.factorizations(), 1);
  std::vector<int> more = s.fixed;
  more.push_back(s.handles.back());
  std::vector<int> fewer(s.handles.begin(), s.handles.end() - 1);
  solver.set_constraints(more, fewer);  // a handle becomes fixed: same set of constrained vertices
  EXPECT_EQ(solver.factorizations(), 1);
  fewer.pop_back();
  solver.set_constraints(more, fewer);
  EXPECT_EQ(solver.factorizations(), 2);
}

TEST(Solver, ThreadsGiveTheSameResult) {
  const Mesh m = load_mesh(test::source_dir() / "assets/cactus.obj").mesh;
  const Pinning s = bend(m, 0.2, 1.9, Eigen::RowVector3d(0.8, 0, 0));
  for (Energy e : {Energy::spokes, Energy::spokes_and_rims}) {
    SolverOptions one, two;
    one.energy = two.energy = e;
    one.max_iterations = two.max_iterations = 10;
    two.threads = 2;
    const SolveResult a = make_solver(m, s, one).solve(), b = make_solver(m, s, two).solve();
    EXPECT_TRUE((a.positions.array() == b.positions.array()).all()) << to_string(e);
    EXPECT_EQ(a.energy, b.energy);
  }
}

TEST(Solver, ParallelBackSubstitutionAgreesToRounding) {
  const Mesh m = make_icosphere(5);  // 10,242 vertices: the solve runs on the parallel plan
  const Pinning s = bend(m, -0.8, 0.8, Eigen::RowVector3d(0.5, 0, 0));
  SolverOptions one, two;
  one.max_iterations = two.max_iterations = 5;
  one.tolerance = two.tolerance = 0;
  two.threads = 2;
  const SolveResult a = make_solver(m, s, one).solve(), b = make_solver(m, s, two).solve();
  EXPECT_LT((a.positions - b.positions).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(a.energy.back(), b.energy.back(), 1e-9 * a.energy.back());
}

TEST(Solver, ARigidPoseReportsAnEnergyOfZeroNotARoundingBelowIt) {
  // With every vertex fixed the pose is the rest pose; the expanded energy rounded to -7e-12 on the bar.
  const Mesh m = load_mesh(test::source_dir() / "assets/bar.obj").mesh;
  Pinning s;
  for (int v = 0; v < m.vertex_count(); ++v) s.fixed.push_back(v);
  for (const Energy e : {Energy::spokes_and_rims, Energy::spokes, Energy::smooth_rotations}) {
    SolverOptions o;
    o.energy = e;
    const SolveResult r = make_solver(m, s, o).solve();
    for (const double energy : r.energy) EXPECT_EQ(energy, 0.0) << to_string(e);
  }
}

TEST(Solver, NoConstraintsGivesTheRestPose) {
  const Mesh m = make_icosphere(2);
  Solver solver(m);
  const SolveResult r = solver.solve();
  EXPECT_TRUE((r.positions.array() == m.positions.array()).all());
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 0);
  solver.set_constraints({}, {});
  EXPECT_TRUE((solver.solve().positions.array() == m.positions.array()).all());
}

TEST(Solver, ComponentWithoutConstraintsKeepsItsRestPose) {
  const Mesh a = make_icosphere(2);
  Mesh m;
  m.positions.resize(2 * a.vertex_count(), 3);
  m.positions << a.positions, (a.positions.rowwise() + Eigen::RowVector3d(5, 0, 0));
  m.triangles.resize(2 * a.triangle_count(), 3);
  m.triangles << a.triangles, (a.triangles.array() + a.vertex_count()).matrix();
  const Pinning s = bend(a, -0.8, 0.8, Eigen::RowVector3d(0.5, 0, 0));  // constrains the first sphere only
  Solver solver = make_solver(m, s);
  const SolveResult r = solver.solve();
  EXPECT_TRUE(r.positions.allFinite());
  for (int v = a.vertex_count(); v < m.vertex_count(); ++v) EXPECT_EQ(r.positions.row(v), m.positions.row(v));
  EXPECT_GT((r.positions.topRows(a.vertex_count()) - a.positions).rowwise().norm().maxCoeff(), 0.1);
}

TEST(Solver, BadConstraintsAreClearErrors) {
  const Mesh m = make_grid(4);
  Solver solver(m);
  EXPECT_NE(error_of([&] {
              solver.set_constraints({1, 2}, {2});
            }).find("vertex 2 is both fixed and a handle"),
            std::string::npos);
  EXPECT_NE(
      error_of([&] { solver.set_constraints({25}, {}); }).find("fixed vertex 25 is out of range (the mesh has 25 vertices)"),
      std::string::npos);
  EXPECT_NE(error_of([&] { solver.set_constraints({0}, {-1}); }).find("handle vertex -1 is out of range"), std::string::npos);
  EXPECT_NE(error_of([&] { solver.set_constraints({0}, {3, 3}); }).find("vertex 3 is listed twice"), std::string::npos);
  solver.set_constraints({0}, {24});
  Positions nan_target(1, 3);
  nan_target << 0, std::nan(""), 0;
  EXPECT_NE(error_of([&] { solver.set_targets(nan_target); }).find("the target of handle vertex 24 is not finite"),
            std::string::npos);
  EXPECT_NE(error_of([&] { solver.set_targets(Positions(2, 3)); }).find("2 handle targets given for 1 handles"),
            std::string::npos);
  // The solver is still usable after the errors.
  EXPECT_TRUE(solver.solve().positions.allFinite());
  SolverOptions bad;
  bad.threads = 0;
  EXPECT_NE(error_of([&] { Solver s(m, bad); }).find("threads must be in 1..256"), std::string::npos);
}

TEST(Weights, ClosedFormsOnARightAndAnEquilateralTriangle) {
  Mesh right;
  right.positions.resize(3, 3);
  right.positions << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  right.triangles.resize(1, 3);
  right.triangles << 0, 1, 2;
  const CornerWeights w = corner_weights(right, Weights::cotangent);
  EXPECT_NEAR(w(0, 0), 0.0, 1e-15);  // opposite the hypotenuse: cot 90 = 0
  EXPECT_NEAR(w(0, 1), 0.5, 1e-15);  // cot 45 = 1, halved
  EXPECT_NEAR(w(0, 2), 0.5, 1e-15);
  Mesh eq = right;
  eq.positions << 0, 0, 0, 1, 0, 0, 0.5, std::sqrt(3.0) / 2, 0;
  const CornerWeights e = corner_weights(eq, Weights::cotangent);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(e(0, k), 0.5 / std::sqrt(3.0), 1e-15);
  Mesh obtuse = right;
  obtuse.positions << 0, 0, 0, 1, 0, 0, -2, 0.5, 0;
  EXPECT_LT(corner_weights(obtuse, Weights::cotangent)(0, 0), 0.0);
  EXPECT_EQ(corner_weights(obtuse, Weights::cotangent_clamped)(0, 0), 0.0);
  EXPECT_EQ(corner_weights(obtuse, Weights::uniform)(0, 0), 0.5);
}

TEST(Weights, NeedleAndZeroAreaTrianglesStayFiniteAndTheSolveToo) {
  Mesh m = make_grid(6);
  // A zero-area triangle: move a vertex onto the line through two neighbours; and a needle.
  m.positions.row(8) = 0.5 * (m.positions.row(7) + m.positions.row(9));
  m.positions(16, 0) += 0.999 * (m.positions(17, 0) - m.positions(16, 0));
  const CornerWeights w = corner_weights(m, Weights::cotangent);
  EXPECT_TRUE(w.allFinite());
  EXPECT_LE(w.cwiseAbs().maxCoeff(), 0.5 * max_cotangent);
  const Pinning s = bend(m, -0.9, 0.9, Eigen::RowVector3d(0.3, 0, 0.5));
  Solver solver = make_solver(m, s);
  const SolveResult r = solver.solve();
  EXPECT_TRUE(r.positions.allFinite());
  for (double e : r.energy) EXPECT_TRUE(std::isfinite(e));
}

TEST(Solver, AFailedFactorizationNamesTheComponent) {
  // A triangle whose three corners coincide has no weights: its two free corners are held by nothing.
  Mesh m = make_icosphere(1);
  const int base = m.vertex_count();
  m.positions.conservativeResize(base + 3, 3);
  for (int k = 0; k < 3; ++k) m.positions.row(base + k) = Eigen::RowVector3d(3, 3, 3);
  m.triangles.conservativeResize(m.triangle_count() + 1, 3);
  m.triangles.row(m.triangle_count() - 1) << base, base + 1, base + 2;
  Solver solver(m);
  const std::string message = error_of([&] { solver.set_constraints({0}, {base}); });
  EXPECT_NE(message.find("connected component 1 (2 free vertices, e.g. vertex 43) is not positive definite"), std::string::npos)
      << message;
  // The failed set is not taken as factored: solving says so, asking again fails again, and a set that
  // holds the loose triangle factors and solves.
  EXPECT_NE(error_of([&] { solver.solve(); }).find("could not be factored"), std::string::npos);
  EXPECT_NE(error_of([&] { solver.set_constraints({0}, {base}); }).find("not positive definite"), std::string::npos);
  solver.set_constraints({0, base + 1, base + 2}, {base});
  const SolveResult result = solver.solve();
  EXPECT_TRUE(result.positions.allFinite());
  EXPECT_NEAR((result.positions.row(base) - m.positions.row(base)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace arap
