#pragma once
// Frame-time profiling of the editor's own loop (`arap profile`, and the profiler panel, key P): one
// sample per frame (the CPU parts, the GPU passes, the request whose pose the frame showed) and the solver
// thread's spans, and what is made of them: the summary with the solver and settle latencies, a CSV row
// per frame, a Chrome trace (Perfetto's UI and chrome://tracing open it) and a plot.
#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/editor/solver_worker.h"

namespace engine {

inline constexpr int cpu_part_count = 5, gpu_pass_count = 5;
// events (window and script input), update (the editor: poses in, requests out), imgui (the panel),
// record (command recording, the mapped uploads included), submit (submit, the wait for the frame's fence,
// present).
inline constexpr const char* cpu_part_names[cpu_part_count] = {"events", "update", "imgui", "record", "submit"};
// The renderer's timestamps (PassTimes): shade is the compute raster's shading or the hardware draw.
inline constexpr const char* gpu_pass_names[gpu_pass_count] = {"normals", "raster", "shade", "pick", "panel"};

using ProfileClock = std::chrono::steady_clock;

struct FrameSample {
  long long frame = 0;
  ProfileClock::time_point start;  // the frame's first step (its input)
  double frame_ms = 0;             // from this frame's start to the next one's
  std::array<double, cpu_part_count> cpu_ms{};
  // The GPU passes of the last frame that finished in this frame's slot (the timestamps lag by the
  // frames in flight; offscreen, each frame finishes before the next).
  std::array<double, gpu_pass_count> gpu_ms{};
  // Where the device clock is calibrated (VK_EXT_calibrated_timestamps): each pass's start on
  // steady_clock, in ns since its epoch (CLOCK_MONOTONIC); 0 where unknown.
  std::array<double, gpu_pass_count> gpu_start_ns{};
  std::uint64_t posted = 0;  // the newest request posted once this frame's input was handled
  std::uint64_t shown = 0;   // the request whose pose this frame drew (0: none yet)
  int iterations = 0;        // of that pose's solve so far
  double energy = 0;
  SolveStop stop = SolveStop::running;
  double rss_mb = 0;          // the process's resident memory at the frame's start (/proc/self/statm)
  long vulkan_objects = 0;    // vk::live_objects() then
};

// The process's resident set size in MB (Linux), 0 where unknown.
double resident_mb();

struct Percentiles {
  double p50 = 0, p95 = 0, p99 = 0, max = 0;
  int count = 0;
};
// Nearest-rank percentiles; all zero for no values.
Percentiles percentiles(std::vector<double> values);

// From the frame whose input posted a request to the first frame that showed a pose for it (or a newer
// one), or that showed it settled: from the input frame's start to the end of the showing frame.
struct Latency {
  long long input_frame = 0, shown_frame = 0;
  std::uint64_t request = 0;
  double ms = 0;
};

class Profiler {
 public:
  // Keeps the most recent `keep_seconds` of frames and spans (0: everything, for `arap profile`). Without
  // `keep_spans` the solver's spans are only counted (busy time, iterations): they are what the trace needs,
  // some 10 KB a frame while the solver runs, which a long run without a trace should not hold.
  explicit Profiler(double keep_seconds = 0, bool keep_spans = true);
  ProfileClock::time_point epoch() const { return epoch_; }
  void add_frame(const FrameSample& s);
  void add_spans(std::vector<SolverSpan> spans);
  const std::deque<FrameSample>& frames() const { return frames_; }
  const std::deque<SolverSpan>& spans() const { return spans_; }
  void clear();
  nlohmann::json info;  // what the run was: device, raster, mesh (the app fills it)

  std::vector<Latency> solver_latencies() const;
  std::vector<Latency> settle_latencies() const;
  // Iterations over the time the worker was solving (its request spans), or 0 without spans.
  double solver_iterations_per_second() const;
  // frames, frame_ms, cpu_ms, gpu_ms, solver_latency_ms, settle_latency_ms, solver_iterations_per_second
  // (the caller adds device, mesh and the rest).
  nlohmann::json summary() const;
  // One row per frame: frame, start_ms, frame_ms, the parts, the passes, posted, shown, iterations, energy, stop.
  void write_csv(const std::string& path) const;
  // Chrome trace events: the UI thread's frames and parts, the GPU passes on their own track (at their
  // calibrated start, or else back to back, ending at the end of their frame's submit), the solver thread's
  // requests, iterations and their parts, and a flow arrow from each input to the frame that first shows
  // its answer.
  nlohmann::json trace() const;
  void write_trace(const std::string& path) const;
  // Frame time (CPU) with the GPU passes stacked under it, and the solver latency, against the frame
  // index, with the 16.7 ms line: an RGBA image written as PNG.
  void write_plot(const std::string& path, int width = 1200, int height = 600) const;

 private:
  double ms(ProfileClock::time_point t) const { return std::chrono::duration<double, std::milli>(t - epoch_).count(); }
  void trim();
  ProfileClock::time_point epoch_ = ProfileClock::now();
  double keep_seconds_;
  bool keep_spans_;
  double busy_ms_ = 0;           // the requests' time and
  long long iterations_ = 0;     // the iterations, of the spans not kept
  std::deque<FrameSample> frames_;
  std::deque<SolverSpan> spans_;
};

}  // namespace engine
