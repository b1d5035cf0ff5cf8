// libFuzzer target for editor scripts: each input is refused with std::runtime_error (arap::Error among
// them) or gives events whose frames never go back.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "engine/editor/script.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<engine::ScriptEvent> events;
  try {
    events = engine::parse_script(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
  } catch (const std::runtime_error&) {
    return 0;
  }
  int frame = 0;
  for (const engine::ScriptEvent& e : events) {
    if (e.frame >= 0 && e.frame < frame) std::abort();
    if (e.frame >= 0) frame = e.frame;
    if (engine::takes_path(e.type) && e.path.empty()) std::abort();
  }
  return 0;
}
