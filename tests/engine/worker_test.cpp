// The solver worker and its triple buffer, hammered from two threads, and the solver's own thread pool
// (built and run under ThreadSanitizer as well: arap_worker_tests_tsan).
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>

#include "arap/constraints.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "engine/editor/solver_worker.h"
#include "thread_pool.h"

namespace engine {
namespace {

TEST(TripleBuffer, ReaderNeverSeesAHalfWrittenSlot) {
  TripleBuffer<std::vector<int>> buffer;
  constexpr int rounds = 20000;
  std::thread writer([&] {
    for (int k = 1; k <= rounds; ++k) {
      std::vector<int>& slot = buffer.write_slot();
      slot.assign(257, 0);
      for (int& v : slot) v = k;
      buffer.publish();
    }
  });
  int last = 0, seen = 0;
  while (last < rounds) {
    if (!buffer.acquire()) continue;
    const std::vector<int>& slot = buffer.read_slot();
    ASSERT_EQ(slot.size(), 257u);
    for (int v : slot) ASSERT_EQ(v, slot[0]) << "a torn slot";
    ASSERT_GT(slot[0], last) << "slots arrive newest first, never an older one";
    last = slot[0];
    ++seen;
  }
  writer.join();
  EXPECT_GT(seen, 0);
}

arap::Mesh test_mesh() { return arap::make_bar(3, 12, 3, 1.0, 4.0, 1.0); }

SolveRequest bend(const arap::Mesh& m, double dx, std::uint64_t id) {
  SolveRequest r;
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (m.positions(v, 1) < 0.01) r.fixed.push_back(v);
    else if (m.positions(v, 1) > 3.99) r.handles.push_back(v);
  }
  r.targets.resize(static_cast<Eigen::Index>(r.handles.size()), 3);
  for (std::size_t h = 0; h < r.handles.size(); ++h)
    r.targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(r.handles[h]) + Eigen::RowVector3d(dx, 0, 0);
  r.options.tolerance = 1e-7;
  r.options.max_iterations = 400;
  r.id = id;
  return r;
}

TEST(SolverWorker, LatestRequestWinsAndTheFinalPoseIsItsSolution) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  SolveRequest last;
  for (int k = 1; k <= 300; ++k) {  // a drag: many targets in a row, far faster than the solver
    last = bend(m, 0.005 * k, static_cast<std::uint64_t>(k));
    worker.post(last);
    if (worker.acquire()) {
      const PublishedPose& p = worker.pose();
      ASSERT_EQ(p.positions.size(), static_cast<std::size_t>(3 * m.vertex_count()));
    }
  }
  ASSERT_TRUE(worker.wait_idle(60.0));
  EXPECT_FALSE(worker.busy());
  while (worker.acquire()) {
  }
  const PublishedPose& pose = worker.pose();
  EXPECT_EQ(pose.request_id, 300u);
  EXPECT_TRUE(pose.final);
  EXPECT_TRUE(pose.converged);
  EXPECT_TRUE(pose.error.empty()) << pose.error;
  // Handles at their targets, fixed vertices at rest (float precision, in the worker's render frame), and
  // the energy of a direct solve.
  const auto world = [&](int v) {
    const std::size_t i = static_cast<std::size_t>(3 * v);
    return worker.frame().to_world(glm::dvec3(pose.positions[i], pose.positions[i + 1], pose.positions[i + 2]));
  };
  for (std::size_t h = 0; h < last.handles.size(); ++h)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(world(last.handles[h])[k], last.targets(static_cast<Eigen::Index>(h), k), 1e-5);
  for (int v : last.fixed)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(world(v)[k], m.positions(v, k), 1e-6);
  arap::Solver direct(m, last.options);
  direct.set_constraints(last.fixed, last.handles);
  direct.set_targets(last.targets);
  const double expected = direct.solve().energy.back();
  EXPECT_NEAR(pose.energy.back(), expected, 1e-3 * expected);
}

