#include "engine/editor/script.h"

#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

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
    case EventType::screenshot: return "screenshot";
    case EventType::export_pose: return "export";
    case EventType::save_constraints: return "save_constraints";
    case EventType::load_constraints: return "load_constraints";
    case EventType::open: return "open";
    case EventType::quit: return "quit";
  }
  return "?";
}

bool takes_path(EventType t) {
  return t == EventType::screenshot || t == EventType::export_pose || t == EventType::save_constraints ||
         t == EventType::load_constraints || t == EventType::open;
}

std::vector<ScriptEvent> load_script(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the script", path));
  nlohmann::json doc;
  try {
    in >> doc;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  if (!doc.is_object() || !doc.contains("events") || !doc["events"].is_array())
    throw std::runtime_error(fmt::format("{}: expected {{\"events\": [...]}}", path));
  std::vector<ScriptEvent> events;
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
      if (!e["frame"].is_number_integer() || e["frame"].get<long long>() < 0)
        throw std::runtime_error(fmt::format("{}: 'frame' must be a non-negative integer", where));
      ev.frame = e["frame"].get<int>();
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
      ev.key = key_code(k);
      if (ev.key < 0) throw std::runtime_error(fmt::format("{}: unknown key '{}' (A-Z, 0-9, escape, space)", where, k));
    } else if (ev.type == EventType::scroll) {
      ev.dy = number("dy");
    } else if (takes_path(ev.type)) {
      ev.path = text("path");
    }
    events.push_back(ev);
  }
  return events;
}

}  // namespace engine
