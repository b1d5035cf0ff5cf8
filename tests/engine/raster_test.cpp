// The compute raster against independent references: its images against the hardware raster's and a
// CPU projection, watertightness (every pixel centre inside a surface's projected outline is covered,
// none outside) on both its paths, huge and near-clipped triangles, its wireframe against the projected
// edges, and the pick from the visibility buffer against the ray cast. Lavapipe, validation on.
#include <Eigen/Geometry>
#include <limits>
#include <numbers>
#include <random>

#include "arap/generate.h"
#include "arap/solver.h"
#include "render_support.h"

namespace engine {
namespace {

constexpr uint64_t empty_key = ~uint64_t{0};

class ComputeRaster : public Render {};

// The pixel centres of a w x h image that lie inside the convex polygon `outline` (screen coordinates,
// either orientation) by more than `margin` pixels (1), outside it by more than `margin` (0), or too
// near its boundary to tell in float (-1).
std::vector<int> classify(const std::vector<Eigen::Vector2d>& outline, int w, int h, double margin) {
  double area = 0;
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const Eigen::Vector2d &a = outline[i], &b = outline[(i + 1) % outline.size()];
    area += a.x() * b.y() - a.y() * b.x();
  }
  const double sign = area > 0 ? 1.0 : -1.0;
  std::vector<int> inside(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector2d p(x + 0.5, y + 0.5);
      double nearest = std::numeric_limits<double>::infinity();  // signed distance, positive inside
      for (std::size_t i = 0; i < outline.size(); ++i) {
        const Eigen::Vector2d &a = outline[i], &b = outline[(i + 1) % outline.size()];
        const Eigen::Vector2d d = b - a;
        nearest = std::min(nearest, sign * (d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x())) / d.norm());
      }
      inside[static_cast<std::size_t>(y) * w + x] = nearest > margin ? 1 : nearest < -margin ? 0 : -1;
    }
  return inside;
}

// The convex hull of points (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  std::size_t k = 0;
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 0) --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// A random camera looking at the origin from `distance` (a range), its up vector random too.
Camera random_camera(std::mt19937& rng, double near_distance, double far_distance, bool front_only) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d dir(normal(rng), normal(rng), normal(rng));
  dir.normalize();
  if (front_only) dir.z() = std::abs(dir.z()) + 0.4;  // the quad is seen from its front, not edge-on
  dir.normalize();
  const double d = std::uniform_real_distribution<double>(near_distance, far_distance)(rng);
  Camera c;
  c.eye = glm::dvec3(d * dir.x(), d * dir.y(), d * dir.z());
  c.target = glm::dvec3(std::uniform_real_distribution<double>(-0.3, 0.3)(rng),
                        std::uniform_real_distribution<double>(-0.3, 0.3)(rng), 0);
  c.up = glm::dvec3(normal(rng), normal(rng), normal(rng));
  c.fov_y_degrees = std::uniform_real_distribution<double>(30, 70)(rng);
  c.near_plane = 0.05;
  c.far_plane = 20;
  return c;
}

// Pixels the outline says are inside (outside) that the visibility buffer leaves empty (covers).
struct Leaks {
  int holes = 0, spills = 0, inside = 0;
};
Leaks compare(const std::vector<int>& expected, const std::vector<uint64_t>& visibility) {
  Leaks l;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (expected[i] == 1) {
      ++l.inside;
      l.holes += visibility[i] == empty_key;
    }
    if (expected[i] == 0) l.spills += visibility[i] != empty_key;
  }
  return l;
}

// No hole and no spill in the compute raster's image of a surface whose outline is the convex polygon
// `outline`, through the small-triangle paths, the large one and the measured mix. Returns the pixel
// centres inside.
int expect_outline_covered(Scene& s, const std::vector<Eigen::Vector2d>& outline, const Camera& camera, int view) {
  const std::vector<int> expected =
      classify(outline, static_cast<int>(s.target.extent().width), static_cast<int>(s.target.extent().height), 0.01);
  int inside = 0;
  for (uint32_t threshold : {0u, 1024u, 1u << 30}) {
    s.renderer.set_large_threshold(threshold);
    s.render(camera, false, {0, 0, 0}, Raster::compute);
    const Leaks l = compare(expected, s.renderer.download_visibility());
    EXPECT_EQ(l.holes, 0) << "view " << view << ", large threshold " << threshold << ": of " << l.inside << " inside";
    EXPECT_EQ(l.spills, 0) << "view " << view << ", large threshold " << threshold;
    inside += l.inside;
  }
  return inside;
}