// The newest pose the worker has published (drains the slots).
const PublishedPose& newest(SolverWorker& worker) {
  while (worker.acquire()) {
  }
  return worker.pose();
}

// Posts a solve of a million iterations and returns once it is under way (it publishes while iterating).
void start_endless_solve(SolverWorker& worker, const arap::Mesh& m) {
  SolveRequest endless = bend(m, 1.0, 1);
  endless.options.tolerance = 0;
  endless.options.max_iterations = 1000000;
  worker.post(endless);
  const auto started = std::chrono::steady_clock::now();
  while (!(worker.acquire() && worker.pose().request_id == 1)) {
    ASSERT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(30)) << "the solve never started";
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(SolverWorker, ANewerRequestCutsTheRunningSolveShort) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  start_endless_solve(worker, m);
  worker.post(bend(m, 0.3, 2));
  ASSERT_TRUE(worker.wait_idle(30.0)) << "the first solve went on";
  const PublishedPose& p = newest(worker);
  EXPECT_EQ(p.request_id, 2u);
  EXPECT_TRUE(p.converged);
}

TEST(SolverWorker, EveryPoseSaysWhyItsSolveStopped) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  worker.post(bend(m, 0.5, 1));
  ASSERT_TRUE(worker.wait_idle(60.0));
  const PublishedPose& settled = newest(worker);
  EXPECT_EQ(settled.stop, SolveStop::converged);
  EXPECT_TRUE(settled.final);
  EXPECT_GT(settled.solve_ms, 0.0);

  SolveRequest capped = bend(m, 1.0, 2);
  capped.options.tolerance = 1e-14;
  capped.options.max_iterations = 3;
  worker.post(capped);
  ASSERT_TRUE(worker.wait_idle(60.0));
  const PublishedPose& cap = newest(worker);
  EXPECT_EQ(cap.request_id, 2u);
  EXPECT_EQ(cap.stop, SolveStop::cap);
  EXPECT_EQ(cap.iterations, 3);
  EXPECT_FALSE(cap.converged);

  SolveRequest held = bend(m, 1.0, 3);
  held.hold = true;
  worker.post(held);
  ASSERT_TRUE(worker.wait_idle(60.0));
  EXPECT_EQ(newest(worker).stop, SolveStop::held);
}

