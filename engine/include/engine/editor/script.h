#pragma once
// Input scripts for exact, repeatable sessions (tests and demos):
//   {"events": [{"frame": N, "type": "mouse_move", "x": X, "y": Y},
//               {"type": "mouse_down" | "mouse_up", "button": "left" | "right" | "middle", "mods": ["shift", "ctrl", "alt"]},
//               {"type": "key", "key": "F" | "+" | "-" | ..., "mods": []}, {"type": "scroll", "dy": D},
//               {"type": "wait_solver"}, {"type": "wait_settled"},
//               {"type": "screenshot", "path": P}, {"type": "export", "path": P},
//               {"type": "save_constraints", "path": P}, {"type": "quit"},
//               {"type": "open", "path": P}, {"type": "load_constraints", "path": P},
//               {"type": "press", "label": L}]}
// An event with "frame" waits for that frame; one without follows the previous event in the same frame.
// press clicks the panel's button labelled L in the next frame drawn (the next events wait for it); a
// script that presses a button the panel does not show there fails.
// wait_solver blocks the frame loop until the solver is idle (exact, for tests); wait_settled holds the
// script while the frames go on being drawn, as a user's would be (up to 600 s either way).
#include <string>
#include <vector>

#include "engine/editor/editor.h"

namespace engine {

enum class EventType {
  mouse_move,
  mouse_down,
  mouse_up,
  key,
  scroll,
  wait_solver,
  wait_settled,
  screenshot,
  export_pose,
  save_constraints,
  load_constraints,
  open,
  press,
  quit,
};
inline constexpr EventType event_types[] = {
    EventType::mouse_move,  EventType::mouse_down,       EventType::mouse_up,         EventType::key,
    EventType::scroll,      EventType::wait_solver,      EventType::wait_settled,     EventType::screenshot,
    EventType::export_pose, EventType::save_constraints, EventType::load_constraints, EventType::open,
    EventType::press,       EventType::quit};
// The name a script uses ("export" for export_pose).
const char* to_string(EventType t);
// Events that carry a "path".
bool takes_path(EventType t);

struct ScriptEvent {
  int frame = -1;  // -1: right after the previous event
  EventType type = EventType::quit;
  double x = 0, y = 0, dy = 0;
  MouseButton button = MouseButton::left;
  Mods mods;
  int key = 0;  // a GLFW key code, or -1 for a character
  unsigned int character = 0;  // "+", "=" and "-": typed characters (Editor::character), whatever the layout
  std::string path;
  std::string label;  // press: the button's label
};

// Throws std::runtime_error naming the file and the event for anything malformed.
std::vector<ScriptEvent> load_script(const std::string& path);
// The same for a script held in memory; `name` stands for the file in messages.
std::vector<ScriptEvent> parse_script(const std::string& text, const std::string& name);

}  // namespace engine