// The convex hull of a mesh's projected vertices: the outline of a convex solid's surface, or of a cone's side.
std::vector<Eigen::Vector2d> projected_hull(const arap::Mesh& m, const test::Pinhole& model) {
  std::vector<Eigen::Vector2d> projected;
  for (int v = 0; v < m.vertex_count(); ++v) projected.push_back(model.pixel(m.positions.row(v).transpose()));
  return convex_hull(projected);
}

TEST_F(ComputeRaster, AFinelyTessellatedQuadHasNoHolesFromAnyCamera) {
  // 60 x 60 cells (7,200 triangles, most of them sharing every edge), from 12 random cameras, through the
  // small-triangle path, the large one, and the measured mix of the two.
  const arap::Mesh m = arap::make_grid(60, 2.0);
  const int w = 200, h = 150;
  Scene& s = scene(m, w, h);
  std::mt19937 rng(5);
  for (int view = 0; view < 12; ++view) {
    const Camera camera = random_camera(rng, 1.2, 5.0, true);
    const test::Pinhole model = pinhole_of(camera, w, h);
    std::vector<Eigen::Vector2d> outline;
    for (const auto& [x, y] : {std::pair(-1.0, -1.0), std::pair(1.0, -1.0), std::pair(1.0, 1.0), std::pair(-1.0, 1.0)})
      outline.push_back(model.pixel({x, y, 0}));
    expect_outline_covered(s, outline, camera, view);
  }
}

TEST_F(ComputeRaster, AClosedMeshHasNoHolesFromAnyCamera) {
  // The icosphere's outline is the convex hull of its projected vertices.
  const arap::Mesh m = arap::make_icosphere(3);
  const int w = 200, h = 150;
  Scene& s = scene(m, w, h);
  std::mt19937 rng(11);
  int inside = 0;
  for (int view = 0; view < 12; ++view) {
    const Camera camera = random_camera(rng, 1.8, 6.0, false);
    inside += expect_outline_covered(s, projected_hull(m, pinhole_of(camera, w, h)), camera, view);
  }
  EXPECT_GT(inside, 20000);
}

// A cone of n slivers round one apex (a CAD cylinder's cap, lifted): each sliver's box is mostly empty.
arap::Mesh sliver_cone(int n) {
  arap::Mesh m;
  m.positions.resize(n + 1, 3);
  m.positions.row(0) << 0, 0, 0.5;
  m.triangles.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    m.positions.row(i + 1) << std::cos(a), std::sin(a), 0;
    m.triangles.row(i) << 0, i + 1, 1 + (i + 1) % n;
  }
  return m;
}

TEST_F(ComputeRaster, AConeOfSliversHasNoHolesFromAnyCamera) {
  // 2,000 slivers from one apex: row by row (raster_thin.comp), by blocks of the columns each row reaches
  // (raster_large.comp, threshold 0) and mixed. The cone's outline is the convex hull of its projected
  // vertices: a ray through the solid cone meets its side at least once. The last views are from up
  // close, where the slivers run far off the image (but every vertex stays in front of the camera).
  const arap::Mesh m = sliver_cone(2000);
  const int w = 200, h = 150;
  Scene& s = scene(m, w, h);
  std::mt19937 rng(17);
  int inside = 0;
  for (int view = 0; view < 16; ++view) {
    Camera camera = random_camera(rng, 1.5, 5.0, false);
    for (bool in_front = false; view >= 10 && !in_front;) {
      camera = random_camera(rng, 0.5, 1.0, false);
      const test::Pinhole close = pinhole_of(camera, w, h);
      in_front = true;
      for (int v = 0; v < m.vertex_count(); ++v) in_front &= close.depth(m.positions.row(v).transpose()) > 1.1 * camera.near_plane;
    }
    inside += expect_outline_covered(s, projected_hull(m, pinhole_of(camera, w, h)), camera, view);
  }
  EXPECT_GT(inside, 20000);
}

TEST_F(ComputeRaster, EveryPixelATriangleWonIsShadedAndNoOther) {
  // The shade pass visits only the tiles tiles.comp lists: a pixel the visibility buffer holds gets the
  // surface colour, every other pixel exactly the background, from any camera.
  const arap::Mesh m = asset("cactus.obj");
  const int w = 200, h = 150;
  Scene& s = scene(m, w, h);
  std::mt19937 rng(3);
  for (int view = 0; view < 8; ++view) {
    Camera camera = random_camera(rng, 3.0, 8.0, false);
    camera.target = {0, 1.2, 0};
    const std::vector<char> shaded = gpu_coverage(s.render(camera, false, {1, 0, 1}, Raster::compute), {255, 0, 255});
    const std::vector<uint64_t> visibility = s.renderer.download_visibility();
    std::size_t covered = 0, wrong = 0;
    for (std::size_t i = 0; i < shaded.size(); ++i) {
      covered += visibility[i] != empty_key;
      wrong += (visibility[i] != empty_key) != (shaded[i] != 0);
    }
    EXPECT_GT(covered, 200u) << "view " << view;
    EXPECT_EQ(wrong, 0u) << "view " << view;
  }
}

