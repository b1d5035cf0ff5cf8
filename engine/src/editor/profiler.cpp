#include "engine/editor/profiler.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "engine/render/heat_map.h"
#include "engine/render/offscreen.h"

namespace engine {

Percentiles percentiles(std::vector<double> values) {
  Percentiles p;
  if (values.empty()) return p;
  std::sort(values.begin(), values.end());
  const auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
    return values[std::min(values.size() - 1, k == 0 ? 0 : k - 1)];
  };
  p.p50 = rank(0.50);
  p.p95 = rank(0.95);
  p.p99 = rank(0.99);
  p.max = values.back();
  p.count = static_cast<int>(values.size());
  return p;
}

Profiler::Profiler(double keep_seconds, bool keep_spans) : keep_seconds_(keep_seconds), keep_spans_(keep_spans) {}

void Profiler::clear() {
  frames_.clear();
  spans_.clear();
  busy_ms_ = 0;
  iterations_ = 0;
}

void Profiler::add_frame(const FrameSample& s) {
  frames_.push_back(s);
  trim();
}

namespace {

void count(const SolverSpan& s, double& busy_ms, long long& iterations) {
  if (s.kind == SolverSpan::request) busy_ms += std::chrono::duration<double, std::milli>(s.end - s.start).count();
  if (s.kind == SolverSpan::iteration) ++iterations;
}

}  // namespace

void Profiler::add_spans(std::vector<SolverSpan> spans) {
  for (SolverSpan& s : spans) {
    if (keep_spans_) spans_.push_back(s);
    else count(s, busy_ms_, iterations_);
  }
  trim();
}

void Profiler::trim() {
  if (keep_seconds_ <= 0 || frames_.empty()) return;
  const auto cut = frames_.back().start - std::chrono::duration_cast<ProfileClock::duration>(std::chrono::duration<double>(keep_seconds_));
  while (!frames_.empty() && frames_.front().start < cut) frames_.pop_front();
  while (!spans_.empty() && spans_.front().end < cut) spans_.pop_front();
}

namespace {

// For each frame that posted a new request: the first later frame accepted by `answers` (searching while
// `gives_up` is false).
template <class Answers, class GivesUp>
std::vector<Latency> latencies(const std::deque<FrameSample>& frames, const Answers& answers, const GivesUp& gives_up) {
  std::vector<Latency> out;
  std::uint64_t before = frames.empty() ? 0 : frames.front().posted;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::uint64_t k = frames[f].posted;
    if (k == before) continue;
    before = k;
    for (std::size_t g = f; g < frames.size(); ++g) {
      if (gives_up(frames[g], k)) break;
      if (!answers(frames[g], k)) continue;
      const double ms = std::chrono::duration<double, std::milli>(frames[g].start - frames[f].start).count() + frames[g].frame_ms;
      out.push_back({frames[f].frame, frames[g].frame, k, ms});
      break;
    }
  }
  return out;
}

}  // namespace

std::vector<Latency> Profiler::solver_latencies() const {
  return latencies(
      frames_, [](const FrameSample& g, std::uint64_t k) { return g.shown >= k; },
      [](const FrameSample&, std::uint64_t) { return false; });
}

std::vector<Latency> Profiler::settle_latencies() const {
  return latencies(
      frames_, [](const FrameSample& g, std::uint64_t k) { return g.shown == k && g.stop == SolveStop::converged; },
      [](const FrameSample& g, std::uint64_t k) { return g.shown > k || g.posted > k; });  // replaced before it settled
}

double Profiler::solver_iterations_per_second() const {
  double busy_ms = busy_ms_;
  long long iterations = iterations_;
  for (const SolverSpan& s : spans_) count(s, busy_ms, iterations);
  return busy_ms > 0 ? 1000.0 * static_cast<double>(iterations) / busy_ms : 0.0;
}

namespace {

nlohmann::json to_json(const Percentiles& p, bool with_tail = true) {
  nlohmann::json j = {{"p50", p.p50}, {"p95", p.p95}, {"count", p.count}};
  if (with_tail) j["p99"] = p.p99, j["max"] = p.max;
  return j;
}

std::vector<double> of(const std::vector<Latency>& l) {
  std::vector<double> v;
  for (const Latency& x : l) v.push_back(x.ms);
  return v;
}

}  // namespace

