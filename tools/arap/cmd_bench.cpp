// `arap bench [MESH ...]`: the solver benchmark protocol (the one the libigl and CGAL anchors used).
// Fixed: the 5% of vertices with the lowest y; handle: the 2% with the highest y, moved by 0.25 x the
// bounding-box diagonal in +x; 100 iterations, tolerance 0; then three refactorisations with 4, 3 and 2%
// fixed (`refactor_ms`, what erasing constraints costs in the editor). Each (mesh, threads) row runs in a
// child process so that its peak memory is its own; times are medians over --repeat runs.
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "arap/subdivide.h"
#include "bench.h"
#include "commands.h"

namespace arap::cli {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string> default_meshes = {
    "cow", "camel", "armadillo", "bunny00", "refined_elephant", "armadillo.sub1", "armadillo.sub2"};

}  // namespace

// A path, or NAME[.subK] for assets/external/NAME.off subdivided K times.
Mesh resolve_mesh(const std::string& spec) { return resolve_loaded(spec).mesh; }

LoadedMesh resolve_loaded(const std::string& spec) {
  if (fs::exists(spec)) return load_reporting(spec);
  std::string name = spec;
  int levels = 0;
  if (const auto dot = name.rfind(".sub"); dot != std::string::npos) {
    levels = std::stoi(name.substr(dot + 4));
    name = name.substr(0, dot);
  }
  const fs::path path = fs::path(ARAP_SOURCE_DIR) / "assets/external" / (name + ".off");
  if (!fs::exists(path)) throw Error(fmt::format("{}: no such file, and no {} (run tools/fetch-meshes)", spec, path.string()));
  LoadedMesh loaded = load_reporting(path.string());
  for (int k = 0; k < levels; ++k) loaded.mesh = subdivide_midpoint(loaded.mesh, &loaded.colours, &loaded.face_colours);
  return loaded;
}

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

Protocol protocol(const Mesh& mesh, int fixed_percent, int handle_percent, bool flipped) {
  const int n = mesh.vertex_count();
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return mesh.positions(a, 1) < mesh.positions(b, 1); });
  if (flipped) std::reverse(order.begin(), order.end());
  const int fixed_count = std::max(1, n * fixed_percent / 100), handle_count = std::max(1, n * handle_percent / 100);
  const std::vector<int> fixed(order.begin(), order.begin() + fixed_count);
  const std::vector<int> handles(order.end() - handle_count, order.end());
  const double diagonal = (mesh.positions.colwise().maxCoeff() - mesh.positions.colwise().minCoeff()).norm();
  Positions targets(handle_count, 3);
  for (int h = 0; h < handle_count; ++h)
    targets.row(h) = mesh.positions.row(handles[static_cast<std::size_t>(h)]) + Eigen::RowVector3d(0.25 * diagonal, 0, 0);
  return {fixed, handles, targets};
}