// Intersection over union of two coverage masks.
double iou(const std::vector<char>& a, const std::vector<char>& b) {
  std::size_t both = 0, either = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    both += a[i] && b[i];
    either += a[i] || b[i];
  }
  return static_cast<double>(both) / static_cast<double>(std::max<std::size_t>(either, 1));
}

struct View {
  const char* mesh;
  const char* camera;
  friend std::ostream& operator<<(std::ostream& os, const View& v) { return os << v.mesh << " [" << v.camera << "]"; }
};

class RasterViews : public Render, public ::testing::WithParamInterface<View> {};

TEST_P(RasterViews, ComputeMatchesHardwareAndTheCpuProjection) {
  // The same silhouette as the graphics pipeline and the CPU, and the same colour on the pixels both
  // cover away from the silhouette (the same shading, interpolated the same way).
  const View v = GetParam();
  const arap::Mesh m = asset(v.mesh);
  const Box box = box_of(m);
  Camera camera = parse_camera(v.camera, default_camera(box.lo, box.hi));
  camera.near_plane = 0.01;
  camera.far_plane = 100;
  const int w = 240, h = 180;
  Scene& s = scene(m, w, h);
  const std::vector<uint8_t> hardware = s.render(camera, false, {1, 0, 1}, Raster::hardware);
  const std::vector<uint8_t> compute = s.render(camera, false, {1, 0, 1}, Raster::compute);
  const std::vector<char> hw = gpu_coverage(hardware, {255, 0, 255}), cs = gpu_coverage(compute, {255, 0, 255}),
                          cpu = cpu_coverage(m, camera, w, h);
  EXPECT_GE(iou(cs, hw), 0.995);
  EXPECT_GE(iou(cs, cpu), 0.99);
  std::vector<int> differences;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      bool interior = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::size_t j = static_cast<std::size_t>(y + dy) * w + static_cast<std::size_t>(x + dx);
          interior &= hw[j] && cs[j];
        }
      if (!interior) continue;
      const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
      int d = 0;
      for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int{hardware[4 * i + k]} - int{compute[4 * i + k]}));
      differences.push_back(d);
    }
  ASSERT_GT(differences.size(), 2000u) << "the mesh must cover a good part of the image";
  std::sort(differences.begin(), differences.end());
  EXPECT_LE(differences[differences.size() * 99 / 100], 3) << "99th percentile of the colour difference";
  EXPECT_LE(differences[differences.size() / 2], 1) << "median colour difference";
}

INSTANTIATE_TEST_SUITE_P(Views, RasterViews,
                         ::testing::Values(View{"cactus.obj", ""}, View{"icosphere.obj", "eye=0.5,1,2.5"},
                                           // Huge triangles: the grid and the bar filling the screen, seen from up close.
                                           View{"grid.obj", "eye=0.1,0.05,0.7 target=0,0,0 fov=90"},
                                           View{"bar.obj", "eye=0.9,2.2,1.2 target=0,2,0 fov=80"}),
                         [](const auto& info) { return std::string(info.param.mesh).substr(0, 3) + std::to_string(info.index); });

