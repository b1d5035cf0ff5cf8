// `arap edit [MESH]`: the interactive editor (a window; under xvfb-run without a display).
#include <cstdlib>

#include "commands.h"
#include "engine/editor/app.h"

namespace arap::cli {

int run_editor_reporting(const engine::EditOptions& options) {
  try {
    return engine::run_editor(options);
  } catch (const arap::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(e.what());
  }
}

void add_edit(CLI::App& app) {
  struct Options {
    engine::EditOptions edit;
    SolverNames names;
  };
  auto all = std::make_shared<Options>();
  engine::EditOptions* opts = &all->edit;
  CLI::App* cmd = app.add_subcommand("edit", "Paint constraints and drag handles in a window (the editor)");
  cmd->add_option("mesh", opts->mesh, "Mesh file (.obj, .off, .ply, .stl); default: the bundled cactus");
  cmd->add_option("--constraints", opts->constraints, "Constraints JSON to start from");
  cmd->add_option("--script", opts->script, "Replay input events from a JSON script (fixed window size)");
  cmd->add_option("--width", opts->width, "Window width")->check(CLI::Range(64, 8192));
  cmd->add_option("--height", opts->height, "Window height")->check(CLI::Range(64, 8192));
  cmd->add_option("--screenshot", opts->screenshot, "Once the solver is idle, write the window image (.png) and quit");
  add_raster_option(*cmd, opts->raster);
  cmd->add_flag("--validation", opts->validation, "Vulkan validation layers on; any message fails the run");
  add_solver_options(*cmd, opts->solver, all->names);
  cmd->callback([all] {
    apply_names(all->edit.solver, all->names);
    engine::EditOptions o = all->edit;
    o.validation = o.validation || std::getenv("ARAP_VALIDATION") != nullptr;
    if (run_editor_reporting(o) != 0) throw Error("the editor reported Vulkan validation messages");
  });
}

}  // namespace arap::cli
