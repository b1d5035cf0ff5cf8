#pragma once
// Shared by the solver and renderer benchmarks.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "arap/mesh.h"
#include "arap/mesh_io.h"

namespace arap::cli {

// A path, or NAME[.subK] for assets/external/NAME.off midpoint-subdivided K times (with its colours; a
// subdivided mesh has no texture).
LoadedMesh resolve_loaded(const std::string& spec);
Mesh resolve_mesh(const std::string& spec);  // resolve_loaded's mesh

// The bench protocol's constraints: fixed, the 5% of the vertices with the lowest y; handles, the 2% with
// the highest y, their targets moved by 0.25 x the bounding-box diagonal in x. Other shares, and `flipped`
// (fixed at the top, handles at the bottom), vary it for tools/soak.
struct Protocol {
  std::vector<int> fixed, handles;
  Positions targets;
};
Protocol protocol(const Mesh& mesh, int fixed_percent = 5, int handle_percent = 2, bool flipped = false);

// Frame times of `spec` on the offscreen target: one JSON row per raster ("compute", "hardware" or
// "auto"), all timed in one process with one mesh and one device, taking turns frame by frame. `camera`
// as `arap render --camera` (camera_option).
nlohmann::json bench_render(const std::string& spec, int width, int height, int frames, bool wireframe,
                            const std::vector<std::string>& rasters, const std::string& camera = {});

}  // namespace arap::cli
