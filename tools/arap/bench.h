#pragma once
// Shared by the solver and renderer benchmarks.
#include <nlohmann/json.hpp>
#include <string>

#include "arap/mesh.h"

namespace arap::cli {

// A path, or NAME[.subK] for assets/external/NAME.off midpoint-subdivided K times.
Mesh resolve_mesh(const std::string& spec);

// Frame times of `spec` on the offscreen target: one JSON row.
nlohmann::json bench_render(const std::string& spec, int width, int height, int frames, bool wireframe);

}  // namespace arap::cli
