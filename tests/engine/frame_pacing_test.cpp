// The windowed editor's frame pacing (frame_pacing.h): frames at once while the user interacts, at a bounded
// share of the time while the solver settles, the settled pose at once, and a few a second when idle.
#include "engine/editor/frame_pacing.h"

#include <gtest/gtest.h>

namespace engine {
namespace {

PacingState idle_for(double since_frame_s) {
  PacingState s;
  s.since_input_s = 10.0;
  s.since_frame_s = since_frame_s;
  s.frame_cost_s = 0.02;
  return s;
}

TEST(FramePacing, InteractionDrawsAtOnce) {
  PacingState s = idle_for(0.0);
  EXPECT_GT(frame_wait(s), 0.0);
  s.input = true;
  EXPECT_EQ(frame_wait(s), 0.0);
  s = idle_for(0.0);
  s.pointer_down = true;  // a drag between mouse moves
  EXPECT_EQ(frame_wait(s), 0.0);
  s = idle_for(0.0);
  s.since_input_s = 0.5 * interaction_linger_s;  // the hover follows the pointer for a moment
  EXPECT_EQ(frame_wait(s), 0.0);
  s.since_input_s = 2.0 * interaction_linger_s;
  EXPECT_GT(frame_wait(s), 0.0);
  s = idle_for(0.0);
  s.other_work = true;  // a load, a screenshot, a script's next event
  EXPECT_EQ(frame_wait(s), 0.0);
}

TEST(FramePacing, IdleFramesTickTheClocks) {
  EXPECT_DOUBLE_EQ(frame_wait(idle_for(0.0)), idle_frame_s);
  EXPECT_DOUBLE_EQ(frame_wait(idle_for(0.1)), idle_frame_s - 0.1);
  EXPECT_EQ(frame_wait(idle_for(idle_frame_s)), 0.0);
}

TEST(FramePacing, SettlingFramesLeaveTheSolverMostOfTheTime) {
  PacingState s = idle_for(0.0);
  s.solver_busy = true;
  s.solver_was_busy = true;
  s.frame_cost_s = 0.076;  // armadillo.sub2 on lavapipe
  EXPECT_NEAR(frame_wait(s), settle_frame_factor * 0.076, 1e-12);
  s.since_frame_s = 0.1;
  EXPECT_NEAR(frame_wait(s), settle_frame_factor * 0.076 - 0.1, 1e-12);
  s.frame_cost_s = 0.001;  // a cheap frame: still no more than 30 a second
  s.since_frame_s = 0.0;
  EXPECT_DOUBLE_EQ(frame_wait(s), settle_frame_min_s);
  s.frame_cost_s = 2.0;  // a very slow one: the pose still moves twice a second
  EXPECT_DOUBLE_EQ(frame_wait(s), settle_frame_max_s);
  EXPECT_LT(settle_frame_max_s, idle_frame_s + 1e-12);
}

TEST(FramePacing, TheSettledPoseIsDrawnAtOnce) {
  PacingState s = idle_for(0.0);
  s.solver_was_busy = true;  // busy at the last frame, idle now: its last pose waits
  EXPECT_EQ(frame_wait(s), 0.0);
  s.solver_was_busy = false;  // and once drawn, the editor is idle
  EXPECT_GT(frame_wait(s), 0.0);
}

}  // namespace
}  // namespace engine