TEST_F(ComputeRaster, TrianglesCrossingTheNearPlaneAreClipped) {
  // A ramp of two triangles rising from just behind the camera to far ahead, through the near plane at
  // the centre of the view, narrow enough that its clipped edge is on screen: one triangle keeps one
  // corner in front of the near plane, the other two (a quad after clipping, in two halves). The covered
  // pixels are those whose ray meets the ramp in front of the near plane, as the CPU finds them.
  const double near = 0.05;
  arap::Mesh m;
  m.positions.resize(4, 3);
  m.positions << -0.01, -0.2 - near, 0.2, 0.01, -0.2 - near, 0.2, 0.5, 10 - near, -10, -0.5, 10 - near, -10;  // y = -(z + near)
  m.triangles.resize(2, 3);
  m.triangles << 0, 1, 2, 0, 2, 3;
  Camera camera;
  camera.eye = {0, 0, 0};
  camera.target = {0, 0, -1};
  camera.near_plane = near;
  camera.far_plane = 100;
  const int w = 200, h = 150;
  Scene& s = scene(m, w, h);
  const test::Pinhole model = pinhole_of(camera, w, h);
  const Eigen::Vector3d normal(0, 1, 1);  // the ramp's plane: normal . p = -near
  std::vector<char> cpu(static_cast<std::size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d d = model.direction(x + 0.5, y + 0.5);
      if (normal.dot(d) == 0) continue;
      const double t = (-near - normal.dot(model.eye)) / normal.dot(d);
      const Eigen::Vector3d p = model.eye + t * d;
      // Inside the trapezoid, in the ramp's (x, z) coordinates.
      bool on_ramp = t > 0;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d a(m.positions(k, 0), m.positions(k, 2)),
            b(m.positions((k + 1) % 4, 0), m.positions((k + 1) % 4, 2));
        on_ramp &= (b - a).x() * (p.z() - a.y()) - (b - a).y() * (p.x() - a.x()) <= 0;  // clockwise in (x, z)
      }
      cpu[static_cast<std::size_t>(y) * w + x] = on_ramp && model.depth(p) >= near;
    }
  int behind = 0;
  for (int v = 0; v < 4; ++v) behind += model.depth(m.positions.row(v).transpose()) < near;
  ASSERT_EQ(behind, 2) << "two corners behind the near plane";
  const std::vector<char> hw = gpu_coverage(s.render(camera, false, {1, 0, 1}, Raster::hardware), {255, 0, 255});
  ASSERT_GT(std::count(cpu.begin(), cpu.end(), 1), w * h / 8);
  for (uint32_t threshold : {0u, 1024u}) {
    s.renderer.set_large_threshold(threshold);
    const std::vector<char> cs = gpu_coverage(s.render(camera, false, {1, 0, 1}, Raster::compute), {255, 0, 255});
    EXPECT_GE(iou(cs, cpu), 0.995) << "threshold " << threshold;
    EXPECT_GE(iou(cs, hw), 0.995) << "threshold " << threshold;
  }
}

TEST_F(ComputeRaster, WireframeLiesOnTheProjectedEdges) {
  // A grid seen at an angle: every pixel centre within 0.3 px of a projected edge is wire-coloured, and
  // none farther than 1 px from all of them (edges are lines in the image too, the CPU projects them).
  const arap::Mesh m = arap::make_grid(6, 2.0);
  const int w = 200, h = 150;
  Scene& s = scene(m, w, h);
  Camera camera;
  camera.eye = {0.6, -0.9, 2.2};
  camera.near_plane = 0.05;
  camera.far_plane = 20;
  const std::vector<uint8_t> pixels = s.render(camera, true, {0, 0, 0}, Raster::compute);
  const test::Pinhole model = pinhole_of(camera, w, h);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> edges;
  for (int f = 0; f < m.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k)
      edges.emplace_back(model.pixel(m.positions.row(m.triangles(f, k)).transpose()),
                         model.pixel(m.positions.row(m.triangles(f, (k + 1) % 3)).transpose()));
  const std::vector<uint64_t> visibility = s.renderer.download_visibility();
  int on = 0, off = 0, checked_on = 0, checked_off = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      if (visibility[i] == empty_key) continue;
      const Eigen::Vector2d p(x + 0.5, y + 0.5);
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& [a, b] : edges) {
        const Eigen::Vector2d d = b - a;
        const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
        nearest = std::min(nearest, (a + t * d - p).norm());
      }
      // The default wire colour (0.1, 0.1, 0.12) against the light grey surface.
      const bool wire = pixels[4 * i] < 40 && pixels[4 * i + 1] < 40;
      if (nearest < 0.3) {
        ++checked_on;
        on += wire;
      } else if (nearest > 1.0) {
        ++checked_off;
        off += wire;
      }
    }
  ASSERT_GT(checked_on, 200);
  ASSERT_GT(checked_off, 5000);
  EXPECT_EQ(on, checked_on) << "pixels on an edge without the wire colour: " << checked_on - on;
  EXPECT_EQ(off, 0) << "pixels away from every edge in the wire colour";
}

class VisiblePick : public Render, public ::testing::WithParamInterface<const char*> {};

