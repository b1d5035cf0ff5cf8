#pragma once
// Input scripts for exact, repeatable sessions (tests and demos):
//   {"events": [{"frame": N, "type": "mouse_move", "x": X, "y": Y},
//               {"type": "mouse_down" | "mouse_up", "button": "left" | "right" | "middle", "mods": ["shift", "ctrl", "alt"]},
//               {"type": "key", "key": "F", "mods": []}, {"type": "scroll", "dy": D}, {"type": "wait_solver"},
//               {"type": "screenshot", "path": P}, {"type": "export", "path": P},
//               {"type": "save_constraints", "path": P}, {"type": "quit"},
//               {"type": "open", "path": P}, {"type": "load_constraints", "path": P}]}
// An event with "frame" waits for that frame; one without follows the previous event in the same frame.
#include <string>
#include <vector>

#include "engine/editor/editor.h"

namespace engine {

struct ScriptEvent {
  int frame = -1;  // -1: right after the previous event
  std::string type;
  double x = 0, y = 0, dy = 0;
  MouseButton button = MouseButton::left;
  Mods mods;
  int key = 0;  // a GLFW key code
  std::string path;
};

// Throws std::runtime_error naming the file and the event for anything malformed.
std::vector<ScriptEvent> load_script(const std::string& path);

}  // namespace engine