double resident_mb() {
  std::ifstream statm("/proc/self/statm");
  long long size = 0, resident = 0;
  if (!(statm >> size >> resident)) return 0;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

nlohmann::json Profiler::summary() const {
  std::vector<double> frame;
  std::array<std::vector<double>, cpu_part_count> cpu;
  std::array<std::vector<double>, gpu_pass_count> gpu;
  for (const FrameSample& f : frames_) {
    frame.push_back(f.frame_ms);
    for (int k = 0; k < cpu_part_count; ++k) cpu[static_cast<std::size_t>(k)].push_back(f.cpu_ms[static_cast<std::size_t>(k)]);
    for (int k = 0; k < gpu_pass_count; ++k) gpu[static_cast<std::size_t>(k)].push_back(f.gpu_ms[static_cast<std::size_t>(k)]);
  }
  nlohmann::json j;
  j["frames"] = frames_.size();
  j["frame_ms"] = to_json(percentiles(frame));
  for (int k = 0; k < cpu_part_count; ++k) j["cpu_ms"][cpu_part_names[k]] = percentiles(cpu[static_cast<std::size_t>(k)]).p50;
  for (int k = 0; k < gpu_pass_count; ++k) j["gpu_ms"][gpu_pass_names[k]] = percentiles(gpu[static_cast<std::size_t>(k)]).p50;
  j["solver_latency_ms"] = to_json(percentiles(of(solver_latencies())), false);
  j["settle_latency_ms"] = to_json(percentiles(of(settle_latencies())), false);
  j["solver_iterations_per_second"] = solver_iterations_per_second();
  if (!frames_.empty()) {
    // Start: the first frame after the first tenth of the run (the caches, pipelines and pools are made).
    const FrameSample& start = frames_[frames_.size() / 10];
    double peak = 0;
    long peak_objects = 0;
    for (const FrameSample& f : frames_) peak = std::max(peak, f.rss_mb), peak_objects = std::max(peak_objects, f.vulkan_objects);
    j["memory"] = {{"rss_mb", {{"start", start.rss_mb}, {"peak", peak}, {"end", frames_.back().rss_mb}}},
                   {"vulkan_objects", {{"start", start.vulkan_objects}, {"peak", peak_objects}, {"end", frames_.back().vulkan_objects}}}};
  }
  return j;
}

void Profiler::write_csv(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write the CSV", path));
  out << "frame,start_ms,frame_ms";
  for (const char* p : cpu_part_names) out << ",cpu_" << p << "_ms";
  for (const char* p : gpu_pass_names) out << ",gpu_" << p << "_ms";
  out << ",posted,shown,iterations,energy,stop,rss_mb,vulkan_objects\n";
  for (const FrameSample& f : frames_) {
    out << fmt::format("{},{:.3f},{:.3f}", f.frame, ms(f.start), f.frame_ms);
    for (double v : f.cpu_ms) out << fmt::format(",{:.3f}", v);
    for (double v : f.gpu_ms) out << fmt::format(",{:.3f}", v);
    out << fmt::format(",{},{},{},{:.9g},{},{:.1f},{}\n", f.posted, f.shown, f.iterations, f.energy, to_string(f.stop),
                       f.rss_mb, f.vulkan_objects);
  }
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write the CSV", path));
}

nlohmann::json Profiler::trace() const {
  constexpr int ui = 1, gpu = 2, solver = 3;
  nlohmann::json events = nlohmann::json::array();
  const auto us = [](double ms) { return ms * 1000.0; };
  const auto slice = [&](const std::string& name, const char* cat, int tid, double start_ms, double dur_ms, nlohmann::json args = {}) {
    nlohmann::json e = {{"name", name}, {"cat", cat}, {"ph", "X"}, {"pid", 1}, {"tid", tid}, {"ts", us(start_ms)},
                        {"dur", us(std::max(dur_ms, 0.0))}};
    if (!args.is_null()) e["args"] = std::move(args);
    events.push_back(std::move(e));
  };
  for (const auto& [tid, name] : {std::pair{ui, "UI thread"}, std::pair{gpu, "GPU"}, std::pair{solver, "solver thread"}}) {
    events.push_back({{"name", "thread_name"}, {"ph", "M"}, {"pid", 1}, {"tid", tid}, {"args", {{"name", name}}}});
    events.push_back({{"name", "thread_sort_index"}, {"ph", "M"}, {"pid", 1}, {"tid", tid}, {"args", {{"sort_index", tid}}}});
  }
  events.push_back({{"name", "process_name"}, {"ph", "M"}, {"pid", 1}, {"args", {{"name", "arap"}}}});
  const double epoch_ns = std::chrono::duration<double, std::nano>(epoch_.time_since_epoch()).count();
  for (const FrameSample& f : frames_) {
    const double t0 = ms(f.start);
    slice(fmt::format("frame {}", f.frame), "frame", ui, t0, f.frame_ms,
          {{"shown_request", f.shown}, {"posted_request", f.posted}, {"iterations", f.iterations}, {"stop", to_string(f.stop)}});
    double at = t0;
    for (int k = 0; k < cpu_part_count; ++k) {
      slice(cpu_part_names[k], "cpu", ui, at, f.cpu_ms[static_cast<std::size_t>(k)]);
      at += f.cpu_ms[static_cast<std::size_t>(k)];
    }
    double total = 0;
    for (double v : f.gpu_ms) total += v;
    double g = at - total;  // uncalibrated: ending where the frame's submit and wait end
    for (int k = 0; k < gpu_pass_count; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (f.gpu_ms[i] <= 0) continue;
      const double start = f.gpu_start_ns[i] > 0 ? (f.gpu_start_ns[i] - epoch_ns) * 1e-6 : g;
      slice(gpu_pass_names[k], "gpu", gpu, start, f.gpu_ms[i], {{"calibrated", f.gpu_start_ns[i] > 0}});
      g += f.gpu_ms[i];
    }
  }
  for (const SolverSpan& s : spans_) {
    const double t0 = ms(s.start), dur = std::chrono::duration<double, std::milli>(s.end - s.start).count();
    const std::string name = s.kind == SolverSpan::request     ? fmt::format("request {}", s.request_id)
                             : s.kind == SolverSpan::iteration ? fmt::format("iteration {}", s.number)
                                                               : to_string(s.kind);
    slice(name, "solver", solver, t0, dur, {{"request", s.request_id}, {"iteration", s.number}});
  }
  // A flow arrow from each input to the frame that first shows its answer.
  int id = 0;
  std::size_t f = 0;
  for (const Latency& l : solver_latencies()) {
    while (f < frames_.size() && frames_[f].frame != l.input_frame) ++f;
    if (f == frames_.size()) break;
    std::size_t g = f;
    while (g < frames_.size() && frames_[g].frame != l.shown_frame) ++g;
    if (g == frames_.size()) break;
    ++id;
    events.push_back({{"name", "input to pose"}, {"cat", "latency"}, {"ph", "s"}, {"id", id}, {"pid", 1}, {"tid", ui},
                      {"ts", us(ms(frames_[f].start))}});
    events.push_back({{"name", "input to pose"}, {"cat", "latency"}, {"ph", "f"}, {"bp", "e"}, {"id", id}, {"pid", 1},
                      {"tid", ui}, {"ts", us(ms(frames_[g].start) + 0.5 * frames_[g].frame_ms)}});
  }
  return {{"traceEvents", events}, {"displayTimeUnit", "ms"}};
}

void Profiler::write_trace(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write the trace", path));
  out << trace().dump();
  if (!out) throw std::runtime_error(fmt::format("{}: cannot write the trace", path));
}

namespace {

struct Canvas {
  int w, h;
  std::vector<std::uint8_t> rgba;
  Canvas(int width, int height) : w(width), h(height), rgba(static_cast<std::size_t>(width) * height * 4) {
    for (std::size_t i = 0; i < rgba.size(); i += 4) rgba[i] = 24, rgba[i + 1] = 26, rgba[i + 2] = 31, rgba[i + 3] = 255;
  }
  void dot(int x, int y, std::array<std::uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    std::uint8_t* p = rgba.data() + 4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x));
    p[0] = c[0], p[1] = c[1], p[2] = c[2];
  }
  void rect(int x0, int y0, int x1, int y1, std::array<std::uint8_t, 3> c) {
    for (int y = std::min(y0, y1); y <= std::max(y0, y1); ++y)
      for (int x = std::min(x0, x1); x <= std::max(x0, x1); ++x) dot(x, y, c);
  }
  void line(double x0, double y0, double x1, double y1, std::array<std::uint8_t, 3> c, bool dashed = false) {
    const int steps = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int s = 0; s <= steps; ++s) {
      if (dashed && (s / 6) % 2 == 1) continue;
      const double t = static_cast<double>(s) / steps;
      const int x = static_cast<int>(std::lround(x0 + t * (x1 - x0))), y = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
      dot(x, y, c), dot(x, y + 1, c);
    }
  }
  void text(int x, int y, const std::string& s) { draw_text(rgba, static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h), x, y, 2, s); }
};

}  // namespace

