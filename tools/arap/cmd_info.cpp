// `arap info MESH [--pose POSED] [--json]`: counts, topology and geometry of a mesh file; how a pose bends it.
#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <unordered_set>
#include <optional>
#include <nlohmann/json.hpp>

#include "arap/diagnostics.h"
#include "commands.h"

namespace arap::cli {

namespace {

struct InfoOptions {
  std::string mesh;
  std::string pose;
  bool json = false;
};

nlohmann::json extras_json(const std::vector<FileExtra>& extras) {
  nlohmann::json j = nlohmann::json::array();
  for (const FileExtra& e : extras) j.push_back({{"what", e.what}, {"count", e.count}});
  return j;
}

// How many different colours the vertices have, at 8 bits a channel (a scan's thousands, or one grey); 0 for none.
std::size_t distinct_colours(const Colours& colours) {
  std::unordered_set<std::uint32_t> seen;
  for (Eigen::Index v = 0; v < colours.rows(); ++v) {
    std::uint32_t key = 0;
    for (int k = 0; k < 3; ++k) key = key << 8 | static_cast<std::uint32_t>(std::lround(colours(v, k) * 255.0f));
    seen.insert(key);
  }
  return seen.size();
}

// The triangles the texture covers: those with texture coordinates.
Eigen::Index textured_triangles(const LoadedMesh& loaded) {
  return (loaded.corner_uvs.col(0).array() == loaded.corner_uvs.col(0).array()).count();  // NaN is not itself
}

nlohmann::json to_json(const std::string& path, const LoadedMesh& loaded, const MeshStats& s) {
  const LoadReport& report = loaded.report;
  auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  return {{"file", path},
          {"vertices", s.vertices},
          {"triangles", s.triangles},
          {"faces_read", report.faces_read},
          {"edges", s.edges},
          {"components", s.components},
          {"boundary_edges", s.boundary_edges},
          {"boundary_loops", s.boundary_loops},
          {"closed", s.closed()},
          {"manifold", s.manifold()},
          {"non_manifold_edges", s.non_manifold_edges},
          {"non_manifold_vertices", s.non_manifold_vertices},
          {"inconsistently_oriented_edges", s.inconsistent_edges},
          {"unreferenced_vertices", s.unreferenced_vertices},
          {"degenerate_dropped", report.degenerate_dropped},
          {"welded_vertices", report.welded_vertices},
          {"euler_characteristic", s.euler_characteristic},
          {"bbox_min", vec(s.bbox_min)},
          {"bbox_max", vec(s.bbox_max)},
          {"bbox_diagonal", (s.bbox_max - s.bbox_min).norm()},
          {"mean_edge_length", s.mean_edge_length},
          {"distinct_vertex_colours", distinct_colours(loaded.colours)},
          {"distinct_face_colours", distinct_colours(loaded.face_colours)},
          {"texture", loaded.texture == nullptr ? nlohmann::json(nullptr)
                                                : nlohmann::json{{"path", loaded.texture->path},
                                                                 {"width", loaded.texture->width},
                                                                 {"height", loaded.texture->height},
                                                                 {"textured_triangles", textured_triangles(loaded)}}},
          {"extras", extras_json(report.extras)}};
}

void print_text(const std::string& path, const LoadedMesh& loaded, const MeshStats& s) {
  const LoadReport& report = loaded.report;
  auto v3 = [](const Eigen::Vector3d& v) { return fmt::format("({:.6g}, {:.6g}, {:.6g})", v.x(), v.y(), v.z()); };
  std::cout << fmt::format("mesh                {}\n", path)
            << fmt::format("vertices            {} ({} unreferenced)\n", s.vertices, s.unreferenced_vertices)
            << fmt::format("triangles           {} ({} degenerate dropped, from {} faces)\n", s.triangles,
                           report.degenerate_dropped, report.faces_read)
            << fmt::format("edges               {}\n", s.edges) << fmt::format("components          {}\n", s.components)
            << fmt::format("boundary loops      {} ({} edges){}\n", s.boundary_loops, s.boundary_edges,
                           s.closed() ? ", closed" : "")
            << fmt::format("non-manifold        {} edges, {} vertices\n", s.non_manifold_edges, s.non_manifold_vertices)
            << fmt::format("misoriented edges   {}\n", s.inconsistent_edges)
            << fmt::format("euler               {}\n", s.euler_characteristic)
            << fmt::format("bounding box        {} to {} (diagonal {:.6g})\n", v3(s.bbox_min), v3(s.bbox_max),
                           (s.bbox_max - s.bbox_min).norm())
            << fmt::format("mean edge length    {:.6g}\n", s.mean_edge_length);
  if (report.welded_vertices > 0) std::cout << fmt::format("welded corners      {}\n", report.welded_vertices);
  std::cout << fmt::format("vertex colours      {}\n", loaded.colours.rows() == 0 ? std::string("none")
                                                    : fmt::format("{} distinct", distinct_colours(loaded.colours)))
            << fmt::format("face colours        {}\n", loaded.face_colours.rows() == 0
                                                    ? std::string("none")
                                                    : fmt::format("{} distinct", distinct_colours(loaded.face_colours)))
            << fmt::format("texture             {}\n", loaded.texture == nullptr
                                                    ? std::string("none")
                                                    : fmt::format("{} ({}x{}), on {} of the triangles", loaded.texture->path,
                                                                  loaded.texture->width, loaded.texture->height,
                                                                  textured_triangles(loaded)));
  // What an export in the file's own format keeps and one in another format drops.
  std::cout << fmt::format("also holds          {}\n", report.extras.empty() ? "nothing else" : describe_extras(report.extras, true));
}

nlohmann::json to_json(const BendStats& b) {
  nlohmann::json bent = nlohmann::json::array();
  for (const BentEdges& e : b.bent) bent.push_back({{"degrees", e.degrees}, {"edges", e.edges}, {"length", e.length}});
  return {{"interior_edges", b.interior_edges}, {"degenerate_edges", b.degenerate_edges}, {"bent_edges", bent}};
}

void print_text(const BendStats& b) {
  for (const BentEdges& e : b.bent)
    std::cout << fmt::format("bent > {:<3g} degrees   {} edges ({:.3f}% of {}), length {:.6g}\n", e.degrees, e.edges,
                             b.interior_edges > 0 ? 100.0 * static_cast<double>(e.edges) / static_cast<double>(b.interior_edges) : 0.0,
                             b.interior_edges, e.length);
  if (b.degenerate_edges > 0) std::cout << fmt::format("bend not measured   {} edges (a triangle of zero area)\n", b.degenerate_edges);
}

}  // namespace

void add_info(CLI::App& app) {
  auto opts = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Print counts, topology and geometry of a mesh");
  cmd->add_option("mesh", opts->mesh, "Mesh file (.obj, .off, .ply, .stl)")->required();
  cmd->add_option("--pose", opts->pose,
                  "A posed copy of the mesh (the same vertices, e.g. arap deform's --out): count the edges whose dihedral angle "
                  "it changed by more than 5, 10, 20 and 40 degrees, and their length (a fold keeps its angle on a finer mesh, a "
                  "smooth bend does not)");
  cmd->add_flag("--json", opts->json, "Print one JSON object instead of a table");
  cmd->callback([opts] {
    const LoadedMesh loaded = load_reporting(opts->mesh);
    const MeshStats stats = compute_stats(loaded.mesh);
    std::optional<BendStats> bend;
    if (!opts->pose.empty()) bend = bend_stats(loaded.mesh, load_pose_reporting(opts->pose, loaded.mesh, opts->mesh));
    if (opts->json) {
      nlohmann::json j = to_json(opts->mesh, loaded, stats);
      if (bend) j["bend"] = to_json(*bend);
      std::cout << j.dump(2) << '\n';
    } else {
      print_text(opts->mesh, loaded, stats);
      if (bend) print_text(*bend);
    }
  });
}

}  // namespace arap::cli