namespace {

nlohmann::json run_row(const std::string& spec, const SolverOptions& base, int repeat) {
  const Mesh mesh = resolve_mesh(spec);
  const int n = mesh.vertex_count();
  const auto [fixed, handles, targets] = protocol(mesh);

  std::vector<double> precompute, per_iteration, local, rhs, solve, accelerate, refactor;
  double final_energy = 0;
  int iterations = 0;
  rusage usage{};
  for (int r = 0; r < repeat; ++r) {
    Solver solver(mesh, base);
    solver.set_constraints(fixed, handles);
    solver.set_targets(targets);
    const SolveResult result = solver.solve();
    const double its = std::max(1, result.iterations);
    precompute.push_back(result.timings.precompute_ms);
    local.push_back(result.timings.local_ms / its);
    rhs.push_back(result.timings.rhs_ms / its);
    solve.push_back(result.timings.solve_ms / its);
    accelerate.push_back(result.timings.accelerate_ms / its);
    per_iteration.push_back(result.timings.iterations_ms() / its);
    final_energy = result.energy.back();
    iterations = result.iterations;
    if (r + 1 < repeat) continue;
    getrusage(RUSAGE_SELF, &usage);  // the solve's peak, before the larger factors below
    // What the editor pays when constraints are erased: each set frees more vertices, so the factor grows.
    for (const int fixed_percent : {4, 3, 2}) {
      const Protocol fewer = protocol(mesh, fixed_percent);
      const auto start = std::chrono::steady_clock::now();
      solver.set_constraints(fewer.fixed, fewer.handles);
      refactor.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
  }
  return {{"mesh", spec},
          {"vertices", n},
          {"faces", mesh.triangle_count()},
          {"threads", base.threads},
          {"energy_type", to_string(base.energy)},
          {"weights", to_string(base.weights)},
          {"acceleration", to_string(base.acceleration)},
          {"iterations", iterations},
          {"repeat", repeat},
          {"precompute_ms", median(precompute)},
          {"refactor_ms", median(refactor)},
          {"ms_per_iteration", median(per_iteration)},
          {"local_ms", median(local)},
          {"rhs_ms", median(rhs)},
          {"backsubstitution_ms", median(solve)},
          {"accelerate_ms", median(accelerate)},
          {"final_energy", final_energy},
          {"peak_rss_mb", static_cast<double>(usage.ru_maxrss) / 1024.0}};
}

// The settle benchmark of one mesh: each method (none, anderson, newton, two-level, hybrid, lbfgs) runs to tolerance 1e-12 (or 5,000 iterations); E* is the
// lower final energy; per method, the iterations and milliseconds (from the solve's start, the
// factorisation excluded) until E <= E* (1 + 1e-2) and E* (1 + 1e-3). One row per method.
nlohmann::json settle_rows(const std::string& spec, const SolverOptions& base, const std::vector<std::string>& methods) {
  const Mesh mesh = resolve_mesh(spec);
  const Protocol p = protocol(mesh);
  struct Run {
    Acceleration method;
    std::vector<double> energy, ms;  // per iteration, from E_0
    SolveResult result;
  };
  std::vector<Run> runs;
  for (const std::string& name : methods) {
    Acceleration method = Acceleration::none;
    parse_acceleration(name, method);
    SolverOptions o = base;
    o.acceleration = method;
    o.tolerance = 1e-12;
    o.max_iterations = 5000;
    Solver solver(mesh, o);
    solver.set_constraints(p.fixed, p.handles);
    solver.set_targets(p.targets);
    Run run{method, {}, {0.0}, {}};
    const auto start = std::chrono::steady_clock::now();
    run.result = solver.solve([&](int, double) {
      run.ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      return true;
    });
    run.energy = run.result.energy;
    runs.push_back(std::move(run));
  }
  double e_star = std::numeric_limits<double>::infinity();
  for (const Run& r : runs) e_star = std::min(e_star, r.energy.back());
  nlohmann::json rows = nlohmann::json::array();
  for (const Run& r : runs) {
    nlohmann::json iterations, ms;
    for (const auto& [name, eps] : {std::pair{"1e-2", 1e-2}, std::pair{"1e-3", 1e-3}}) {
      const auto hit = std::find_if(r.energy.begin(), r.energy.end(), [&](double e) { return e <= e_star * (1.0 + eps); });
      const auto k = static_cast<std::size_t>(hit - r.energy.begin());
      iterations[name] = hit == r.energy.end() ? nlohmann::json() : nlohmann::json(k);
      ms[name] = hit == r.energy.end() ? nlohmann::json() : nlohmann::json(r.ms[k]);
    }
    rows.push_back({{"mesh", spec},
                    {"vertices", mesh.vertex_count()},
                    {"threads", base.threads},
                    {"energy_type", to_string(base.energy)},
                    {"weights", to_string(base.weights)},
                    {"acceleration", to_string(r.method)},
                    {"history", base.history},
                    {"coarse_nodes", base.coarse_nodes},
                    {"e_star", e_star},
                    {"final_energy", r.energy.back()},
                    {"iterations", r.result.iterations},
                    {"converged", r.result.converged},
                    {"rejected_steps", r.result.rejected_steps},
                    {"linear_solves", r.result.linear_solves},
                    {"accelerate_ms", r.result.timings.accelerate_ms},
                    {"solve_ms", r.ms.back()},
                    {"settle_iterations", iterations},
                    {"settle_ms", ms},
                    {"energy", r.energy},  // E_0, then per iteration: the convergence curve
                    {"ms", r.ms}});
  }
  return rows;
}

// Runs one row in a child process and reads its JSON back through a pipe.
nlohmann::json run_isolated(const std::string& spec, const SolverOptions& options, int repeat) {
  int fd[2];
  if (::pipe(fd) != 0) throw Error("bench: pipe failed");
  const pid_t pid = ::fork();
  if (pid < 0) throw Error("bench: fork failed");
  if (pid == 0) {
    ::close(fd[0]);
    std::string text;
    int code = 0;
    try {
      text = run_row(spec, options, repeat).dump();
    } catch (const std::exception& e) {
      text = nlohmann::json{{"error", e.what()}}.dump();
      code = 1;
    }
    for (std::size_t done = 0; done < text.size();) {
      const ssize_t w = ::write(fd[1], text.data() + done, text.size() - done);
      if (w <= 0) break;
      done += static_cast<std::size_t>(w);
    }
    ::_exit(code);
  }
  ::close(fd[1]);
  std::string text;
  char buf[4096];
  for (ssize_t r; (r = ::read(fd[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(r));
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (text.empty()) throw Error(fmt::format("bench: the run for {} died (signal or out of memory)", spec));
  const auto row = nlohmann::json::parse(text);
  if (row.contains("error")) throw Error(row["error"].get<std::string>());
  return row;
}

}  // namespace

void add_bench(CLI::App& app) {
  struct Options {
    std::vector<std::string> meshes;
    std::vector<int> threads = {1, 2};
    int repeat = 3;
    bool json = false, render = false, wireframe = false, settle = false;
    int width = 1280, height = 720, frames = 100;
    std::string raster = "both", camera;
    SolverNames names;
    SolverOptions solver;
    std::vector<std::string> methods{"none", "anderson", "newton", "two-level", "hybrid", "lbfgs"};
  };
  auto opts = std::make_shared<Options>();
  opts->solver.max_iterations = 100;
  opts->solver.tolerance = 0;
  // The protocol times iterations of the local-global map itself (the README's comparison with libigl and
  // CGAL); --accelerate times another method's, its own work included.
  opts->solver.acceleration = Acceleration::none;
  CLI::App* cmd = app.add_subcommand("bench", "Time the solver on the benchmark protocol (medians of --repeat runs)");
  cmd->add_option("meshes", opts->meshes,
                  "Mesh paths, or names in assets/external/ with an optional .subK (midpoint-subdivided K times); "
                  "default: cow camel armadillo bunny00 refined_elephant armadillo.sub1 armadillo.sub2");
  cmd->add_option("--threads", opts->threads, "Thread counts to run (each a row)")->check(CLI::Range(1, 256));
  cmd->add_option("--iterations", opts->solver.max_iterations, "Iterations per solve")->check(CLI::Range(1, 100000));
  cmd->add_option("--repeat", opts->repeat, "Runs per row; the times are medians")->check(CLI::Range(1, 1000));
  add_method_options(*cmd, opts->solver, opts->names);
  cmd->add_flag("--settle", opts->settle,
                "Iterations and ms until the energy is within 1e-2 and 1e-3 of E* (each method run to 1e-12: by default none, anderson, newton, two-level, hybrid, lbfgs), per method");
  cmd->add_option("--methods", opts->methods, "--settle: the methods to run (default none anderson newton two-level hybrid lbfgs); E* is the lowest they reach")
      ->check(CLI::IsMember(acceleration_names()));
  cmd->add_flag("--json", opts->json, "Print one JSON object {\"rows\": [...]} instead of a table");
  cmd->add_flag("--render", opts->render, "Time the renderer instead (default mesh armadillo at 1280x720): frame median and p95");
  cmd->add_option("--width", opts->width, "--render: image width")->check(CLI::Range(1, 16384));
  cmd->add_option("--height", opts->height, "--render: image height")->check(CLI::Range(1, 16384));
  cmd->add_option("--frames", opts->frames, "--render: frames to time")->check(CLI::Range(1, 100000));
  cmd->add_flag("--wireframe", opts->wireframe, "--render: draw the wireframe overlay too");
  cmd->add_option("--camera", opts->camera, "--render: \"eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG\" (as arap render; default: the box from +Z)");
  cmd->add_option("--raster", opts->raster, "--render: compute, hardware, auto (as arap render) or both (a row each)")
      ->check(CLI::IsMember({"compute", "hardware", "auto", "both"}));
  cmd->callback([opts] {
    apply_names(opts->solver, opts->names);
    if (opts->render) {
      nlohmann::json rows = nlohmann::json::array();
      for (const std::string& mesh : opts->meshes.empty() ? std::vector<std::string>{"armadillo"} : opts->meshes) {
        const std::vector<std::string> rasters =
            opts->raster == "both" ? std::vector<std::string>{"hardware", "compute"} : std::vector<std::string>{opts->raster};
        for (const nlohmann::json& row : bench_render(mesh, opts->width, opts->height, opts->frames, opts->wireframe, rasters, opts->camera)) {
          rows.push_back(row);
          if (opts->json) continue;
          std::string passes;
          for (const auto& [pass, ms] : row["gpu_ms"].items()) passes += fmt::format(", {} {:.2f}", pass, ms.get<double>());
          std::cout << fmt::format(
                           "{} ({} vertices, {} triangles) {}x{}, {} raster, on {}: frame {:.2f} ms median, {:.2f} ms p95; GPU "
                           "ms (medians){}\n",
                           mesh, row["vertices"].get<int>(), row["triangles"].get<int>(), opts->width, opts->height,
                           row["raster"].get<std::string>(), row["device"].get<std::string>(),
                           row["frame_ms"]["p50"].get<double>(), row["frame_ms"]["p95"].get<double>(), passes)
                    << std::flush;
        }
      }
      if (opts->json) std::cout << nlohmann::json{{"rows", rows}}.dump(2) << '\n';
      return;
    }
    const std::vector<std::string> meshes = opts->meshes.empty() ? default_meshes : opts->meshes;
    nlohmann::json rows = nlohmann::json::array();
    if (opts->settle) {
      if (!opts->json)
        std::cout << fmt::format("{:<18} {:>8} {:>3} {:>9} {:>14} {:>10} {:>10} {:>10} {:>10} {:>9}\n", "mesh", "vertices", "thr",
                                 "method", "E*", "its 1e-2", "its 1e-3", "ms 1e-2", "ms 1e-3", "rejected");
      const auto cell = [](const nlohmann::json& v, const char* format) {
        return v.is_null() ? std::string("-") : fmt::format(fmt::runtime(format), v.get<double>());
      };
      for (const std::string& mesh : meshes)
        for (int threads : opts->threads) {
          SolverOptions o = opts->solver;
          o.threads = threads;
          for (const nlohmann::json& row : settle_rows(mesh, o, opts->methods)) {
            rows.push_back(row);
            if (opts->json) continue;
            std::cout << fmt::format("{:<18} {:>8} {:>3} {:>9} {:>14.8g} {:>10} {:>10} {:>10} {:>10} {:>9}\n", mesh,
                                     row["vertices"].get<int>(), threads, row["acceleration"].get<std::string>(),
                                     row["e_star"].get<double>(), cell(row["settle_iterations"]["1e-2"], "{:.0f}"),
                                     cell(row["settle_iterations"]["1e-3"], "{:.0f}"), cell(row["settle_ms"]["1e-2"], "{:.1f}"),
                                     cell(row["settle_ms"]["1e-3"], "{:.1f}"), row["rejected_steps"].get<int>())
                      << std::flush;
          }
        }
      if (opts->json) std::cout << nlohmann::json{{"rows", rows}}.dump(2) << '\n';
      return;
    }
    if (!opts->json)
      std::cout << fmt::format("{:<18} {:>8} {:>3} {:>12} {:>11} {:>10} {:>8} {:>8} {:>8} {:>8} {:>14} {:>8}\n", "mesh",
                               "vertices", "thr", "precompute", "refactor", "ms/iter", "local", "rhs", "solve", "accel",
                               "final energy", "peak MB");
    for (const std::string& mesh : meshes)
      for (int threads : opts->threads) {
        SolverOptions o = opts->solver;
        o.threads = threads;
        const nlohmann::json row = run_isolated(mesh, o, opts->repeat);
        rows.push_back(row);
        if (!opts->json)
          std::cout << fmt::format("{:<18} {:>8} {:>3} {:>9.1f} ms {:>8.1f} ms {:>10.3f} {:>8.3f} {:>8.3f} {:>8.3f} {:>8.3f} {:>14.6g} {:>8.0f}\n",
                                   mesh, row["vertices"].get<int>(), threads, row["precompute_ms"].get<double>(),
                                   row["refactor_ms"].get<double>(), row["ms_per_iteration"].get<double>(), row["local_ms"].get<double>(),
                                   row["rhs_ms"].get<double>(), row["backsubstitution_ms"].get<double>(),
                                   row["accelerate_ms"].get<double>(), row["final_energy"].get<double>(),
                                   row["peak_rss_mb"].get<double>())
                    << std::flush;
      }
    if (opts->json)
      std::cout << nlohmann::json{{"rows", rows},
                                  {"energy_type", to_string(opts->solver.energy)},
                                  {"weights", to_string(opts->solver.weights)}}
                       .dump(2)
                << '\n';
  });
}

}  // namespace arap::cli
