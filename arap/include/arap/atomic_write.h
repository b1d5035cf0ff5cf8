#pragma once
// Writes a whole file or nothing: a temporary file beside the target, then a rename over it.
#include <filesystem>
#include <string>

namespace arap {

void write_atomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace arap
