#include "engine/editor/solver_worker.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

#include "arap/constraints.h"
#include "arap/mesh_io.h"

namespace engine {

namespace {

using Clock = std::chrono::steady_clock;

bool same_options(const arap::SolverOptions& a, const arap::SolverOptions& b) {
  return a.energy == b.energy && a.weights == b.weights && a.max_iterations == b.max_iterations && a.tolerance == b.tolerance &&
         a.threads == b.threads && a.acceleration == b.acceleration && a.history == b.history && a.smoothness == b.smoothness;
}

}  // namespace

const char* to_string(SolveStop s) {
  switch (s) {
    case SolveStop::running: return "settling";
    case SolveStop::converged: return "settled";
    case SolveStop::cap: return "stopped at the safety cap";
    case SolveStop::replaced: return "replaced by newer input";
    case SolveStop::held: return "held";
    case SolveStop::error: return "failed";
  }
  return "?";
}

SolverWorker::SolverWorker(arap::Mesh rest) : rest_(std::move(rest)), frame_(RenderFrame::of(rest_.positions)) {
  thread_ = std::thread([this] { run(); });
}

SolverWorker::~SolverWorker() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void SolverWorker::post(SolveRequest request) {
  {
    std::lock_guard lock(mutex_);
    pending_ = std::move(request);
  }
  wake_.notify_one();
}

bool SolverWorker::busy() const {
  std::lock_guard lock(mutex_);
  return solving_ || pending_.has_value();
}

bool SolverWorker::wait_idle(double timeout_seconds) const {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout_seconds),
                        [this] { return !solving_ && !pending_.has_value(); });
}

void SolverWorker::publish(const arap::Positions& p, const PublishedPose& info, const arap::Solver* solver) {
  PublishedPose& slot = slots_.write_slot();
  std::vector<float> positions = std::move(slot.positions);  // reuse the slot's storage
  slot = info;
  positions.resize(static_cast<std::size_t>(p.rows()) * 3);
  frame_.write(p, positions.data());
  slot.positions = std::move(positions);
  slot.exact = p;
  if (rigidity_ && solver) {
    const Eigen::VectorXd r = solver->vertex_energies(true);
    slot.rigidity.assign(r.begin(), r.end());
  }
  slots_.publish();
}

const char* to_string(SolverSpan::Kind k) {
  static constexpr const char* names[] = {"request", "prepare", "iteration", "local step", "right-hand side", "solve",
                                          "acceleration", "publish"};
  return names[static_cast<int>(k)];
}

void SolverWorker::span(SolverSpan::Kind kind, std::uint64_t id, int iteration, Clock::time_point start, Clock::time_point end) {
  if (!spans_on_) return;
  std::lock_guard lock(span_mutex_);
  if (spans_.size() < 1000000) spans_.push_back({kind, id, iteration, start, end});
}

std::vector<SolverSpan> SolverWorker::take_spans() {
  std::lock_guard lock(span_mutex_);
  return std::exchange(spans_, {});
}

void SolverWorker::record_settled(std::filesystem::path prefix) {
  std::lock_guard lock(mutex_);
  record_ = std::move(prefix);
}

namespace {

// record_settled's files: the start pose and the constraints of a settled solve.
void write_record(const std::filesystem::path& prefix, const arap::Mesh& rest, const arap::Positions& start,
                  const SolveRequest& request) {
  try {
    arap::Mesh pose{start, rest.triangles};
    arap::save_mesh(std::filesystem::path(prefix).concat(".off"), pose);
    arap::Constraints c;
    c.fixed = request.fixed;
    for (std::size_t h = 0; h < request.handles.size(); ++h)
      c.handles.push_back({request.handles[h], request.targets.row(static_cast<Eigen::Index>(h)).transpose()});
    arap::save_constraints(std::filesystem::path(prefix).concat(".json"), c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "arap edit: could not record the settled solve: %s\n", e.what());
  }
}

}  // namespace