TEST_P(VisiblePick, AgreesWithTheRayCastOnRestAndDeformedPoses) {
  // 1,000 pixel centres per pose: what the visibility buffer holds under the pixel is what the ray cast
  // finds through its centre (or the same depth, where two triangles meet on the ray).
  const arap::Mesh rest = asset(GetParam());
  const arap::Positions deformed = deformed_pose(rest, Eigen::RowVector3d(0.4, 0, 0));
  const int w = 200, h = 150;
  Scene& s = scene(rest, w, h);
  std::mt19937 rng(23);
  for (const arap::Positions* pose : {&rest.positions, &deformed}) {
    arap::Mesh posed = rest;
    posed.positions = *pose;
    const Box box = box_of(posed);
    const Camera camera = default_camera(box.lo, box.hi);
    s.renderer.set_positions(0, *pose);
    s.render(camera, false, {0, 0, 0}, Raster::compute);
    const double scene_size = glm::length(box.hi - box.lo);
    int hits = 0, disagreements = 0;
    for (int sample = 0; sample < 1000; ++sample) {
      const int x = std::uniform_int_distribution<int>(3 * w / 10, 7 * w / 10)(rng);
      const int y = std::uniform_int_distribution<int>(0, h - 1)(rng);
      const Ray ray = camera.ray(x + 0.5, y + 0.5, w, h);
      ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick(c, 0, ray, false); });
      const PickResult cast = s.renderer.pick_result(0);
      ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick_visible(c, 0, x, y, ray); });
      const PickResult seen = s.renderer.pick_result(0);
      if (seen.hit != cast.hit) {
        ++disagreements;
        continue;
      }
      if (!seen.hit) continue;
      ++hits;
      const bool same = seen.triangle == cast.triangle || std::abs(seen.depth - cast.depth) <= 1e-4 * scene_size;
      EXPECT_TRUE(same) << "pixel " << x << "," << y << ": visible triangle " << seen.triangle << " at " << seen.depth
                        << ", cast " << cast.triangle << " at " << cast.depth;
      if (seen.triangle == cast.triangle) {
        EXPECT_EQ(seen.vertex, cast.vertex);
        EXPECT_NEAR(seen.depth, cast.depth, 1e-5 * scene_size);
      }
    }
    EXPECT_GT(hits, 300);
    EXPECT_LE(disagreements, 3) << "hit/miss disagreements (pixel centres on a silhouette edge, in float)";
  }
  // Outside the image, nothing.
  ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick_visible(c, 0, w, 0, Ray{}); });
  EXPECT_EQ(s.renderer.pick_result(0).hit, false);
}

INSTANTIATE_TEST_SUITE_P(Meshes, VisiblePick, ::testing::Values("cactus.obj", "bar.obj", "icosphere.obj"));

TEST_F(ComputeRaster, ATargetOfAnotherSizeResizesTheVisibilityBuffer) {
  // One renderer, two targets: each frame is what a renderer made for that target alone draws.
  const arap::Mesh m = asset("cactus.obj");
  const Box box = box_of(m);
  const Camera camera = default_camera(box.lo, box.hi);
  Scene& s = scene(m, 160, 120);
  const std::vector<uint8_t> first = s.render(camera, false, {1, 1, 1}, Raster::compute);
  OffscreenTarget small(ctx(), 90, 70);
  DrawSettings draw;
  draw.raster = Raster::compute;
  draw.extent = small.extent();
  draw.look_through(camera, 90.0 / 70.0);
  small.render(mesh_frame(s.renderer, draw), {1, 1, 1});
  const std::vector<uint8_t> resized = small.pixels();
  EXPECT_EQ(s.render(camera, false, {1, 1, 1}, Raster::compute), first);
  Scene fresh(ctx(), m, 90, 70);
  EXPECT_EQ(fresh.render(camera, false, {1, 1, 1}, Raster::compute), resized);
}

TEST_F(ComputeRaster, NonFiniteVerticesDrawNothingOfTheirTriangles) {
  // A vertex at NaN or infinity leaves its triangles out; the rest of the mesh is drawn as before.
  const arap::Mesh m = arap::make_grid(4, 2.0);
  const Box box = box_of(m);
  const Camera camera = default_camera(box.lo, box.hi);
  Scene& s = scene(m, 120, 90);
  const std::vector<char> whole = gpu_coverage(s.render(camera, false, {1, 0, 1}, Raster::compute), {255, 0, 255});
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    arap::Positions p = m.positions;
    p(12, 0) = bad;  // the middle vertex of the 5 x 5 grid
    s.renderer.set_positions(0, p);
    const std::vector<char> broken = gpu_coverage(s.render(camera, false, {1, 0, 1}, Raster::compute), {255, 0, 255});
    std::size_t covered = 0, extra = 0;
    for (std::size_t i = 0; i < whole.size(); ++i) {
      covered += broken[i];
      extra += broken[i] && !whole[i];
    }
    EXPECT_EQ(extra, 0u) << bad;
    EXPECT_GT(covered, 0u) << bad;
  }
}

}  // namespace
}  // namespace engine