TEST(SolverWorker, RecordsWhatASettledSolveStartedFromAndTheReplayRetracesIt) {
  // record_settled, for replaying the editor's solves: a settled solve writes its start pose (the pose the
  // last solve reached, not the rest pose) and its constraints; a solver started from the files takes the
  // same iterations to the same energy. A solve that stops short of the tolerance writes nothing.
  const arap::Mesh m = test_mesh();
  const auto dir = std::filesystem::temp_directory_path() / ("arap_record_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path prefix = dir / "last", off = dir / "last.off", json = dir / "last.json";
  SolverWorker worker(m);
  worker.post(bend(m, 0.5, 1));
  ASSERT_TRUE(worker.wait_idle(60.0));
  const arap::Positions first = newest(worker).exact;
  EXPECT_FALSE(std::filesystem::exists(off)) << "written before it was asked for";

  worker.record_settled(prefix);
  SolveRequest capped = bend(m, 0.7, 2);
  capped.options.tolerance = 1e-14;
  capped.options.max_iterations = 2;
  worker.post(capped);
  ASSERT_TRUE(worker.wait_idle(60.0));
  ASSERT_EQ(newest(worker).stop, SolveStop::cap);
  EXPECT_FALSE(std::filesystem::exists(off)) << "a solve that did not settle was recorded";
  const arap::Positions start = newest(worker).exact;

  const SolveRequest second = bend(m, 1.0, 3);
  worker.post(second);
  ASSERT_TRUE(worker.wait_idle(60.0));
  const PublishedPose& settled = newest(worker);
  ASSERT_EQ(settled.stop, SolveStop::converged);
  ASSERT_TRUE(std::filesystem::exists(off) && std::filesystem::exists(json));
  const arap::Mesh pose = arap::load_mesh(off).mesh;
  ASSERT_EQ(pose.vertex_count(), m.vertex_count());
  EXPECT_EQ(pose.triangles, m.triangles);
  EXPECT_GT((start - first).cwiseAbs().maxCoeff(), 1e-3) << "the capped solve should have moved the pose on";
  EXPECT_EQ(pose.positions, start) << "the start pose, exactly (round-trip digits)";
  const arap::Constraints c = arap::load_constraints(json, m.positions);
  EXPECT_EQ(c.fixed, second.fixed);
  EXPECT_EQ(c.handle_vertices(), second.handles);
  EXPECT_EQ(c.handle_positions(), second.targets);

  arap::Solver replay(m, second.options);
  replay.set_constraints(c.fixed, c.handle_vertices());
  replay.set_targets(c.handle_positions());
  replay.set_pose(pose.positions);
  const arap::SolveResult r = replay.solve();
  EXPECT_EQ(r.iterations, settled.iterations);
  EXPECT_NEAR(r.energy.front(), settled.energy.front(), 1e-12 * settled.energy.front());
  EXPECT_NEAR(r.energy.back(), settled.energy.back(), 1e-9 * settled.energy.back());
  std::filesystem::remove_all(dir);
}

TEST(SolverWorker, RecordsASpanForEachRequestAndIteration) {
  // The profiler's solver track: with spans on, a solve leaves its preparation, one span per iteration
  // (numbered 1..N, in order, not overlapping) with its parts inside it, and the request around them all.
  // Taken from this thread while the worker writes them.
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  worker.record_spans(true);
  worker.post(bend(m, 0.5, 1));
  std::vector<SolverSpan> spans;
  while (worker.busy()) {
    for (const SolverSpan& s : worker.take_spans()) spans.push_back(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(worker.wait_idle(60.0));
  for (const SolverSpan& s : worker.take_spans()) spans.push_back(s);
  const PublishedPose& pose = newest(worker);
  ASSERT_EQ(pose.stop, SolveStop::converged);
  const auto request = std::find_if(spans.begin(), spans.end(), [](const SolverSpan& s) { return s.kind == SolverSpan::request; });
  ASSERT_NE(request, spans.end());
  EXPECT_EQ(request->request_id, 1u);
  EXPECT_EQ(request->number, pose.iterations);
  int iterations = 0;
  std::chrono::steady_clock::time_point last_end{};
  const SolverSpan* iteration = nullptr;
  for (const SolverSpan& s : spans) {
    EXPECT_LE(s.start, s.end);
    EXPECT_GE(s.start, request->start);
    EXPECT_LE(s.end, request->end);
    if (s.kind == SolverSpan::iteration) {
      EXPECT_EQ(s.number, ++iterations);
      EXPECT_GE(s.start, last_end);
      last_end = s.end;
      iteration = &s;
    } else if (s.kind == SolverSpan::local || s.kind == SolverSpan::rhs || s.kind == SolverSpan::solve ||
               s.kind == SolverSpan::accelerate) {
      ASSERT_NE(iteration, nullptr);
      EXPECT_EQ(s.number, iteration->number);
      EXPECT_GE(s.start, iteration->start);
      EXPECT_LE(s.end, iteration->end);
    }
  }
  EXPECT_EQ(iterations, pose.iterations);
  EXPECT_EQ(std::count_if(spans.begin(), spans.end(), [](const SolverSpan& s) { return s.kind == SolverSpan::prepare; }), 1);
  worker.record_spans(false);
  worker.post(bend(m, 0.6, 2));
  ASSERT_TRUE(worker.wait_idle(60.0));
  EXPECT_TRUE(worker.take_spans().empty());
}

TEST(SolverWorker, IntermediatePosesAreStillSettling) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  start_endless_solve(worker, m);
  EXPECT_EQ(worker.pose().stop, SolveStop::running);
  EXPECT_FALSE(worker.pose().final);
}

TEST(SolverWorker, IntermediatePosesCarryTheIterationsRate) {
  // During a drag every request is replaced and no final pose is shown: the panel's rate comes from these.
  // Against the pose's own clock: its iterations took at most the time since the request was taken.
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  start_endless_solve(worker, m);
  const auto started = std::chrono::steady_clock::now();
  while (!(worker.acquire() && worker.pose().iterations >= 5)) {
    ASSERT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(30)) << "the solve never got going";
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const PublishedPose& p = worker.pose();
  EXPECT_FALSE(p.final);
  EXPECT_GT(p.last_iteration_ms, 0.0);
  EXPECT_LE(p.last_iteration_ms * p.iterations, p.solve_ms + 1e-9) << "iterations " << p.iterations;
  EXPECT_GT(p.last_iteration_ms * p.iterations, 0.2 * (p.solve_ms - p.precompute_ms))
      << "nearly all of a solve on the cactus is iterations (" << p.iterations << ")";
}

TEST(SolverWorker, GoingAwayStopsARunningSolve) {
  // Closing the editor or opening another mesh destroys the worker: that must not wait for the solve.
  const arap::Mesh m = test_mesh();
  auto worker = std::make_unique<SolverWorker>(m);
  start_endless_solve(*worker, m);
  const auto t0 = std::chrono::steady_clock::now();
  worker.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
}

TEST(SolverWorker, NewOptionsRebuildTheSolver) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  SolveRequest first = bend(m, 0.8, 1);
  first.options.tolerance = 1e-10;
  first.options.max_iterations = 5000;
  worker.post(first);
  ASSERT_TRUE(worker.wait_idle(60.0));
  SolveRequest second = first;
  second.id = 2;
  second.options.energy = arap::Energy::spokes;
  second.options.weights = arap::Weights::uniform;
  worker.post(second);
  ASSERT_TRUE(worker.wait_idle(60.0));
  const PublishedPose& p = newest(worker);
  ASSERT_EQ(p.request_id, 2u);
  arap::Solver direct(m, second.options);
  direct.set_constraints(second.fixed, second.handles);
  direct.set_targets(second.targets);
  const double expected = direct.solve().energy.back();
  EXPECT_NEAR(p.energy.back(), expected, 1e-6 * expected) << "the pose is the solution for the new energy and weights";
  EXPECT_NEAR(direct.energy_of(p.exact), expected, 1e-6 * expected);
}

TEST(SolverWorker, ResetStartsFromTheRestPose) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  SolveRequest first = bend(m, 0.8, 1);
  first.options.tolerance = 0;
  first.options.max_iterations = 5;
  worker.post(first);
  ASSERT_TRUE(worker.wait_idle(60.0));
  SolveRequest again = first;
  again.id = 2;
  again.reset = true;
  worker.post(again);
  ASSERT_TRUE(worker.wait_idle(60.0));
  const PublishedPose& p = newest(worker);
  ASSERT_EQ(p.request_id, 2u);
  arap::Solver fresh(m, first.options);  // five iterations from the rest pose
  fresh.set_constraints(first.fixed, first.handles);
  fresh.set_targets(first.targets);
  EXPECT_LT((p.exact - fresh.solve().positions).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SolverWorker, SleepsWhenIdle) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  worker.post(bend(m, 0.5, 1));
  ASSERT_TRUE(worker.wait_idle(60.0));
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  getrusage(RUSAGE_SELF, &after);
  const double cpu_ms =
      (after.ru_utime.tv_sec - before.ru_utime.tv_sec) * 1e3 + (after.ru_utime.tv_usec - before.ru_utime.tv_usec) / 1e3;
  EXPECT_LT(cpu_ms, 30.0) << "an idle worker must not spin";
}

