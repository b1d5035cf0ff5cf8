#pragma once
// Helpers shared by the test suites: temporary files, the source tree, the real meshes.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace arap::test {

inline std::filesystem::path source_dir() { return ARAP_SOURCE_DIR; }

// A folder of this process's own, removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("arap-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("arap-test-" + std::to_string(::getpid())), ec);
    });
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_file(const std::string& name, const std::string& bytes) {
  const auto path = scratch_dir() / name;
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A real mesh from assets/external/ (tools/fetch-meshes). Missing: the test fails under CI, else skips.
#define ARAP_REQUIRE_EXTERNAL(path_var, file)                                                        \
  const std::filesystem::path path_var = ::arap::test::source_dir() / "assets/external" / (file);    \
  if (!std::filesystem::exists(path_var)) {                                                          \
    if (std::getenv("CI") != nullptr) FAIL() << path_var << " is missing: run tools/fetch-meshes";   \
    GTEST_SKIP() << path_var << " is missing: run tools/fetch-meshes";                               \
  }

}  // namespace arap::test