void Profiler::write_plot(const std::string& path, int width, int height) const {
  Canvas c(width, height);
  const int left = 90, right = 20, top = 50, bottom = 70;
  const int pw = width - left - right, ph = height - top - bottom;
  const std::vector<Latency> lat = solver_latencies();
  std::vector<double> frame;
  for (const FrameSample& f : frames_) frame.push_back(f.frame_ms);
  const Percentiles fp = percentiles(frame), lp = percentiles(of(lat));
  const double top_ms = std::max({fp.p99, lp.p95, 16.7}) * 1.15;
  const std::size_t n = std::max<std::size_t>(frames_.size(), 2);
  const auto x_of = [&](double i) { return left + i * (pw - 1) / static_cast<double>(n - 1); };
  const auto y_of = [&](double v) { return top + ph - 1 - std::min(v, top_ms) * (ph - 1) / top_ms; };
  constexpr std::array<std::uint8_t, 3> pass_colour[gpu_pass_count] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  const std::size_t first_frame = frames_.empty() ? 0 : static_cast<std::size_t>(frames_.front().frame);
  for (std::size_t i = 0; i < frames_.size(); ++i) {  // the GPU passes stacked
    double at = 0;
    for (int k = 0; k < gpu_pass_count; ++k) {
      const double v = frames_[i].gpu_ms[static_cast<std::size_t>(k)];
      const int x0 = static_cast<int>(x_of(static_cast<double>(i))), x1 = static_cast<int>(x_of(static_cast<double>(i) + 1)) - 1;
      if (v > 0) c.rect(x0, static_cast<int>(y_of(at + v)), std::max(x0, x1), static_cast<int>(y_of(at)), pass_colour[k]);
      at += v;
    }
  }
  c.line(left, y_of(16.7), left + pw - 1, y_of(16.7), {230, 60, 60}, true);
  for (std::size_t i = 1; i < frames_.size(); ++i)
    c.line(x_of(static_cast<double>(i - 1)), y_of(frames_[i - 1].frame_ms), x_of(static_cast<double>(i)), y_of(frames_[i].frame_ms),
           {240, 240, 240});
  for (const Latency& l : lat) {
    const double x = x_of(static_cast<double>(static_cast<std::size_t>(l.input_frame) - first_frame));
    c.rect(static_cast<int>(x) - 2, static_cast<int>(y_of(l.ms)) - 2, static_cast<int>(x) + 2, static_cast<int>(y_of(l.ms)) + 2,
           {255, 150, 40});
  }
  c.line(left, top, left, top + ph, {160, 160, 160});
  c.line(left, top + ph, left + pw, top + ph, {160, 160, 160});
  for (int t = 0; t <= 4; ++t) {
    const double v = top_ms * t / 4;
    c.text(8, static_cast<int>(y_of(v)) - 6, fmt::format("{:.1f} ms", v));
  }
  c.text(left, top + ph + 12, fmt::format("frame {}", first_frame));
  c.text(left + pw - 140, top + ph + 12, fmt::format("frame {}", first_frame + n - 1));
  c.text(left, 12, fmt::format("frame time (white; p50 {:.1f}, p95 {:.1f} ms), solver latency (orange; p50 {:.1f} ms), 16.7 ms (red)",
                               fp.p50, fp.p95, lp.p50));
  int x = left;
  c.text(x, height - 26, "GPU:");
  x += 60;
  for (int k = 0; k < gpu_pass_count; ++k) {
    c.rect(x, height - 26, x + 14, height - 12, pass_colour[k]);
    c.text(x + 20, height - 26, gpu_pass_names[k]);
    x += 40 + 12 * static_cast<int>(std::string(gpu_pass_names[k]).size());
  }
  write_png(path, c.rgba, static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height));
}

}  // namespace engine