TEST(SolverWorker, ABadRequestReportsAnErrorAndKeepsThePose) {
  const arap::Mesh m = test_mesh();
  SolverWorker worker(m);
  worker.post(bend(m, 0.5, 1));
  ASSERT_TRUE(worker.wait_idle(60.0));
  while (worker.acquire()) {
  }
  const std::vector<float> good = worker.pose().positions;
  SolveRequest bad = bend(m, 0.5, 2);
  bad.fixed.push_back(m.vertex_count() + 5);
  worker.post(bad);
  ASSERT_TRUE(worker.wait_idle(60.0));
  while (worker.acquire()) {
  }
  EXPECT_EQ(worker.pose().request_id, 2u);
  EXPECT_NE(worker.pose().error.find("out of range"), std::string::npos) << worker.pose().error;
  EXPECT_EQ(worker.pose().positions, good);
  worker.post(bend(m, 0.6, 3));  // and it still works afterwards
  ASSERT_TRUE(worker.wait_idle(60.0));
  while (worker.acquire()) {
  }
  EXPECT_TRUE(worker.pose().error.empty());
  EXPECT_EQ(worker.pose().request_id, 3u);
}

// An icosphere of 10,242 vertices (large enough for the parallel solve plan), its bottom fixed and its
// top dragged sideways.
struct SphereDrag {
  arap::Mesh m = arap::make_icosphere(5);
  std::vector<int> fixed, handles;
  arap::Positions targets;
  SphereDrag() {
    for (int v = 0; v < m.vertex_count(); ++v) {
      if (m.positions(v, 1) < -0.8) fixed.push_back(v);
      else if (m.positions(v, 1) > 0.9) handles.push_back(v);
    }
    targets.resize(static_cast<Eigen::Index>(handles.size()), 3);
    for (std::size_t h = 0; h < handles.size(); ++h)
      targets.row(static_cast<Eigen::Index>(h)) = m.positions.row(handles[h]) + Eigen::RowVector3d(0.4, 0.1, 0.0);
  }
};

