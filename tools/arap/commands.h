#pragma once
// The subcommands of `arap`. Each add_* registers one on the app with its options and its action.
// Errors a user can cause are thrown as arap::Error and reported by main() with exit code 1.
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "arap/mesh_io.h"
#include "arap/solver.h"

namespace engine {
struct EditOptions;
struct Camera;
}

namespace arap::cli {

void add_info(CLI::App& app);
void add_convert(CLI::App& app);
void add_generate(CLI::App& app);
void add_deform(CLI::App& app);
void add_bench(CLI::App& app);
void add_render(CLI::App& app);
void add_edit(CLI::App& app);
void add_profile(CLI::App& app);

// engine::run_editor, with its std::exceptions turned into arap::Error (exit 1); returns its exit code.
int run_editor_reporting(const engine::EditOptions& options);

// The solver flags given by name; apply_names() turns them into the options.
struct SolverNames {
  std::string energy, weights, acceleration;
};
// The method: --energy, --weights, --accelerate, --history (deform, edit and bench).
void add_method_options(CLI::App& cmd, SolverOptions& options, SolverNames& names);
// The names of arap::accelerations, for --accelerate and --methods.
std::vector<std::string> acceleration_names();
// The method and the stopping rule and threads: --iterations, --tolerance, --threads too (deform and edit).
void add_solver_options(CLI::App& cmd, SolverOptions& options, SolverNames& names);
void apply_names(SolverOptions& options, const SolverNames& names);
// The path of frame k of `frames` (deform's --out, render's --positions and --out): the last run of '#' in the
// file name, replaced with k zero-padded to the run's length (or to the digits of `frames`, if more), as in
// Blender's output paths; the pattern itself when its name has no '#'.
std::string frame_path(const std::string& pattern, int k, int frames);
// The report of one solve: the keys `arap deform --report` documents.
nlohmann::json solve_report(const Mesh& mesh, const SolverOptions& options, const SolveResult& result);

// A finite number >= 0 (positive: > 0). CLI11's NonNegativeNumber lets NaN through and prints its range with
// DBL_MAX written out in full, 300 digits.
inline CLI::Validator finite_number(bool positive) {
  return CLI::Validator(
      [positive](std::string& text) -> std::string {
        double x = 0;
        if (!CLI::detail::lexical_cast(text, x) || !std::isfinite(x)) return "must be a finite number (got " + text + ")";
        if (positive ? x <= 0 : x < 0) return std::string(positive ? "must be > 0" : "must be >= 0") + " (got " + text + ")";
        return {};
      },
      positive ? "NUMBER > 0" : "NUMBER >= 0");
}

// --raster compute|hardware|auto (engine::choose_raster says what auto picks).
void add_raster_option(CLI::App& cmd, std::string& raster);
// --up AXIS (engine::parse_up_axis), checked as it is parsed.
void add_up_option(CLI::App& cmd, std::string& up);
// The camera of --camera TEXT for a mesh (engine::camera_for_box over its box, with --up's basis; empty
// text: the default), a bad TEXT reported as --camera's error.
engine::Camera camera_option(const std::string& text, const Mesh& mesh, const std::string& up = "y");
// The same for a box (render --frames: the box of every frame).
engine::Camera camera_option(const std::string& text, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                             const std::string& up = "y");

// Loads a mesh and prints the loader's warnings to standard error.
LoadedMesh load_reporting(const std::string& path);
// The positions of `pose_path`, a posed copy of `mesh` (read from `mesh_path`): an error names both files when
// the vertex counts differ (deform --initial, render --positions, info --pose).
Positions load_pose_reporting(const std::string& pose_path, const Mesh& mesh, const std::string& mesh_path);

}  // namespace arap::cli
