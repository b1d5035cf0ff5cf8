// `arap convert IN OUT`: read any supported format, write OBJ, OFF or PLY (by OUT's extension).
#include <fmt/format.h>

#include <iostream>

#include "arap/error.h"
#include "commands.h"

namespace arap::cli {

void add_convert(CLI::App& app) {
  struct Options {
    std::string in, out;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a mesh between formats (writes .obj, .off, .ply)");
  cmd->add_option("in", opts->in, "Input mesh (.obj, .off, .ply, .stl)")->required();
  cmd->add_option("out", opts->out, "Output mesh (.obj, .off, .ply)")->required();
  cmd->callback([opts] {
    format_from_path(opts->out);  // a bad output name fails before the input is read
    const LoadedMesh loaded = load_reporting(opts->in);
    save_mesh(opts->out, loaded.mesh);
    std::cout << fmt::format("wrote {} ({} vertices, {} triangles)\n", opts->out, loaded.mesh.vertex_count(),
                             loaded.mesh.triangle_count());
  });
}

}  // namespace arap::cli
