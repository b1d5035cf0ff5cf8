// `arap deform MESH --constraints C.json ...`: one ARAP solve from the rest pose, the posed mesh and a report.
#include <fmt/format.h>

#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "arap/atomic_write.h"
#include "arap/constraints.h"
#include "arap/solver.h"
#include "commands.h"

namespace arap::cli {

void add_method_options(CLI::App& cmd, SolverOptions& o, SolverNames& names) {
  cmd.add_option("--energy", names.energy,
                 "spokes, spokes-and-rims (default) or smooth-rotations (spokes plus the rotations' smoothness, Levi & "
                 "Gotsman 2014)")
      ->check(CLI::IsMember({"spokes", "spokes-and-rims", "smooth-rotations"}));
  cmd.add_option("--smoothness", o.smoothness,
                 fmt::format("smooth-rotations: alpha, the weight of the sum over edges ij of w_ij |R_i - R_j|^2, per unit of rest area "
                             "(default {})",
                             o.smoothness))
      ->check(finite_number(false));
  cmd.add_option("--weights", names.weights, "cotangent, cotangent-clamped or uniform")
      ->check(CLI::IsMember({"cotangent", "cotangent-clamped", "uniform"}));
  cmd.add_option("--accelerate", names.acceleration,
                 fmt::format("none, anderson, newton, two-level, hybrid or lbfgs (default {}): plain local-global iterations, "
                             "Anderson-accelerated ones, Newton steps in a trust region (the exact Hessian, CG preconditioned by "
                             "the global step), Anderson over local-global steps that each follow a coarse Newton correction "
                             "(linear blend skinning), Anderson until it creeps, then Newton, or L-BFGS with the global step as its initial "
                             "inverse Hessian and a line search",
                             to_string(o.acceleration)))
      ->check(CLI::IsMember(acceleration_names()));
  cmd.add_option("--history", o.history, "Anderson: the steps it extrapolates from; L-BFGS: the secant pairs it keeps")->check(CLI::Range(1, 50));
  cmd.add_option("--coarse-nodes", o.coarse_nodes, fmt::format("two-level: the coarse space's nodes (default {}; at most one per 8 vertices)", o.coarse_nodes))
      ->check(CLI::Range(1, 1024));
}

std::vector<std::string> acceleration_names() {
  std::vector<std::string> names;
  for (Acceleration a : accelerations) names.emplace_back(to_string(a));
  return names;
}

void add_solver_options(CLI::App& cmd, SolverOptions& o, SolverNames& names) {
  cmd.add_option("--iterations", o.max_iterations, "Maximum local-global iterations")->check(CLI::Range(0, 1000000));
  cmd.add_option("--tolerance", o.tolerance, "Stop when |E_{k-1} - E_k| / E_k falls below this (0: run every iteration)")
      ->check(finite_number(false));
  add_method_options(cmd, o, names);
  cmd.add_option("--threads", o.threads, "Threads for the local step and right-hand side")->check(CLI::Range(1, 256));
}

void apply_names(SolverOptions& o, const SolverNames& names) {
  if (!names.energy.empty()) parse_energy(names.energy, o.energy);
  if (!names.weights.empty()) parse_weights(names.weights, o.weights);
  if (!names.acceleration.empty()) parse_acceleration(names.acceleration, o.acceleration);
}

nlohmann::json solve_report(const Mesh& mesh, const SolverOptions& o, const SolveResult& r) {
  // The whole iteration, the acceleration's own work included.
  const double per_iteration = r.iterations > 0 ? r.timings.iterations_ms() / r.iterations : 0.0;
  return {{"vertices", mesh.vertex_count()},
          {"faces", mesh.triangle_count()},
          {"energy_type", to_string(o.energy)},
          {"weights", to_string(o.weights)},
          {"threads", o.threads},
          {"acceleration", to_string(o.acceleration)},
          {"history", o.history},
          {"coarse_nodes", o.coarse_nodes},
          {"smoothness", o.smoothness},
          {"iterations", r.iterations},
          {"rejected_steps", r.rejected_steps},
          {"linear_solves", r.linear_solves},
          {"converged", r.converged},
          {"tolerance", o.tolerance},
          {"energy", r.energy},
          {"precompute_ms", r.timings.precompute_ms},
          {"solve_ms", r.timings.total_ms},
          {"ms_per_iteration", per_iteration},
          {"local_ms", r.timings.local_ms},
          {"rhs_ms", r.timings.rhs_ms},
          {"backsubstitution_ms", r.timings.solve_ms},
          {"accelerate_ms", r.timings.accelerate_ms}};
}

std::string frame_path(const std::string& pattern, int k, int frames) {
  const std::size_t name = pattern.find_last_of('/') == std::string::npos ? 0 : pattern.find_last_of('/') + 1;
  const std::size_t last = pattern.find_last_of('#');
  if (last == std::string::npos || last < name) return pattern;
  std::size_t first = last;
  while (first > name && pattern[first - 1] == '#') --first;
  const std::size_t width = std::max(last - first + 1, fmt::format("{}", frames).size());
  return pattern.substr(0, first) + fmt::format("{:0{}}", k, width) + pattern.substr(last + 1);
}

void add_deform(CLI::App& app) {
  struct Options {
    std::string mesh, constraints, out, report, initial;
    int frames = 1;
    SolverNames names;
    SolverOptions solver;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("deform", "Deform a mesh as rigidly as possible to meet constraints");
  cmd->add_option("mesh", opts->mesh, "Rest mesh (.obj, .off, .ply, .stl)")->required();
  cmd->add_option("--constraints", opts->constraints,
                  "JSON: {\"fixed\": [i, ...], \"handles\": [{\"vertex\": i, \"position\": [x, y, z]}, ..., {\"vertices\": [i, ...], "
                  "\"translate\": [x, y, z], \"rotate\": {\"axis\": [x, y, z], \"degrees\": d}}, ...]}")
      ->required();
  add_solver_options(*cmd, opts->solver, opts->names);
  cmd->add_option("--out", opts->out,
                  "Write the posed mesh (.obj, .off, .ply); with --frames, a run of '#' in the name is the frame's number");
  cmd->add_option("--report", opts->report, "Write a JSON report (energies, iterations, timings; with --frames, one per frame)");
  cmd->add_option("--initial", opts->initial,
                  "Start from this pose (a mesh file with the same vertex count) instead of the rest pose");
  cmd->add_option("--frames", opts->frames,
                  "Solve N poses on the way from the rest pose to the constraints, each from the one before (a rigid group "
                  "turns and moves in N equal steps, any other handle along its straight line): an animation, and the way "
                  "to a large turn")
      ->check(CLI::Range(1, 100000));
  cmd->callback([opts] {
    if (opts->frames > 1 && !opts->out.empty() && frame_path(opts->out, 1, opts->frames) == opts->out)
      throw CLI::ValidationError("--out", "with --frames, the name needs a run of '#' for the frame's number (pose-###.obj)");
    const std::string first_out = opts->out.empty() ? std::string() : frame_path(opts->out, 1, opts->frames);
    if (!first_out.empty()) format_from_path(first_out);
    for (const std::string& out : {first_out, opts->report})
      if (!out.empty()) require_writable(out);  // before the solve, not after it
    apply_names(opts->solver, opts->names);
    const LoadedMesh loaded = load_reporting(opts->mesh);
    const Constraints c = load_constraints(opts->constraints, loaded.mesh.positions);
    Solver solver(loaded.mesh, opts->solver);
    if (!opts->initial.empty()) {
      solver.set_pose(load_pose_reporting(opts->initial, loaded.mesh, opts->mesh));
    }
    try {
      solver.set_constraints(c.fixed, c.handle_vertices());
      solver.set_targets(c.handle_positions());  // the farthest targets are checked before the first solve
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {}", opts->constraints, e.what()));
    }
    nlohmann::json reports = nlohmann::json::array();
    for (int k = 1; k <= opts->frames; ++k) {
      const double t = static_cast<double>(k) / opts->frames;
      solver.set_targets(c.handle_positions_at(t, loaded.mesh.positions));
      auto last = std::chrono::steady_clock::now();
      const SolveResult r = solver.solve([&](int iteration, double energy) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last > std::chrono::seconds(1)) {
          std::cerr << fmt::format("arap: iteration {}, energy {:.6g}\n", iteration, energy);
          last = now;
        }
        return true;
      });
      // Every frame's timings carry the one factorisation: it is printed with the first.
      std::cout << fmt::format("{}{} iterations ({}), energy {:.6g} -> {:.6g}{}, solve {:.1f} ms\n",
                               opts->frames > 1 ? fmt::format("frame {} of {}: ", k, opts->frames) : "", r.iterations,
                               r.converged ? "converged" : "not converged", r.energy.front(), r.energy.back(),
                               k > 1 ? "" : fmt::format(", {} / {}, precompute {:.1f} ms", to_string(opts->solver.energy),
                                                        to_string(opts->solver.weights), r.timings.precompute_ms),
                               r.timings.total_ms);
      if (!opts->out.empty()) {
        const std::string out = frame_path(opts->out, k, opts->frames);
        const PoseWritten written = save_pose(out, loaded.mesh, r.positions, loaded.source.get());
        std::cout << fmt::format("wrote {}{}\n", out, pose_written_note(written, loaded.source.get(), out));
      }
      reports.push_back(solve_report(loaded.mesh, opts->solver, r));
      if (opts->frames > 1) reports.back()["frame"] = k;
    }
    if (!opts->report.empty()) {
      write_atomically(opts->report, (opts->frames > 1 ? nlohmann::json{{"frames", reports}} : reports[0]).dump(2) + "\n");
      std::cout << fmt::format("wrote {}\n", opts->report);
    }
  });
}

}  // namespace arap::cli
