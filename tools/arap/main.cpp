// `arap`: one executable, one subcommand per use. Exit codes: 0 success, 1 an error in the input (a bad
// file, a bad constraint), 2 a usage error (an unknown flag, a bad value).
#include <fmt/format.h>

#include <iostream>

#include "arap/error.h"
#include "commands.h"

namespace arap::cli {

LoadedMesh load_reporting(const std::string& path) {
  LoadedMesh loaded = load_mesh(path);
  for (const std::string& w : loaded.report.warnings) std::cerr << "arap: warning: " << w << '\n';
  return loaded;
}

Positions load_pose_reporting(const std::string& pose_path, const Mesh& mesh, const std::string& mesh_path) {
  const LoadedMesh posed = load_reporting(pose_path);
  if (posed.mesh.vertex_count() != mesh.vertex_count())
    throw Error(fmt::format("{}: has {} vertices but {} has {}", pose_path, posed.mesh.vertex_count(), mesh_path, mesh.vertex_count()));
  return posed.mesh.positions;
}

}  // namespace arap::cli

int main(int argc, char** argv) {
  CLI::App app{"arap: as-rigid-as-possible mesh deformation (Sorkine & Alexa 2007)", "arap"};
  app.require_subcommand(1, 1);
  app.set_version_flag("--version", "arap 0.1");
  arap::cli::add_info(app);
  arap::cli::add_convert(app);
  arap::cli::add_generate(app);
  arap::cli::add_deform(app);
  arap::cli::add_bench(app);
  arap::cli::add_render(app);
  arap::cli::add_edit(app);
  arap::cli::add_profile(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const arap::Error& e) {
    std::cerr << "arap: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "arap: internal error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
