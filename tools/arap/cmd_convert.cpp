// `arap convert IN OUT`: read any supported format, write OBJ, OFF or PLY (by OUT's extension).
#include <fmt/format.h>

#include <iostream>

#include "arap/error.h"
#include "arap/subdivide.h"
#include "commands.h"

namespace arap::cli {

void add_convert(CLI::App& app) {
  struct Options {
    std::string in, out;
    int subdivide = 0;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert a mesh between formats (writes .obj, .off, .ply, keeping vertex and face colours)");
  cmd->add_option("in", opts->in, "Input mesh (.obj, .off, .ply, .stl)")->required();
  cmd->add_option("out", opts->out, "Output mesh (.obj, .off, .ply)")->required();
  cmd->add_option("--subdivide", opts->subdivide, "Midpoint-subdivide K times first (each: 4x the triangles)")
      ->check(CLI::Range(0, 4));
  cmd->callback([opts] {
    format_from_path(opts->out);  // a bad output name fails before the input is read
    const LoadedMesh loaded = load_reporting(opts->in);
    Mesh mesh = loaded.mesh;
    Colours colours = loaded.colours, face_colours = loaded.face_colours;
    for (int k = 0; k < opts->subdivide; ++k) mesh = subdivide_midpoint(mesh, &colours, &face_colours);
    // A conversion writes positions, triangles and colours only: a user who needs the rest is told what it was.
    const std::vector<FileExtra>& extras = loaded.report.extras;
    save_mesh(opts->out, mesh, colours, face_colours);
    std::string faces;
    if (face_colours.rows() > 0)
      faces = format_from_path(opts->out) != MeshFormat::obj
                  ? ", face colours"
                  : fmt::format(", face colours as materials in {}", material_library_for(opts->out).string());
    std::cout << fmt::format("wrote {} ({} vertices, {} triangles{}{}{})\n", opts->out, mesh.vertex_count(), mesh.triangle_count(),
                             colours.rows() > 0 ? ", vertex colours" : "", faces,
                             extras.empty() ? "" : fmt::format("; not {}'s {}", opts->in, describe_extras(extras, false)));
  });
}

}  // namespace arap::cli
