#pragma once
// Writes a whole file or nothing: a temporary file beside the target, flushed to the disk (fsync), then a
// rename over it. A failure (a full disk, a read-only folder) leaves the old file and no temporary one.
#include <filesystem>
#include <string>

namespace arap {

void write_atomically(const std::filesystem::path& path, const std::string& bytes);

// Fails, naming the path, when write_atomically could not create a file there: its folder is missing, is
// not a folder, or is not writable. The commands check their outputs before a long run, not after it.
void require_writable(const std::filesystem::path& path);

}  // namespace arap