void SolverWorker::run() {
  std::optional<arap::Solver> solver;
  arap::SolverOptions options;  // the request's (the solver has `spare` threads more)
  int spare = 0;
  arap::Positions current = rest_.positions;
  std::filesystem::path record;
  arap::Positions start;  // the solve's start pose, while record_settled is on
  while (true) {
    SolveRequest request;
    {
      std::unique_lock lock(mutex_);
      solving_ = false;
      phase_ = 0;
      idle_.notify_all();
      wake_.wait(lock, [this] { return stop_ || pending_.has_value(); });  // sleeps: no busy loop
      if (stop_) return;
      request = std::move(*pending_);
      pending_.reset();
      solving_ = true;
      record = record_;
    }
    PublishedPose info;
    info.request_id = request.id;
    const auto t0 = Clock::now();
    const auto elapsed_ms = [&] { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
    try {
      if (!solver || !same_options(options, request.options)) {
        phase_ = 1;
        arap::SolverOptions built = request.options;
        // The spare threads, up to the cores the request leaves free, run only while nobody interacts.
        spare = std::clamp(static_cast<int>(std::thread::hardware_concurrency()) - built.threads, 0, settle_threads_.load());
        built.threads += spare;
        solver.emplace(rest_, built);  // new weights: keep the pose reached so far
        options = request.options;
        solver->set_pose(current);
      }
      if (request.reset) solver->reset();
      if (request.start_pose) solver->set_pose(*request.start_pose);
      phase_ = 2;
      solver->set_constraints(request.fixed, request.handles);
      solver->set_targets(request.targets);
      info.precompute_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      span(SolverSpan::prepare, request.id, 0, t0, Clock::now());
      if (request.hold) {
        current = request.start_pose ? *request.start_pose : solver->current_positions();
        info.final = true;
        info.converged = true;
        info.stop = SolveStop::held;
        info.solve_ms = elapsed_ms();
        if (rigidity_) solver->refit_rotations();  // to the held pose
        publish(current, info, &*solver);
        continue;
      }
      phase_ = 3;
      if (!record.empty()) start = solver->current_positions();
      // Publish the iterate at most every 8 ms while solving; stop as soon as a newer request waits.
      auto last = Clock::now();
      auto iteration_start = last;
      arap::SolveTimings before;
      // The threads to use now: the request's while the user interacts, the spare ones too otherwise.
      const auto limit_threads = [&] { solver->set_thread_limit(options.threads + (interacting_ ? 0 : spare)); };
      limit_threads();
      const arap::SolveResult r = solver->solve([&](int iteration, double energy) {
        limit_threads();
        info.energy.push_back(energy);
        info.iterations = iteration;
        if (spans_on_) {  // the iteration, and its parts in the order they run, from the running totals
          const auto now = Clock::now();
          const arap::SolveTimings t = solver->progress_timings();
          span(SolverSpan::iteration, request.id, iteration, iteration_start, now);
          auto at = iteration_start;
          const std::pair<SolverSpan::Kind, double> parts[] = {{SolverSpan::rhs, t.rhs_ms - before.rhs_ms},
                                                               {SolverSpan::solve, t.solve_ms - before.solve_ms},
                                                               {SolverSpan::accelerate, t.accelerate_ms - before.accelerate_ms},
                                                               {SolverSpan::local, t.local_ms - before.local_ms}};
          for (const auto& [kind, ms] : parts) {
            const auto until = std::min(now, at + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(ms)));
            span(kind, request.id, iteration, at, until);
            at = until;
          }
          before = t;
          iteration_start = now;
        }
        {
          std::lock_guard lock(mutex_);
          if (pending_.has_value() || stop_) return false;  // a newer request, or the worker is going away
        }
        if (Clock::now() - last > std::chrono::milliseconds(8)) {
          info.solve_ms = elapsed_ms();
          // The rate so far: while a drag replaces every request, no final pose is ever shown.
          info.last_iteration_ms = solver->progress_timings().iterations_ms() / iteration;
          const auto p0 = Clock::now();
          publish(solver->current_positions(), info, &*solver);
          last = Clock::now();
          span(SolverSpan::publish, request.id, iteration, p0, last);
          iteration_start = last;
        }
        return true;
      });
      current = r.positions;
      info.energy = r.energy;
      info.iterations = r.iterations;
      info.converged = r.converged;
      info.last_iteration_ms = r.iterations > 0 ? r.timings.iterations_ms() / r.iterations : 0.0;
      info.stop = r.converged                               ? SolveStop::converged
                  : r.iterations >= request.options.max_iterations ? SolveStop::cap
                                                                   : SolveStop::replaced;
      info.final = true;
      info.solve_ms = elapsed_ms();
      publish(current, info, &*solver);
      span(SolverSpan::request, request.id, r.iterations, t0, Clock::now());
      if (!record.empty() && r.converged) write_record(record, rest_, start, request);
    } catch (const std::exception& e) {
      info.error = e.what();
      info.final = true;
      info.stop = SolveStop::error;
      info.solve_ms = elapsed_ms();
      publish(current, info, nullptr);
    }
  }
}

}  // namespace engine
