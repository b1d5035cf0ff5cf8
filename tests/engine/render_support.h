#pragma once
// What the renderer's tests share: a mesh on an offscreen target, and the CPU references (coverage of
// pixel centres by a double-precision projection, the test's own camera model).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include "arap/diagnostics.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "engine/render/mesh_renderer.h"
#include "engine/render/offscreen.h"
#include "pinhole.h"
#include "test_support.h"
#include "vulkan_fixture.h"

namespace engine {

inline constexpr Raster rasters[] = {Raster::hardware, Raster::compute};

struct Box {
  glm::dvec3 lo, hi;
};

inline Box box_of(const arap::Mesh& m) {
  const arap::MeshStats s = arap::compute_stats(m);
  return {{s.bbox_min.x(), s.bbox_min.y(), s.bbox_min.z()}, {s.bbox_max.x(), s.bbox_max.y(), s.bbox_max.z()}};
}

// One mesh on an offscreen target.
struct Scene {
  Scene(const vk::Context& ctx, const arap::Mesh& m, uint32_t w, uint32_t h)
      : mesh(m), target(ctx, w, h), renderer(ctx, target.render_pass(), m) {}
  const std::vector<uint8_t>& render(const Camera& camera, bool wireframe, const std::array<float, 3>& background,
                                     Raster raster = Raster::hardware) {
    DrawSettings draw;
    draw.raster = raster;
    draw.extent = target.extent();
    draw.look_through(camera, static_cast<double>(target.extent().width) / target.extent().height);
    draw.wireframe = wireframe;
    target.render(mesh_frame(renderer, draw), background);
    return target.pixels();
  }
  arap::Mesh mesh;
  OffscreenTarget target;
  MeshRenderer renderer;
};

class Render : public test::VulkanTest {
 protected:
  void release_objects() override { scene_.reset(); }
  Scene& scene(const arap::Mesh& m, uint32_t w = 200, uint32_t h = 150) {
    scene_ = std::make_unique<Scene>(ctx(), m, w, h);
    return *scene_;
  }
  std::unique_ptr<Scene> scene_;
};

inline arap::Mesh asset(const char* name) { return arap::load_mesh(arap::test::source_dir() / "assets" / name).mesh; }

// A deformed pose: the bottom tenth (in y) fixed, the top tenth moved by `offset` times the height.
inline arap::Positions deformed_pose(const arap::Mesh& rest, const Eigen::RowVector3d& offset) {
  arap::Solver solver(rest);
  const double lo = rest.positions.col(1).minCoeff(), hi = rest.positions.col(1).maxCoeff();
  std::vector<int> fixed, handles;
  for (int v = 0; v < rest.vertex_count(); ++v) {
    if (rest.positions(v, 1) < lo + 0.1 * (hi - lo)) fixed.push_back(v);
    else if (rest.positions(v, 1) > hi - 0.1 * (hi - lo)) handles.push_back(v);
  }
  solver.set_constraints(fixed, handles);
  arap::Positions targets(static_cast<Eigen::Index>(handles.size()), 3);
  for (std::size_t k = 0; k < handles.size(); ++k)
    targets.row(static_cast<Eigen::Index>(k)) = rest.positions.row(handles[k]) + offset * (hi - lo);
  solver.set_targets(targets);
  return solver.solve().positions;
}

inline Eigen::Vector3d eigen(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

// The test's own model of a camera's parameters (the numbers, not camera.h's matrices or rays).
inline test::Pinhole pinhole_of(const Camera& c, int w, int h) {
  return test::Pinhole(eigen(c.eye), eigen(c.target), eigen(c.up), c.fov_y_degrees, w, h);
}

// Which pixel centres the triangles cover, projected on the CPU in double precision.
inline std::vector<char> cpu_coverage(const arap::Mesh& m, const Camera& camera, int w, int h) {
  const test::Pinhole model = pinhole_of(camera, w, h);
  std::vector<glm::dvec2> screen(static_cast<std::size_t>(m.vertex_count()));
  for (int v = 0; v < m.vertex_count(); ++v) {
    const Eigen::Vector2d px = model.pixel(m.positions.row(v).transpose());
    screen[static_cast<std::size_t>(v)] = {px.x(), px.y()};
  }
  std::vector<char> mask(static_cast<std::size_t>(w) * h, 0);
  for (int f = 0; f < m.triangle_count(); ++f) {
    const glm::dvec2 a = screen[static_cast<std::size_t>(m.triangles(f, 0))],
                     b = screen[static_cast<std::size_t>(m.triangles(f, 1))],
                     c = screen[static_cast<std::size_t>(m.triangles(f, 2))];
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, c.x})))),
              x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, c.y})))),
              y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, c.y}))));
    auto edge = [](glm::dvec2 p, glm::dvec2 q, glm::dvec2 r) { return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x); };
    const double area = edge(a, b, c);
    if (area == 0) continue;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const glm::dvec2 p(x + 0.5, y + 0.5);
        const double e0 = edge(b, c, p) / area, e1 = edge(c, a, p) / area, e2 = edge(a, b, p) / area;
        if (e0 >= 0 && e1 >= 0 && e2 >= 0) mask[static_cast<std::size_t>(y) * w + x] = 1;
      }
  }
  return mask;
}

inline std::vector<char> gpu_coverage(const std::vector<uint8_t>& rgba, const std::array<uint8_t, 3>& background) {
  std::vector<char> mask(rgba.size() / 4);
  for (std::size_t i = 0; i < mask.size(); ++i)
    mask[i] = rgba[4 * i] != background[0] || rgba[4 * i + 1] != background[1] || rgba[4 * i + 2] != background[2];
  return mask;
}

}  // namespace engine
