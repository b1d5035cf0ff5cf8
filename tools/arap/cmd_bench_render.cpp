// `arap bench --render`: the renderer's frame time on the offscreen target (normals, raster, shading and the
// readback of the image), wall clock and GPU timestamps per pass; median and p95 over the frames.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "arap/diagnostics.h"
#include "bench.h"
#include "commands.h"
#include "engine/editor/profiler.h"
#include "engine/render/mesh_renderer.h"
#include "engine/render/offscreen.h"

namespace arap::cli {


nlohmann::json bench_render(const std::string& spec, int width, int height, int frames, bool wireframe,
                            const std::vector<std::string>& rasters, const std::string& camera_text) {
  const LoadedMesh loaded = resolve_loaded(spec);
  const Mesh& mesh = loaded.mesh;
  const engine::Camera camera = camera_option(camera_text, mesh);
  engine::vk::Context ctx(engine::vk::ContextOptions{});
  engine::OffscreenTarget target(ctx, static_cast<uint32_t>(width), static_cast<uint32_t>(height));
  engine::MeshRenderer renderer(ctx, target.render_pass(), mesh);
  // A file's face colours and texture are drawn (their cost is that of the passes' own specialisations).
  const bool faces = renderer.set_face_colours(loaded.face_colours) && loaded.face_colours.rows() > 0;
  const bool texture = renderer.set_texture(loaded.texture.get(), loaded.corner_uvs) && loaded.texture != nullptr;
  // The rasters take turns frame by frame, so that the machine's noise (shared, and it drifts by 2x within
  // minutes) falls on all of them alike.
  struct Run {
    engine::DrawSettings draw;
    std::vector<double> wall, normals, raster, shading;
  };
  std::vector<Run> runs;
  for (const std::string& name : rasters) {
    Run r;
    r.draw.raster = engine::choose_raster(name, ctx);
    r.draw.extent = target.extent();
    r.draw.look_through(camera, static_cast<double>(width) / height);
    r.draw.wireframe = wireframe;
    r.draw.face_colours = faces;
    r.draw.texture = texture;
    runs.push_back(r);
  }
  for (int frame = -5; frame < frames; ++frame)  // five warm-up frames
    for (Run& r : runs) {
      const auto t0 = std::chrono::steady_clock::now();
      // With the readback: llvmpipe may finish a frame's rasterisation only when a later command needs
      // its image, which would bill one raster's work to the frame of the other.
      target.render(engine::mesh_frame(renderer, r.draw), {1, 1, 1});
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (frame < 0) continue;
      const engine::PassTimes t = renderer.pass_times(0);
      r.wall.push_back(ms);
      r.normals.push_back(t.normals_ms);
      r.raster.push_back(t.raster_ms);
      r.shading.push_back(t.mesh_ms);
    }
  nlohmann::json rows = nlohmann::json::array();
  for (const Run& r : runs) {
    // The GPU passes by name: the compute raster's visibility buffer and shade pass, or the hardware draw.
    const engine::Percentiles wall = engine::percentiles(r.wall);
    nlohmann::json gpu = {{"normals", engine::percentiles(r.normals).p50}};
    if (r.draw.raster == engine::Raster::compute) {
      gpu["raster"] = engine::percentiles(r.raster).p50;
      gpu["shade"] = engine::percentiles(r.shading).p50;
    } else {
      gpu["mesh"] = engine::percentiles(r.shading).p50;
    }
    rows.push_back({{"mesh", spec},
                    {"vertices", mesh.vertex_count()},
                    {"triangles", mesh.triangle_count()},
                    {"width", width},
                    {"height", height},
                    {"frames", frames},
                    {"raster", engine::to_string(r.draw.raster)},
                    {"wireframe", wireframe},
                    {"face_colours", faces},
                    {"texture", texture},
                    {"camera", camera_text.empty() ? "default" : camera_text},
                    {"device", ctx.properties().deviceName},
                    {"frame_ms", {{"p50", wall.p50}, {"p95", wall.p95}}},
                    {"gpu_ms", gpu}});
  }
  return rows;
}

}  // namespace arap::cli
