#pragma once
// JSON documents from users (constraint files, editor scripts, the recovery file). nlohmann's parser and
// its destructor recurse once per nesting level, so a file of a million '[' overflows the stack: the text
// is checked for its depth before it is parsed.
#include <nlohmann/json.hpp>
#include <string>

#include "arap/error.h"

namespace arap {

inline constexpr int max_json_depth = 64;

// Throws arap::Error "NAME: not valid JSON: ..." or "NAME: not valid JSON: nested deeper than 64 levels (at
// byte B)".
nlohmann::json parse_json(const std::string& text, const std::string& name);

}  // namespace arap
