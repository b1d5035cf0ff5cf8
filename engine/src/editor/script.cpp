#include "engine/editor/script.h"

#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <algorithm>
#include <climits>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "arap/json_text.h"

namespace engine {

namespace {

int key_code(const std::string& name) {
  if (name.size() == 1) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(name[0])));
    if (c >= 'A' && c <= 'Z') return GLFW_KEY_A + (c - 'A');
    if (c >= '0' && c <= '9') return GLFW_KEY_0 + (c - '0');
  }
  if (name == "escape" || name == "Escape") return GLFW_KEY_ESCAPE;
  if (name == "space" || name == "Space") return GLFW_KEY_SPACE;
  if (name == "tab" || name == "Tab") return GLFW_KEY_TAB;
  return -1;
}

}  // namespace

const char* to_string(EventType t) {
  switch (t) {
    case EventType::mouse_move: return "mouse_move";
    case EventType::mouse_down: return "mouse_down";
    case EventType::mouse_up: return "mouse_up";
    case EventType::key: return "key";
    case EventType::scroll: return "scroll";
    case EventType::wait_solver: return "wait_solver";
    case EventType::wait_settled: return "wait_settled";
    case EventType::screenshot: return "screenshot";
    case EventType::export_pose: return "export";
    case EventType::save_constraints: return "save_constraints";
    case EventType::load_constraints: return "load_constraints";
    case EventType::open: return "open";
    case EventType::press: return "press";
    case EventType::quit: return "quit";
  }
  return "?";
}

bool takes_path(EventType t) {
  return t == EventType::screenshot || t == EventType::export_pose || t == EventType::save_constraints ||
         t == EventType::load_constraints || t == EventType::open;
}

std::vector<ScriptEvent> load_script(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the script", path));
  return parse_script(std::string(std::istreambuf_iterator<char>(in), {}), path);
}

std::vector<ScriptEvent> parse_script(const std::string& text, const std::string& path) {
  const nlohmann::json doc = arap::parse_json(text, path);
  if (!doc.is_object() || !doc.contains("events") || !doc["events"].is_array())
    throw std::runtime_error(fmt::format("{}: expected {{\"events\": [...]}}", path));
  std::vector<ScriptEvent> events;
  int last_frame = 0;
  for (std::size_t i = 0; i < doc["events"].size(); ++i) {
    const nlohmann::json& e = doc["events"][i];
    const std::string where = fmt::format("{}: events[{}]", path, i);
    auto number = [&](const char* key) {
      if (!e.contains(key) || !e[key].is_number()) throw std::runtime_error(fmt::format("{}: needs a number '{}'", where, key));
      return e[key].get<double>();
    };
    auto text = [&](const char* key) {
      if (!e.contains(key) || !e[key].is_string()) throw std::runtime_error(fmt::format("{}: needs a string '{}'", where, key));
      return e[key].get<std::string>();
    };
    if (!e.is_object()) throw std::runtime_error(fmt::format("{}: must be an object", where));
    ScriptEvent ev;
    if (e.contains("frame")) {
      const auto& f = e["frame"];
      if (!f.is_number_integer() || (f.is_number_unsigned() ? f.get<unsigned long long>() > INT_MAX
                                                             : f.get<long long>() < 0 || f.get<long long>() > INT_MAX))
        throw std::runtime_error(fmt::format("{}: 'frame' must be an integer in 0..{}", where, INT_MAX));
      ev.frame = f.get<int>();
      if (ev.frame < last_frame)
        throw std::runtime_error(
            fmt::format("{}: frame {} comes before the frame of an earlier event ({}): frames must not go back", where,
                        ev.frame, last_frame));
      last_frame = ev.frame;
    }
    const std::string type = text("type");
    const auto* found =
        std::find_if(std::begin(event_types), std::end(event_types), [&](EventType t) { return type == to_string(t); });
    if (found == std::end(event_types)) {
      std::string known;
      for (EventType t : event_types) known += fmt::format("{}{}", known.empty() ? "" : ", ", to_string(t));
      throw std::runtime_error(fmt::format("{}: unknown event type '{}' ({})", where, type, known));
    }
    ev.type = *found;
    if (e.contains("mods")) {
      if (!e["mods"].is_array()) throw std::runtime_error(fmt::format("{}: 'mods' must be an array", where));
      for (const auto& m : e["mods"]) {
        const std::string mod = m.is_string() ? m.get<std::string>() : "";
        if (mod == "shift") ev.mods.shift = true;
        else if (mod == "ctrl") ev.mods.ctrl = true;
        else if (mod == "alt") ev.mods.alt = true;
        else throw std::runtime_error(fmt::format("{}: unknown modifier {} (shift, ctrl, alt)", where, m.dump()));
      }
    }
    if (ev.type == EventType::mouse_move) {
      ev.x = number("x");
      ev.y = number("y");
    } else if (ev.type == EventType::mouse_down || ev.type == EventType::mouse_up) {
      const std::string b = e.contains("button") ? text("button") : "left";
      if (b == "left") ev.button = MouseButton::left;
      else if (b == "right") ev.button = MouseButton::right;
      else if (b == "middle") ev.button = MouseButton::middle;
      else throw std::runtime_error(fmt::format("{}: unknown button '{}'", where, b));
    } else if (ev.type == EventType::key) {
      const std::string k = text("key");
      if (k == "+" || k == "=" || k == "-") {
        ev.key = -1;
        ev.character = static_cast<unsigned char>(k[0]);
      } else {
        ev.key = key_code(k);
        if (ev.key < 0)
          throw std::runtime_error(fmt::format("{}: unknown key '{}' (A-Z, 0-9, +, =, -, escape, space, tab)", where, k));
      }
    } else if (ev.type == EventType::scroll) {
      ev.dy = number("dy");
    } else if (takes_path(ev.type)) {
      ev.path = text("path");
      if (ev.path.empty()) throw std::runtime_error(fmt::format("{}: 'path' is empty", where));
    } else if (ev.type == EventType::press) {
      ev.label = text("label");
      if (ev.label.empty()) throw std::runtime_error(fmt::format("{}: 'label' is empty", where));
    }
    events.push_back(ev);
  }
  return events;
}

}  // namespace engine