// The parallel loops and the parallel triangular solves give the serial result up to rounding.
TEST(Solver, ThreadCountsAgree) {
  const SphereDrag d;
  const auto& [m, fixed, handles, targets] = d;
  // The parallel back-substitution merges in another order, so threads agree to rounding. Anderson keeps its
  // pairs in single precision, where a rounding difference can round an entry the other way: a part in
  // 1e8 of a step, not of the pose.
  for (const auto& [method, bound] : {std::pair{arap::Acceleration::none, 1e-10}, std::pair{arap::Acceleration::anderson, 1e-8}}) {
    arap::Positions reference;
    for (int threads : {1, 2, 3}) {
      arap::SolverOptions o;
      o.threads = threads;
      o.max_iterations = 8;
      o.tolerance = 0;
      o.acceleration = method;
      arap::Solver solver(m, o);
      solver.set_constraints(fixed, handles);
      solver.set_targets(targets);
      const arap::Positions p = solver.solve().positions;
      if (threads == 1) reference = p;
      else EXPECT_LT((p - reference).cwiseAbs().maxCoeff(), bound) << threads << " threads, " << arap::to_string(method);
    }
  }
}

// The editor lowers a solver's threads while the user interacts (Solver::set_thread_limit, from the progress
// callback): the iterates are those of the same solver at its full count, to the last bit.
TEST(Solver, AThreadLimitChangesNoIterate) {
  const SphereDrag d;
  const auto& [m, fixed, handles, targets] = d;
  arap::SolverOptions o;
  o.threads = 2;
  o.max_iterations = 12;
  o.tolerance = 0;
  std::vector<arap::SolveResult> results;
  for (bool toggle : {false, true}) {
    arap::Solver solver(m, o);
    if (toggle) solver.set_thread_limit(1);  // the factorisation too
    solver.set_constraints(fixed, handles);
    solver.set_targets(targets);
    results.push_back(solver.solve([&](int iteration, double) {
      if (toggle) solver.set_thread_limit(iteration % 2 == 0 ? 1 : 2);
      return true;
    }));
  }
  EXPECT_EQ(results[0].energy, results[1].energy);
  EXPECT_TRUE((results[0].positions.array() == results[1].positions.array()).all());
}

}  // namespace
}  // namespace engine
