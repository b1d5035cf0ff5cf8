#pragma once
// The solver on its own thread. The UI posts what it wants (constraints, targets, options) to a
// latest-wins mailbox and never waits; the worker owns arap::Solver, rebuilds it when the options change,
// refactors only when the constraint set changes, iterates warm-started, stops early when a newer request
// arrives, publishes every iteration's positions through a triple buffer, and sleeps once converged.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "arap/solver.h"
#include "engine/editor/position_slots.h"
#include "engine/render/render_frame.h"

namespace engine {

struct SolveRequest {
  std::vector<int> fixed, handles;            // the constraint set (refactors when it differs from the last one)
  arap::Positions targets;                    // one row per handle
  arap::SolverOptions options;                // a change rebuilds the solver (new weights and factor)
  bool reset = false;                         // start from the rest pose
  std::optional<arap::Positions> start_pose;  // start from this pose (undo restores an exact pose)
  bool hold = false;                          // publish the start pose as it is, without iterating
  std::uint64_t id = 0;                       // echoed in the published pose
};

// Why a solve is over (or that it is not yet), for the panel and the exit summary.
enum class SolveStop {
  running,    // iterating; this is an intermediate pose
  converged,  // the relative energy change met the tolerance: the pose is settled
  cap,        // the safety cap of iterations was reached before the tolerance
  replaced,   // a newer request arrived and this solve was cut short
  held,       // the request asked for its start pose to be shown as it is
  error,      // the factorization or the solve failed; the positions are the last good ones
};
const char* to_string(SolveStop s);

// The editor's solves run to the tolerance; this cap only guards against a solve that never meets it.
inline constexpr int interactive_safety_cap = 20000;

struct PublishedPose {
  std::vector<float> positions;  // 3 per vertex, ready for the GPU (in SolverWorker::frame())
  arap::Positions exact;         // the same in double precision (export, undo)
  std::uint64_t request_id = 0;
  int iterations = 0;          // of the current solve so far
  bool converged = false;      // the last iteration met the tolerance (or the pose was held)
  bool final = false;          // the solve of this request is over (converged, out of iterations, or replaced)
  SolveStop stop = SolveStop::running;
  double solve_ms = 0;         // from the worker taking the request to this pose
  std::vector<double> energy;  // E_0 ... of the current solve
  double last_iteration_ms = 0;  // the mean of this solve's iterations so far, acceleration included
  double precompute_ms = 0;
  std::string error;  // a failed factorization or solve: the message, positions unchanged
  std::vector<double> rigidity;  // per vertex, E_i / A_i (Solver::vertex_energies), while the heat map is on
};

// What the worker thread did, for the profiler's trace: a request from taking it to its last pose, its
// preparation (solver, factor), each iteration with its parts (from the solver's running timings, laid
// out in order within the iteration), and each publication.
struct SolverSpan {
  enum Kind { request, prepare, iteration, local, rhs, solve, accelerate, publish } kind = request;
  std::uint64_t request_id = 0;
  int number = 0;  // the iteration (a request: its iteration count)
  std::chrono::steady_clock::time_point start, end;
};
const char* to_string(SolverSpan::Kind k);

class SolverWorker {
 public:
  explicit SolverWorker(arap::Mesh rest);
  ~SolverWorker();
  SolverWorker(const SolverWorker&) = delete;
  SolverWorker& operator=(const SolverWorker&) = delete;

  // The frame of the published float positions (RenderFrame::of the rest mesh, as the renderer's).
  const RenderFrame& frame() const { return frame_; }
  // Replaces any request not yet taken (latest wins); never blocks on a solve.
  void post(SolveRequest request);
  // The newest published pose, if one arrived since the last call.
  bool acquire() { return slots_.acquire(); }
  const PublishedPose& pose() const { return slots_.read_slot(); }
  // True while a request waits or a solve runs.
  bool busy() const;
  // What the worker is doing now, for the panel: "idle", "building the solver", "factoring", "iterating".
  const char* phase() const { return phase_names[phase_.load()]; }
  // Whether published poses carry each vertex's rigidity (the heat map; it costs a pass over the triangles).
  void set_rigidity(bool on) { rigidity_ = on; }
  // Solvers built from now on get up to `extra` threads more than their requests ask for (as many as the
  // cores leave), which they use only while set_interacting(false): a window's frames, paced while nobody
  // interacts (frame_pacing.h), then leave the cores to the solver; at full rate they would contend with it.
  void set_settle_threads(int extra) { settle_threads_ = std::max(extra, 0); }
  void set_interacting(bool on) { interacting_ = on; }
  // For tests and scripts: blocks until the worker is idle with nothing pending (or the timeout passes).
  bool wait_idle(double timeout_seconds) const;
  // While on, the worker records SolverSpans; take_spans() hands over those recorded so far.
  void record_spans(bool on) { spans_on_ = on; }
  std::vector<SolverSpan> take_spans();
  // With a prefix, each solve that settles writes what it started from: PREFIX.off, its start pose (the
  // rest mesh's triangles), and PREFIX.json, its constraints, so that `arap deform MESH --constraints
  // PREFIX.json --initial PREFIX.off` replays it (the solve after a drag, in docs/PERFORMANCE.md). Written
  // after the settled pose is published, so the editor's settle time does not include it; an empty prefix
  // stops it. A write that fails is reported on stderr and the solve stands.
  void record_settled(std::filesystem::path prefix);

 private:
  void run();
  void publish(const arap::Positions& p, const PublishedPose& info, const arap::Solver* solver);

  arap::Mesh rest_;
  RenderFrame frame_;
  mutable std::mutex mutex_;
  mutable std::condition_variable wake_, idle_;
  std::optional<SolveRequest> pending_;
  std::filesystem::path record_;  // record_settled's prefix (under mutex_)
  bool solving_ = false, stop_ = false;
  TripleBuffer<PublishedPose> slots_;
  static constexpr const char* phase_names[4] = {"idle", "building the solver", "factoring", "iterating"};
  std::atomic<int> phase_{0};
  std::atomic<bool> rigidity_{false};
  std::atomic<int> settle_threads_{0};
  std::atomic<bool> interacting_{true};
  std::atomic<bool> spans_on_{false};
  std::mutex span_mutex_;
  std::vector<SolverSpan> spans_;
  void span(SolverSpan::Kind kind, std::uint64_t id, int iteration, std::chrono::steady_clock::time_point start,
            std::chrono::steady_clock::time_point end);
  std::thread thread_;
};

}  // namespace engine
