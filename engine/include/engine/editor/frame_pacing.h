#pragma once
// When the windowed editor draws its next frame. A frame loop that draws without pause keeps the cores busy
// even when nothing moves, and on a CPU device (lavapipe) its frames take the cores the solver thread needs:
// an idle armadillo editor used 78% of this machine's two cores. So the editor draws at once while the user
// interacts, at a bounded share of the time while the solver settles, and a few times a second when idle
// (the panel's clocks), and otherwise waits for input (docs/ARCHITECTURE.md, the editor's frame loop).

namespace engine {

struct PacingState {
  bool input = false;          // an input event (or a script event that is due) since the last frame
  bool pointer_down = false;   // a mouse button is held: a drag or a paint stroke in progress
  double since_input_s = 1e9;  // since the last input event
  bool solver_busy = false;    // a request waits or a solve runs
  bool solver_was_busy = false;  // ... at the last frame: its last pose is waiting to be shown
  bool other_work = false;     // a mesh loading, a screenshot in flight: frames as often as they come
  double since_frame_s = 0;    // since the last frame began
  double frame_cost_s = 0;     // what the last frame took, from its start to its present
};

// While the user interacts and shortly after (ImGui's hover and the pick follow the pointer).
inline constexpr double interaction_linger_s = 0.25;
// While the solver settles without input, frames are at least this far apart, and at least
// settle_frame_factor frame costs: a frame costing 76 ms at 416k on lavapipe leaves the solver two thirds of
// the time between frames.
inline constexpr double settle_frame_min_s = 1.0 / 30.0, settle_frame_max_s = 0.5, settle_frame_factor = 3.0;
// Idle: the panel's clocks (time since input, the autosave) tick at this rate.
inline constexpr double idle_frame_s = 0.5;

// Frames at full rate: the user interacts (or a load, a screenshot, a script needs them). The solver then
// keeps to its own threads (SolverWorker::set_settle_threads).
inline bool full_rate(const PacingState& s) {
  return s.input || s.pointer_down || s.since_input_s < interaction_linger_s || s.other_work;
}

// The seconds to wait before the next frame; 0: draw it now.
inline double frame_wait(const PacingState& s) {
  if (full_rate(s)) return 0.0;
  if (s.solver_was_busy && !s.solver_busy) return 0.0;  // the settled pose, as soon as it is there
  double interval = idle_frame_s;
  if (s.solver_busy) {
    interval = settle_frame_factor * s.frame_cost_s;
    interval = interval < settle_frame_min_s ? settle_frame_min_s : interval > settle_frame_max_s ? settle_frame_max_s : interval;
  }
  return s.since_frame_s >= interval ? 0.0 : interval - s.since_frame_s;
}

}  // namespace engine
