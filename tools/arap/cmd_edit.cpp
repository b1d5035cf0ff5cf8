// `arap edit [MESH]`: the interactive editor (a window; under xvfb-run without a display).
#include <cstdlib>

#include "arap/atomic_write.h"
#include "commands.h"
#include "engine/editor/app.h"
#include "engine/editor/recovery.h"
#include "engine/render/offscreen.h"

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
    bool no_autosave = false;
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
  add_up_option(*cmd, opts->up);
  cmd->add_flag("--validation", opts->validation, "Vulkan validation layers on; any message fails the run");
  cmd->add_option("--recovery", opts->recovery,
                  "The recovery file the session is autosaved to every 2 s (removed at a normal exit); default: "
                  "$ARAP_RECOVERY or ~/.local/state/arap/recovery.json");
  cmd->add_flag("--no-autosave", all->no_autosave, "Do not autosave the session");
  cmd->add_flag("--restore", opts->restore,
                "Restore the session a crash left in the recovery file (its mesh, constraints, pose and solver "
                "settings) without asking");
  cmd->add_option("--record-solve", opts->record_solve,
                  "After each solve that settles, write its start pose to PREFIX.off and its constraints to "
                  "PREFIX.json (replay: arap deform MESH --constraints PREFIX.json --initial PREFIX.off)")
      ->type_name("PREFIX");
  add_solver_options(*cmd, opts->solver, all->names);
  cmd->callback([all] {
    apply_names(all->edit.solver, all->names);
    engine::EditOptions o = all->edit;
    if (all->no_autosave) {
      if (o.restore) throw Error("--restore and --no-autosave exclude each other");
      o.recovery.clear();
    } else if (o.recovery.empty()) {
      o.recovery = engine::default_recovery_path().string();
    }
    o.validation = o.validation || std::getenv("ARAP_VALIDATION") != nullptr;
    if (!o.screenshot.empty()) {  // before the window opens, not after the solve
      engine::require_png_name(o.screenshot);
      require_writable(o.screenshot);
    }
    if (run_editor_reporting(o) != 0) throw Error("the editor reported Vulkan validation messages");
  });
}

}  // namespace arap::cli
