// The profiler's arithmetic on made-up frames, where every latency is known by construction.
#include "engine/editor/profiler.h"

#include <gtest/gtest.h>

namespace {

using engine::FrameSample;
using engine::SolveStop;

// Frames 10 ms apart, each 10 ms long: frame i starts at 10 i ms.
struct Frames {
  engine::Profiler profiler;
  void add(long long frame, std::uint64_t posted, std::uint64_t shown, SolveStop stop) {
    FrameSample s;
    s.frame = frame;
    s.start = profiler.epoch() + std::chrono::milliseconds(10 * frame);
    s.frame_ms = 10;
    s.posted = posted;
    s.shown = shown;
    s.stop = stop;
    profiler.add_frame(s);
  }
};

TEST(Profiler, PercentilesAreNearestRank) {
  const engine::Percentiles p = engine::percentiles({5, 1, 4, 2, 3, 6, 7, 8, 9, 10});
  EXPECT_EQ(p.p50, 5);   // ceil(0.5 * 10) = 5th smallest
  EXPECT_EQ(p.p95, 10);  // ceil(9.5) = 10th
  EXPECT_EQ(p.p99, 10);
  EXPECT_EQ(p.max, 10);
  EXPECT_EQ(p.count, 10);
  EXPECT_EQ(engine::percentiles({}).count, 0);
  EXPECT_EQ(engine::percentiles({3.0}).p50, 3.0);
}

TEST(Profiler, LatenciesRunFromTheInputFrameToTheEndOfTheShowingFrame) {
  Frames f;
  f.add(0, 0, 0, SolveStop::running);
  f.add(1, 1, 0, SolveStop::running);     // request 1 posted
  f.add(2, 1, 0, SolveStop::running);
  f.add(3, 1, 1, SolveStop::running);     // request 1 first shown (settling): 1 -> 3 is 30 ms
  f.add(4, 1, 1, SolveStop::converged);   // and settled: 40 ms
  f.add(5, 2, 1, SolveStop::converged);   // request 2 posted
  f.add(6, 3, 1, SolveStop::converged);   // request 3 posted before 2 is shown
  f.add(7, 3, 3, SolveStop::running);     // 3 is shown: it answers 2 (20 + 10 = 30 ms) and 3 (20 ms); 2 never settles
  f.add(8, 3, 3, SolveStop::running);
  f.add(9, 3, 3, SolveStop::converged);   // 3 settled: 40 ms
  f.add(10, 4, 3, SolveStop::converged);  // request 4 is never shown
  const std::vector<engine::Latency> solver = f.profiler.solver_latencies();
  ASSERT_EQ(solver.size(), 3u);
  EXPECT_EQ(solver[0].request, 1u);
  EXPECT_EQ(solver[0].shown_frame, 3);
  EXPECT_DOUBLE_EQ(solver[0].ms, 30.0);
  EXPECT_EQ(solver[1].request, 2u);
  EXPECT_EQ(solver[1].shown_frame, 7);
  EXPECT_DOUBLE_EQ(solver[1].ms, 30.0);
  EXPECT_EQ(solver[2].request, 3u);
  EXPECT_DOUBLE_EQ(solver[2].ms, 20.0);
  const std::vector<engine::Latency> settle = f.profiler.settle_latencies();
  ASSERT_EQ(settle.size(), 2u);
  EXPECT_EQ(settle[0].request, 1u);
  EXPECT_DOUBLE_EQ(settle[0].ms, 40.0);
  EXPECT_EQ(settle[1].request, 3u);
  EXPECT_DOUBLE_EQ(settle[1].ms, 40.0);
  const nlohmann::json s = f.profiler.summary();
  EXPECT_EQ(s["frames"], 11);
  EXPECT_EQ(s["solver_latency_ms"]["count"], 3);
  EXPECT_DOUBLE_EQ(s["solver_latency_ms"]["p50"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(s["settle_latency_ms"]["p95"].get<double>(), 40.0);
}

std::vector<engine::SolverSpan> two_requests(engine::ProfileClock::time_point t0) {
  std::vector<engine::SolverSpan> spans;
  spans.push_back({engine::SolverSpan::request, 1, 3, t0, t0 + std::chrono::milliseconds(20)});
  for (int i = 1; i <= 3; ++i)
    spans.push_back({engine::SolverSpan::iteration, 1, i, t0 + std::chrono::milliseconds(5 * i), t0 + std::chrono::milliseconds(5 * i + 5)});
  spans.push_back({engine::SolverSpan::request, 2, 1, t0 + std::chrono::milliseconds(100), t0 + std::chrono::milliseconds(110)});
  spans.push_back({engine::SolverSpan::iteration, 2, 1, t0 + std::chrono::milliseconds(100), t0 + std::chrono::milliseconds(110)});
  return spans;
}

TEST(Profiler, IterationsPerSecondCountTheWorkersIterationsOverItsBusyTime) {
  engine::Profiler p;
  p.add_spans(two_requests(p.epoch()));
  EXPECT_EQ(p.spans().size(), 6u);
  EXPECT_NEAR(p.solver_iterations_per_second(), 4 / 0.030, 1e-6);  // 4 iterations in 30 ms of requests, not 110 ms
}

// A long run without a trace (the soak) must not grow by the solver's spans, yet count them the same.
TEST(Profiler, WithoutSpansKeptItCountsThemAndHoldsNone) {
  engine::Profiler p(0, false);
  const auto spans = two_requests(p.epoch());
  p.add_spans({spans.begin(), spans.begin() + 4});
  p.add_spans({spans.begin() + 4, spans.end()});
  EXPECT_TRUE(p.spans().empty());
  EXPECT_NEAR(p.solver_iterations_per_second(), 4 / 0.030, 1e-6);
  p.clear();
  EXPECT_EQ(p.solver_iterations_per_second(), 0.0);
}

TEST(Profiler, KeepsOnlyTheLastSecondsWhenAsked) {
  engine::Profiler p(0.05);  // 50 ms
  for (int i = 0; i < 20; ++i) {
    FrameSample s;
    s.frame = i;
    s.start = p.epoch() + std::chrono::milliseconds(10 * i);
    p.add_frame(s);
  }
  ASSERT_FALSE(p.frames().empty());
  EXPECT_EQ(p.frames().back().frame, 19);
  EXPECT_EQ(p.frames().front().frame, 14);  // 140 ms and later, within 50 ms of 190 ms
}

}  // namespace
