#include "arap/json_text.h"

#include <fmt/format.h>

#include <string_view>

namespace arap {

nlohmann::json parse_json(const std::string& text, const std::string& name) {
  int depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;  // an escaped character, '"' included
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_json_depth)
        throw Error(fmt::format("{}: not valid JSON: nested deeper than {} levels (at byte {})", name, max_json_depth, i));
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // Without nlohmann's "[json.exception.parse_error.101] " prefix: the rest names the line and column.
    std::string_view what = e.what();
    if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string_view::npos)
      what.remove_prefix(what.find("] ") + 2);
    throw Error(fmt::format("{}: not valid JSON: {}", name, what));
  }
}

}  // namespace arap
