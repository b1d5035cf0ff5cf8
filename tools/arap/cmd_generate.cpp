// `arap generate KIND --out FILE`, or `arap generate all --dir DIR`: the meshes shipped under assets/.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "arap/diagnostics.h"
#include "arap/error.h"
#include "arap/generate.h"
#include "commands.h"

namespace arap::cli {

void add_generate(CLI::App& app) {
  struct Options {
    std::string kind, out, dir;
  };
  auto opts = std::make_shared<Options>();
  std::vector<std::string> kinds = generator_names();
  kinds.push_back("all");
  CLI::App* cmd = app.add_subcommand("generate", "Write a generated mesh (the bundled assets)");
  cmd->add_option("kind", opts->kind, "What to generate")->required()->check(CLI::IsMember(kinds));
  cmd->add_option("--out", opts->out, "Output file for one kind (.obj, .off, .ply)");
  cmd->add_option("--dir", opts->dir, "Output folder for 'all': writes KIND.obj for every kind");
  cmd->callback([opts] {
    auto write = [](const std::string& kind, const std::string& path) {
      const Mesh mesh = generate_by_name(kind);
      save_mesh(path, mesh);
      const MeshStats s = compute_stats(mesh);
      std::cout << fmt::format("wrote {} ({} vertices, {} triangles, {})\n", path, s.vertices, s.triangles,
                               s.closed() ? "closed" : fmt::format("{} boundary loops", s.boundary_loops));
    };
    if (opts->kind == "all") {
      if (opts->dir.empty()) throw Error("generate all needs --dir DIR");
      std::error_code ec;
      std::filesystem::create_directories(opts->dir, ec);
      if (ec) throw Error(fmt::format("{}: cannot create the folder: {}", opts->dir, ec.message()));
      for (const std::string& kind : generator_names())
        write(kind, (std::filesystem::path(opts->dir) / (kind + ".obj")).string());
    } else {
      if (opts->out.empty()) throw Error(fmt::format("generate {} needs --out FILE", opts->kind));
      write(opts->kind, opts->out);
    }
  });
}

}  // namespace arap::cli
