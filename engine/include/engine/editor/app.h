#pragma once
// `arap edit`: the window, the renderer, the Dear ImGui panel, the editor and the solver worker, and the
// replay of input scripts.
#include <algorithm>
#include <optional>
#include <string>
#include <vector>
#include <thread>

#include "arap/constraints.h"
#include "arap/mesh.h"
#include "arap/solver.h"
#include "engine/editor/script.h"
#include "engine/editor/profiler.h"
#include "engine/editor/solver_worker.h"

namespace engine {

struct EditOptions {
  std::string mesh;         // empty: the bundled cactus
  std::string constraints;  // optional constraints JSON
  std::string script;       // optional events JSON
  std::string screenshot;   // optional: once the solver is idle, write the window image and quit
  int width = 1280, height = 720;
  std::string raster = "auto";  // compute, hardware or auto (engine::choose_raster); the panel switches it
  std::string up = "y";         // the up axis (engine::parse_up_axis); the panel switches it
  bool validation = false;      // any validation message then fails the run (exit 1)
  // Headless: the same loop on an offscreen image (no window or display; input from the script only,
  // and the run ends when the script has no events left).
  bool headless = false;
  long long max_frames = 0;  // the run ends after this many frames (0: no limit)
  // When set, every frame and the solver thread's spans are recorded into it (`arap profile`), and its
  // info gets the device, the raster and the mesh.
  Profiler* profiler = nullptr;
  // In memory instead of files (`arap profile`): the mesh (over `mesh`), the constraints, the script's events.
  std::optional<arap::Mesh> mesh_value;
  std::optional<arap::Constraints> constraints_value;
  std::vector<ScriptEvent> events;
  // The recovery file (recovery.h) the session is autosaved to every two seconds while it changes, and
  // which a normal exit removes; empty: no autosave. A window started without a script offers to restore
  // one that a crash left behind; `restore` restores it without asking (its mesh, unless `mesh` is set).
  std::string recovery;
  // Optional: each settled solve's start pose and constraints go to PREFIX.off and PREFIX.json, which
  // `arap deform` replays (SolverWorker::record_settled).
  std::string record_solve;
  bool restore = false;
  // The panel's starting solver settings: solves run to the tolerance, under a large safety cap, by the
  // default method, on up to four cores, leaving one to the frame loop (and to lavapipe, which renders on
  // the CPU): on two cores a second solver thread made the frames and the settling slower (`arap profile
  // armadillo --threads 1` and 2, docs/PERFORMANCE.md). A window's solver takes the spare core while
  // nobody interacts (SolverWorker::set_settle_threads).
  arap::SolverOptions solver = [] {
    arap::SolverOptions o;
    o.max_iterations = interactive_safety_cap;
    o.threads = std::clamp(static_cast<int>(std::thread::hardware_concurrency()) - 1, 1, 4);
    return o;
  }();
};

// Runs until the window closes or the script quits; returns the process exit code. Throws
// std::runtime_error for a missing display, an unusable device or a bad script.
int run_editor(const EditOptions& options);

}  // namespace engine
