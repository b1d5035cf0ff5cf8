#pragma once
// The subcommands of `arap`. Each add_* registers one on the app with its options and its action.
// Errors a user can cause are thrown as arap::Error and reported by main() with exit code 1.
#include <CLI/CLI.hpp>
#include <string>

#include "arap/mesh_io.h"

namespace arap::cli {

void add_info(CLI::App& app);
void add_convert(CLI::App& app);
void add_generate(CLI::App& app);

// Loads a mesh and prints the loader's warnings to standard error.
LoadedMesh load_reporting(const std::string& path);

}  // namespace arap::cli
