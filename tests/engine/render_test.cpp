// The renderer against CPU references: silhouettes against a CPU projection, GPU picks against a CPU ray
// cast, compute normals against CPU normals, and golden images, for both rasters where they draw. All on
// lavapipe with validation on. (The compute raster's own properties: raster_test.cpp.)
#include <gtest/gtest.h>
#include <stb_image.h>

#include <Eigen/Geometry>
#include <random>

#include "arap/diagnostics.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "engine/render/mesh_renderer.h"
#include "engine/render/offscreen.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "render_support.h"

namespace engine {
namespace {

struct SilhouetteCase {
  const char* mesh;
  const char* camera;  // "" for the default camera
  friend std::ostream& operator<<(std::ostream& os, const SilhouetteCase& c) { return os << c.mesh << " [" << c.camera << "]"; }
};

class Silhouette : public Render, public ::testing::WithParamInterface<SilhouetteCase> {};

TEST_P(Silhouette, MatchesTheCpuProjection) {
  const SilhouetteCase c = GetParam();
  const arap::Mesh m = asset(c.mesh);
  const Box box = box_of(m);
  Camera camera = default_camera(box.lo, box.hi);
  if (*c.camera) {
    camera = parse_camera(c.camera, camera);
    fit_clip_planes(camera, box.lo, box.hi);
  }
  const int w = 240, h = 180;
  Scene& s = scene(m, w, h);
  const std::vector<char> cpu = cpu_coverage(m, camera, w, h);
  const auto iou = [](const std::vector<char>& a, const std::vector<char>& b) {
    std::size_t both = 0, either = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      both += a[i] && b[i];
      either += a[i] || b[i];
    }
    return std::pair(either, static_cast<double>(both) / static_cast<double>(std::max<std::size_t>(either, 1)));
  };
  std::vector<std::vector<char>> masks;
  for (Raster raster : rasters) {
    masks.push_back(gpu_coverage(s.render(camera, false, {1.0f, 0.0f, 1.0f}, raster), {255, 0, 255}));
    const auto [either, ratio] = iou(masks.back(), cpu);
    ASSERT_GT(either, 500u) << "the mesh must cover a good part of the image";
    EXPECT_GE(ratio, 0.99) << to_string(raster);
  }
  EXPECT_GE(iou(masks[0], masks[1]).second, 0.995) << "the two rasters";
}

INSTANTIATE_TEST_SUITE_P(Meshes, Silhouette,
                         ::testing::Values(SilhouetteCase{"cactus.obj", ""}, SilhouetteCase{"bar.obj", ""},
                                           SilhouetteCase{"bar.obj", "eye=4,5,6"},
                                           SilhouetteCase{"icosphere.obj", "eye=0,0,3 fov=70"},
                                           SilhouetteCase{"grid.obj", "eye=1,-2,2 up=0,0,1"},
                                           SilhouetteCase{"cactus.obj", "eye=-3,1,-4 target=0,1.5,0 fov=30"}));

class Rasters : public Render, public ::testing::WithParamInterface<Raster> {};

// The fraction of pixels covered in both masks among those covered in either, and how many that is.
std::pair<std::size_t, double> overlap(const std::vector<char>& a, const std::vector<char>& b) {
  std::size_t both = 0, either = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    both += a[i] && b[i];
    either += a[i] || b[i];
  }
  return {either, static_cast<double>(both) / static_cast<double>(std::max<std::size_t>(either, 1))};
}

TEST_P(Rasters, TheDefaultViewSeesASheetLyingFlatFromAbove) {
  // grid.obj lies in the XY plane; turned to lie flat in XZ, the front view would see only its edge. The
  // documented default: raised 45 degrees, from centre + d (0, 1, 1) / sqrt 2.
  arap::Mesh flat = asset("grid.obj");
  for (int v = 0; v < flat.vertex_count(); ++v) {
    const double y = flat.positions(v, 1);
    flat.positions(v, 1) = flat.positions(v, 2);
    flat.positions(v, 2) = -y;
  }
  const Box box = box_of(flat);
  ASSERT_EQ(box.lo.y, box.hi.y);
  Camera documented;
  documented.target = 0.5 * (box.lo + box.hi);
  documented.eye = documented.target + 0.5 * glm::length(box.hi - box.lo) / std::sin(M_PI / 8) * glm::dvec3(0, 1, 1) / std::sqrt(2.0);
  documented.up = {0, 1, 0};
  documented.fov_y_degrees = 45;
  fit_clip_planes(documented, box.lo, box.hi);
  const int w = 240, h = 180;
  Scene& s = scene(flat, w, h);
  const auto [either, ratio] =
      overlap(gpu_coverage(s.render(default_camera(box.lo, box.hi), false, {1.0f, 0.0f, 1.0f}, GetParam()), {255, 0, 255}),
              cpu_coverage(flat, documented, w, h));
  EXPECT_GT(either, 0.15 * w * h) << "the sheet fills a good part of the image";
  EXPECT_GE(ratio, 0.99);
}

TEST_P(Rasters, AZUpMeshWithUpZLooksAsTheYUpMeshDoes) {
  // The cactus turned so that its +Y becomes +Z and its +Z becomes -Y, (x, y, z) -> (x, -z, y), seen with
  // +Z up from the front (-Y): the same picture as the cactus itself from +Z, up to rounding.
  const arap::Mesh cactus = asset("cactus.obj");
  arap::Mesh turned = cactus;
  turned.positions.col(1) = -cactus.positions.col(2);
  turned.positions.col(2) = cactus.positions.col(1);
  const int w = 240, h = 180;
  const Box box = box_of(cactus), turned_box = box_of(turned);
  const std::vector<uint8_t> upright = scene(cactus, w, h).render(default_camera(box.lo, box.hi), false, {1, 0, 1}, GetParam());
  const std::vector<uint8_t> z_up =
      scene(turned, w, h).render(default_camera(turned_box.lo, turned_box.hi, parse_up_axis("z")), false, {1, 0, 1}, GetParam());
  const auto [either, ratio] = overlap(gpu_coverage(upright, {255, 0, 255}), gpu_coverage(z_up, {255, 0, 255}));
  EXPECT_GT(either, 0.05 * w * h);
  EXPECT_GE(ratio, 0.995);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < upright.size(); ++i) differ += std::abs(int(upright[i]) - int(z_up[i])) > 3;
  EXPECT_LT(differ, upright.size() / 200) << "the headlight shades both alike";
  // Seen with the default +Y up, the turned cactus shows its top (a much smaller silhouette).
  const auto [seen, top_ratio] = overlap(
      gpu_coverage(scene(turned, w, h).render(default_camera(turned_box.lo, turned_box.hi), false, {1, 0, 1}, GetParam()), {255, 0, 255}),
      gpu_coverage(upright, {255, 0, 255}));
  EXPECT_LT(top_ratio, 0.8) << seen;
}

TEST_P(Rasters, BackgroundIsExactEverywhereNoTriangleCovers) {
  const arap::Mesh m = asset("icosphere.obj");
  const Box box = box_of(m);
  Scene& s = scene(m, 160, 120);
  const auto& pixels = s.render(default_camera(box.lo, box.hi), true, {12 / 255.0f, 34 / 255.0f, 56 / 255.0f}, GetParam());
  const std::vector<char> cpu = cpu_coverage(m, default_camera(box.lo, box.hi), 160, 120);
  std::size_t background = 0;
  for (std::size_t i = 0; i < cpu.size(); ++i) {
    if (cpu[i]) continue;
    // Away from the silhouette (the CPU mask and its neighbours are empty), the colour is exact.
    const int x = static_cast<int>(i % 160), y = static_cast<int>(i / 160);
    bool near = false;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = std::clamp(x + dx, 0, 159), yy = std::clamp(y + dy, 0, 119);
        near |= cpu[static_cast<std::size_t>(yy) * 160 + xx] != 0;
      }
    if (near) continue;
    ++background;
    ASSERT_EQ(pixels[4 * i], 12);
    ASSERT_EQ(pixels[4 * i + 1], 34);
    ASSERT_EQ(pixels[4 * i + 2], 56);
  }
  EXPECT_GT(background, 5000u);
}

class Pick : public Render, public ::testing::WithParamInterface<const char*> {};

TEST_P(Pick, AgreesWithACpuRayCastOnRestAndDeformedPoses) {
  const arap::Mesh rest = asset(GetParam());
  const arap::Positions deformed = deformed_pose(rest, Eigen::RowVector3d(0.3, 0, 0.1));

  const int w = 200, h = 150;
  Scene& s = scene(rest, w, h);
  std::mt19937 rng(17);
  for (const arap::Positions* pose : {&rest.positions, &deformed}) {
    arap::Mesh posed = rest;
    posed.positions = *pose;
    const Box box = box_of(posed);
    const Camera camera = default_camera(box.lo, box.hi);
    s.renderer.set_positions(0, *pose);
    const double scene_size = glm::length(box.hi - box.lo);
    int hits = 0, disagreements = 0;
    for (int sample = 0; sample < 1000; ++sample) {
      const double x = std::uniform_real_distribution<double>(0.25 * w, 0.75 * w)(rng);
      const double y = std::uniform_real_distribution<double>(0.05 * h, 0.95 * h)(rng);
      const Ray ray = camera.ray(x, y, w, h);
      ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick(c, 0, ray); });
      const PickResult g = s.renderer.pick_result(0);
      // The reference ray is the test's own, through the same pixel: a ray of camera.h's that missed its
      // pixel would disagree here.
      const test::Pinhole model = pinhole_of(camera, w, h);
      const test::RayHit cpu = test::cast_ray(*pose, rest.triangles, model.eye, model.direction(x, y));
      if (g.hit != (cpu.triangle >= 0)) {
        ++disagreements;
        continue;
      }
      if (!g.hit) continue;
      ++hits;
      const bool same = g.triangle == cpu.triangle || std::abs(g.depth - cpu.t) <= 1e-5 * scene_size;
      EXPECT_TRUE(same) << "pixel " << x << "," << y << ": GPU triangle " << g.triangle << " at " << g.depth << ", CPU "
                        << cpu.triangle << " at " << cpu.t;
      // The result is self-consistent: barycentrics sum to 1 and reproduce the hit point.
      const int t = g.triangle;
      const Eigen::Vector3d recon = g.barycentric.x * pose->row(rest.triangles(t, 0)) +
                                    g.barycentric.y * pose->row(rest.triangles(t, 1)) +
                                    g.barycentric.z * pose->row(rest.triangles(t, 2));
      EXPECT_LT((recon - Eigen::Vector3d(g.position.x, g.position.y, g.position.z)).norm(), 1e-4 * scene_size);
      bool corner = false;
      for (int k = 0; k < 3; ++k) corner |= g.vertex == rest.triangles(t, k);
      EXPECT_TRUE(corner);
    }
    EXPECT_GT(hits, 300);
    EXPECT_LE(disagreements, 2) << "hit/miss disagreements (rays grazing an edge in float)";
  }
}

INSTANTIATE_TEST_SUITE_P(Meshes, Pick, ::testing::Values("cactus.obj", "bar.obj", "icosphere.obj"));

TEST_P(Pick, FindsExactlyTheVertexUnderItsPixel) {
  // Each vertex in plain view, projected by the test's own camera model, is the pick's answer at its
  // pixel: the nearest corner of the hit triangle, not just one of its corners.
  const arap::Mesh m = asset(GetParam());
  const int w = 240, h = 180;
  Scene& s = scene(m, w, h);
  const Box box = box_of(m);
  for (const char* view : {"", "eye=2,3,4", "eye=-3,-1,2 up=0,0,1"}) {
    Camera camera = default_camera(box.lo, box.hi);
    if (*view) {
      camera = parse_camera(view, camera);
      fit_clip_planes(camera, box.lo, box.hi);
    }
    const test::Pinhole model = pinhole_of(camera, w, h);
    const std::vector<int> visible = test::visible_vertices(m.positions, m.triangles, model, 4.0);
    ASSERT_GT(visible.size(), 40u) << view;
    int checked = 0;
    for (std::size_t i = 0; i < visible.size(); i += std::max<std::size_t>(1, visible.size() / 150)) {
      const int v = visible[i];
      const Eigen::Vector2d px = model.pixel(m.positions.row(v).transpose());
      ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick(c, 0, camera.ray(px.x(), px.y(), w, h), false); });
      const PickResult g = s.renderer.pick_result(0);
      ASSERT_EQ(g.hit, true) << "vertex " << v << " at pixel " << px.transpose() << " [" << view << "]";
      EXPECT_EQ(g.vertex, v) << "at pixel " << px.transpose() << " [" << view << "]";
      ++checked;
    }
    EXPECT_GT(checked, 40);
  }
}

TEST_F(Render, PicksThroughVerticesAndEdgesHit) {
  // Rays aimed exactly at the grid's vertices and edge midpoints (shared by two to six triangles) must
  // hit: the pick is watertight.
  const arap::Mesh m = arap::make_grid(8, 2.0);
  const Box box = box_of(m);
  const int w = 160, h = 120;
  Scene& s = scene(m, w, h);
  Camera camera = parse_camera("eye=0.3,0.2,3", default_camera(box.lo, box.hi));
  fit_clip_planes(camera, box.lo, box.hi);
  int misses = 0, aims = 0;
  for (int f = 0; f < m.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::RowVector3d a = m.positions.row(m.triangles(f, k)), b = m.positions.row(m.triangles(f, (k + 1) % 3));
      for (const Eigen::RowVector3d& p : {a, Eigen::RowVector3d(0.5 * (a + b))}) {
        if (std::abs(p.x()) > 0.99 || std::abs(p.y()) > 0.99) continue;  // inside the grid, not on its border
        const Ray ray{camera.eye, glm::normalize(glm::dvec3(p.x(), p.y(), p.z()) - camera.eye)};
        ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick(c, 0, ray, false); });
        ++aims;
        misses += !s.renderer.pick_result(0).hit;
      }
    }
  EXPECT_GT(aims, 500);
  EXPECT_EQ(misses, 0) << "of " << aims << " rays through vertices and edges";
}

TEST_F(Render, NothingBehindTheRayOriginIsHit) {
  // A ray leaving the sphere misses it, and one from its centre meets only the side in front.
  const arap::Mesh m = arap::make_icosphere(3);
  Scene& s = scene(m, 32, 32);
  const auto pick = [&](const glm::dvec3& origin, const glm::dvec3& direction) {
    ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick(c, 0, Ray{origin, direction}, false); });
    return s.renderer.pick_result(0);
  };
  EXPECT_EQ(pick({0, 0, 3}, {0, 0, 1}).hit, false) << "the sphere is behind the origin";
  for (const glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::normalize(glm::dvec3(-1, 2, 0.5))}) {
    const PickResult r = pick({0.05, -0.02, 0.01}, d);
    ASSERT_EQ(r.hit, true);
    EXPECT_GT(r.depth, 0.9) << "the hit is in front, about one radius away";
    EXPECT_GT(glm::dot(glm::dvec3(r.position.x, r.position.y, r.position.z), d), 0.9);
  }
}

TEST_F(Render, ComputeNormalsMatchCpuNormals) {
  // On the rest pose, and again after the positions change (a shear), in the same frame slot. The last
  // mesh has every 7th triangle flipped, so that its corners' fans break into several runs (normal_fans.h).
  arap::Mesh flipped = arap::make_icosphere(2);
  for (int f = 0; f < flipped.triangle_count(); f += 7) std::swap(flipped.triangles(f, 1), flipped.triangles(f, 2));
  for (const char* name : {"cactus.obj", "icosphere.obj", "bar.obj", "flipped"}) {
    arap::Mesh m = std::string(name) == "flipped" ? flipped : asset(name);
    Scene& s = scene(m, 64, 64);
    const Box box = box_of(m);
    for (int pose = 0; pose < 2; ++pose) {
      if (pose == 1) {
        for (int v = 0; v < m.vertex_count(); ++v) m.positions(v, 0) += 0.7 * m.positions(v, 1);
        s.renderer.set_positions(0, m.positions);
      }
      s.render(default_camera(box.lo, box.hi), false, {0, 0, 0}, rasters[pose]);
      const std::vector<glm::vec4> gpu = s.renderer.download_normals(0);
      std::vector<Eigen::Vector3d> cpu(static_cast<std::size_t>(m.vertex_count()), Eigen::Vector3d::Zero());
      for (int f = 0; f < m.triangle_count(); ++f) {
        const Eigen::Vector3d a = m.positions.row(m.triangles(f, 0)), b = m.positions.row(m.triangles(f, 1)),
                              c = m.positions.row(m.triangles(f, 2));
        for (int k = 0; k < 3; ++k) cpu[static_cast<std::size_t>(m.triangles(f, k))] += (b - a).cross(c - a);
      }
      double worst = 0;
      for (int v = 0; v < m.vertex_count(); ++v) {
        const Eigen::Vector3d g(gpu[static_cast<std::size_t>(v)].x, gpu[static_cast<std::size_t>(v)].y,
                                gpu[static_cast<std::size_t>(v)].z);
        const double cosine = std::clamp(g.normalized().dot(cpu[static_cast<std::size_t>(v)].normalized()), -1.0, 1.0);
        worst = std::max(worst, std::acos(cosine) * 180.0 / M_PI);
      }
      EXPECT_LT(worst, 0.1) << name << " pose " << pose;
    }
  }
}

// Two RGBA8 images of the same size, compared as the goldens are: the share of pixels whose largest
// channel difference exceeds 16, the worst difference, and an image of the differences (white: none).
struct ImageDifference {
  double fraction = 0;
  int worst = 0;
  std::vector<uint8_t> image;
};
ImageDifference difference(const std::vector<uint8_t>& actual, const uint8_t* expected) {
  ImageDifference r;
  r.image.assign(actual.size(), 255);
  std::size_t failing = 0;
  for (std::size_t i = 0; i < actual.size() / 4; ++i) {
    int d = 0;
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(static_cast<int>(actual[4 * i + k]) - expected[4 * i + k]));
    r.worst = std::max(r.worst, d);
    if (d > 16) ++failing;
    for (int k = 0; k < 3; ++k) r.image[4 * i + k] = static_cast<uint8_t>(255 - std::min(255, 8 * d));
  }
  r.fraction = static_cast<double>(failing) / static_cast<double>(actual.size() / 4);
  return r;
}

// Golden images: compared with a tolerance; on failure the actual and a diff image are written next to
// the test binary; UPDATE_GOLDENS=1 rewrites the goldens.
void compare_with_golden(const std::vector<uint8_t>& actual, uint32_t w, uint32_t h, const std::string& name) {
  const auto golden_path = arap::test::source_dir() / "tests/goldens" / (name + ".png");
  if (std::getenv("UPDATE_GOLDENS") != nullptr) {
    write_png(golden_path.string(), actual, w, h);
    GTEST_SKIP() << "updated " << golden_path;
  }
  int gw = 0, gh = 0, channels = 0;
  unsigned char* golden = stbi_load(golden_path.string().c_str(), &gw, &gh, &channels, 4);
  ASSERT_NE(golden, nullptr) << golden_path << " is missing: run with UPDATE_GOLDENS=1";
  ASSERT_EQ(gw, static_cast<int>(w));
  ASSERT_EQ(gh, static_cast<int>(h));
  const ImageDifference d = difference(actual, golden);
  stbi_image_free(golden);
  if (d.fraction > 0.005) {
    write_png(name + ".actual.png", actual, w, h);
    write_png(name + ".diff.png", d.image, w, h);
  }
  EXPECT_LE(d.fraction, 0.005) << name << ": " << d.fraction * 100 << "% of the pixels differ by more than 16 (worst "
                               << d.worst << "); wrote " << name << ".actual.png and " << name << ".diff.png";
}

TEST_P(Rasters, AMeshInOtherUnitsOrFarFromTheOriginDrawsAndPicksAsAtUnitScale) {
  // float32 on the GPU: at an offset of 1e7 a unit mesh was noise, at 1e12 the normals' lengths overflowed
  // (black), at 1e-12 they underflowed (flat), and at 1e-20 the camera's floor of 1e-12 lost the mesh.
  const arap::Mesh unit = asset("cactus.obj");
  const int w = 160, h = 120;
  const Box box = box_of(unit);
  const std::vector<uint8_t> reference = scene(unit, w, h).render(default_camera(box.lo, box.hi), false, {1, 1, 1}, GetParam());
  struct Placement {
    double scale;
    glm::dvec3 offset;
  };
  for (const Placement& at : {Placement{1e12, {0, 0, 0}}, Placement{1e-12, {0, 0, 0}}, Placement{1e-20, {0, 0, 0}},
                              Placement{1.0, {1e7, -2e7, 3e7}}, Placement{1e-3, {5e6, 4e5, 0}}}) {
    arap::Mesh m = unit;
    for (int v = 0; v < m.vertex_count(); ++v)
      for (int k = 0; k < 3; ++k) m.positions(v, k) = m.positions(v, k) * at.scale + at.offset[k];
    const Box placed = box_of(m);
    const Camera camera = default_camera(placed.lo, placed.hi);
    Scene& s = scene(m, w, h);
    const std::string name = "placed_" + std::to_string(at.scale) + "_" + std::to_string(at.offset.x);
    const ImageDifference d = difference(s.render(camera, false, {1, 1, 1}, GetParam()), reference.data());
    if (d.fraction > 0.005) write_png(name + ".diff.png", d.image, w, h);
    EXPECT_LE(d.fraction, 0.005) << "scale " << at.scale << ", offset " << at.offset.x << ": " << d.fraction * 100
                                 << "% of the pixels differ by more than 16 (worst " << d.worst << ")";
    // The pick through the image's centre meets the surface where a double-precision ray cast does.
    const Ray ray = camera.ray(0.5 * w, 0.5 * h, w, h);
    ctx().immediate_submit([&](VkCommandBuffer c) { s.renderer.record_pick(c, 0, ray, false); });
    const PickResult g = s.renderer.pick_result(0);
    const test::RayHit cpu = test::cast_ray(m.positions, m.triangles, {ray.origin.x, ray.origin.y, ray.origin.z},
                                            {ray.direction.x, ray.direction.y, ray.direction.z});
    ASSERT_TRUE(g.hit && cpu.triangle >= 0) << "scale " << at.scale;
    const double size = glm::length(placed.hi - placed.lo);
    EXPECT_NEAR(g.depth, cpu.t, 1e-5 * size) << "scale " << at.scale << ", offset " << at.offset.x;
    const glm::dvec3 expected = ray.origin + cpu.t * ray.direction;
    EXPECT_LT(glm::length(g.position - expected), 1e-5 * size) << "scale " << at.scale << ", offset " << at.offset.x;
  }
}

// The goldens of the hardware raster keep their names; the compute raster's end in _compute.
std::string golden_name(const char* name, Raster raster) {
  return raster == Raster::hardware ? name : std::string(name) + "_compute";
}

TEST_P(Rasters, GoldenShaded) {
  const arap::Mesh m = asset("cactus.obj");
  const Box box = box_of(m);
  Scene& s = scene(m, 160, 120);
  compare_with_golden(s.render(default_camera(box.lo, box.hi), false, {1, 1, 1}, GetParam()), 160, 120,
                      golden_name("cactus_shaded", GetParam()));
}

TEST_P(Rasters, GoldenWireframe) {
  const arap::Mesh m = arap::make_icosphere(2);
  const Box box = box_of(m);
  Scene& s = scene(m, 160, 120);
  compare_with_golden(s.render(default_camera(box.lo, box.hi), true, {0.1f, 0.1f, 0.15f}, GetParam()), 160, 120,
                      golden_name("icosphere_wireframe", GetParam()));
}

TEST_P(Rasters, GoldenConstraintColours) {
  const arap::Mesh m = asset("cactus.obj");
  const Box box = box_of(m);
  Scene& s = scene(m, 160, 120);
  uint32_t* flags = s.renderer.flags(0);
  for (int v = 0; v < m.vertex_count(); ++v) {
    if (m.positions(v, 1) < 0.1) flags[v] = VERTEX_FIXED;
    else if (m.positions(v, 1) > 2.3) flags[v] = VERTEX_HANDLE;
    else if (m.positions(v, 0) < -0.8) flags[v] = VERTEX_SELECTED;
    else if (m.positions(v, 0) > 0.75) flags[v] = VERTEX_HOVERED;
  }
  compare_with_golden(s.render(default_camera(box.lo, box.hi), false, {1, 1, 1}, GetParam()), 160, 120,
                      golden_name("cactus_constraints", GetParam()));
}

TEST_P(Rasters, TimestampsArePositive) {
  const arap::Mesh m = asset("cactus.obj");
  const Box box = box_of(m);
  Scene& s = scene(m, 100, 100);
  s.render(default_camera(box.lo, box.hi), true, {1, 1, 1}, GetParam());
  const PassTimes t = s.renderer.pass_times(0);
  EXPECT_GT(t.normals_ms, 0.0);
  EXPECT_GT(t.mesh_ms, 0.0);
  EXPECT_GE(t.pick_ms, 0.0);
  if (GetParam() == Raster::compute) EXPECT_GT(t.raster_ms, 0.0);
  else EXPECT_EQ(t.raster_ms, 0.0);
}

// A unit square facing the camera, textured with the quirks' 2x2 image (rows from the top: red, blue / lime,
// red): where each quadrant's centre lands, the texel the OBJ convention (v up) puts there, in both rasters.
// Triangle B, the upper left, can take coordinates shifted by half the image across: corners of one vertex
// with different coordinates (a seam), which an indexed draw of per-vertex attributes could not show.
TEST_P(Rasters, ATextureShowsItsTexelsTheRightWayUpAndCornersKeepTheirOwnCoordinates) {
  arap::Mesh square;
  square.positions.resize(4, 3);
  square.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  square.triangles.resize(2, 3);
  square.triangles << 0, 1, 2, 0, 2, 3;
  const arap::LoadedMesh quirks = arap::load_mesh(arap::test::source_dir() / "tests/data/quirks/uv-normals-groups-materials.obj");
  ASSERT_NE(quirks.texture, nullptr);
  const int w = 120, h = 120;
  Camera camera;
  camera.target = {0.5, 0.5, 0};
  camera.eye = {0.5, 0.5, 2.5};
  camera.up = {0, 1, 0};
  camera.fov_y_degrees = 30;
  fit_clip_planes(camera, {0, 0, 0}, {1, 1, 0});
  // The pixel of square point (x, y): the camera looks straight at the centre.
  const double half = 2.5 * std::tan(M_PI / 12);
  const auto pixel = [&](double x, double y) {
    return std::pair<int, int>{static_cast<int>((0.5 + (x - 0.5) / (2 * half)) * w), static_cast<int>((0.5 - (y - 0.5) / (2 * half)) * h)};
  };
  Scene& s = scene(square, w, h);
  for (const bool shifted : {false, true}) {
    arap::CornerUvs uvs(2, 6);
    uvs << 0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1;
    if (shifted) uvs.row(1) += Eigen::Matrix<float, 1, 6>(0.5f, 0, 0.5f, 0, 0.5f, 0);
    ASSERT_TRUE(s.renderer.set_texture(quirks.texture.get(), uvs));
    for (const bool wireframe : {false, true}) {
      DrawSettings draw;
      draw.raster = GetParam();
      draw.extent = s.target.extent();
      draw.look_through(camera, 1.0);
      draw.wireframe = wireframe;
      draw.texture = true;
      s.target.render(mesh_frame(s.renderer, draw), {1, 1, 1});
      const std::vector<uint8_t>& image = s.target.pixels();
      // The dominant channel near each quadrant's centre (off the diagonal, which the wireframe draws): 0
      // red, 1 green, 2 blue; the filter mixes in a tenth of the neighbouring texels.
      const auto channel = [&](double x, double y) {
        const auto [px, py] = pixel(x, y);
        const uint8_t* p = &image[4 * (static_cast<std::size_t>(py) * w + static_cast<std::size_t>(px))];
        const int best = static_cast<int>(std::max_element(p, p + 3) - p);
        for (int k = 0; k < 3; ++k) {
          if (k != best && p[k] > 90) return -1;  // a mixture, not one texel
        }
        return p[best] > 180 ? best : -1;
      };
      const std::string what = std::string(shifted ? "shifted" : "plain") + (wireframe ? ", wireframe" : "");
      EXPECT_EQ(channel(0.25, 0.75), shifted ? 2 : 0) << what << ": top left, in B";
      EXPECT_EQ(channel(0.8, 0.7), 2) << what << ": top right, in A (x > y)";
      EXPECT_EQ(channel(0.3, 0.2), 1) << what << ": bottom left, in A";
      EXPECT_EQ(channel(0.75, 0.25), 0) << what << ": bottom right, in A";
    }
  }
  // Without the texture in the settings, one surface colour; with none set, the same.
  DrawSettings plain;
  plain.raster = GetParam();
  plain.extent = s.target.extent();
  plain.look_through(camera, 1.0);
  for (const bool set : {true, false}) {
    if (!set) {
      ASSERT_TRUE(s.renderer.set_texture(nullptr, {}));
    }
    plain.texture = !set;
    s.target.render(mesh_frame(s.renderer, plain), {1, 1, 1});
    const auto [px, py] = pixel(0.75, 0.75);
    const uint8_t* p = &s.target.pixels()[4 * (static_cast<std::size_t>(py) * w + static_cast<std::size_t>(px))];
    EXPECT_LT(std::abs(int(p[0]) - int(p[2])), 20) << "grey, not blue";
  }
  // A checker of one-pixel red and blue squares, 256 across, drawn about 60 pixels across: the mip chain (and,
  // in the compute raster, the coordinates' gradients) average it to purple rather than alias it.
  arap::TextureImage checker;
  checker.width = checker.height = 256;
  checker.rgba.resize(4 * 256 * 256);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      std::uint8_t* t = &checker.rgba[4 * static_cast<std::size_t>(256 * y + x)];
      t[0] = (x + y) % 2 ? 255 : 0, t[1] = 0, t[2] = (x + y) % 2 ? 0 : 255, t[3] = 255;
    }
  arap::CornerUvs whole(2, 6);
  whole << 0, 0, 1, 0, 1, 1, 0, 0, 1, 1, 0, 1;
  ASSERT_TRUE(s.renderer.set_texture(&checker, whole));
  plain.texture = true;
  s.target.render(mesh_frame(s.renderer, plain), {1, 1, 1});
  int purple = 0, samples = 0;
  for (double y = 0.1; y < 0.95; y += 0.1)
    for (double x = 0.05; x < 0.95; x += 0.1, ++samples) {
      const auto [px, py] = pixel(x, y);
      const uint8_t* p = &s.target.pixels()[4 * (static_cast<std::size_t>(py) * w + static_cast<std::size_t>(px))];
      purple += std::abs(int(p[0]) - int(p[2])) < 40 && p[0] > 60;
    }
  EXPECT_GE(purple, samples - 2) << "of " << samples;
  // Coordinates for another mesh, or an image larger than the device draws, are refused.
  EXPECT_FALSE(s.renderer.set_texture(quirks.texture.get(), arap::CornerUvs(3, 6)));
  arap::TextureImage wide = *quirks.texture;
  wide.width = static_cast<int>(ctx().properties().limits.maxImageDimension2D) + 1;
  wide.rgba.resize(4 * static_cast<std::size_t>(wide.width) * 2);
  EXPECT_FALSE(s.renderer.set_texture(&wide, arap::CornerUvs::Zero(2, 6)));
}

INSTANTIATE_TEST_SUITE_P(Both, Rasters, ::testing::ValuesIn(rasters),
                         [](const ::testing::TestParamInfo<Raster>& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace engine

namespace engine {
namespace {

// The fixture turns on synchronization validation with the core checks: two fills of one buffer with no
// barrier between them are a write-after-write hazard, which it must report (so the other tests' silence
// means something).
TEST(SyncValidation, IsOnAndReportsAHazard) {
  auto log = std::make_shared<vk::ValidationLog>();
  vk::ContextOptions options;
  options.validation = true;
  options.log = log;
  vk::Context ctx(options);
  {
    vk::Buffer buffer(ctx, 256, VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    ctx.immediate_submit([&](VkCommandBuffer c) {
      vkCmdFillBuffer(c, buffer.handle(), 0, 256, 1u);
      vkCmdFillBuffer(c, buffer.handle(), 0, 256, 2u);
    });
  }
  bool hazard = false;
  for (const auto& m : log->messages) hazard |= m.find("SYNC-HAZARD-WRITE-AFTER-WRITE") != std::string::npos;
  EXPECT_TRUE(hazard) << "no SYNC-HAZARD-WRITE-AFTER-WRITE among " << log->messages.size() << " messages";
}

// vk::live_objects() counts what the owners hold: a buffer is two objects (its memory and itself), an
// image three (with its view); all go back at destruction, moved or not.
TEST(LiveObjects, CountWhatTheOwnersHold) {
  vk::ContextOptions options;
  options.validation = true;
  vk::Context ctx(options);
  const long base = vk::live_objects();
  {
    vk::Buffer a(ctx, 64, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    EXPECT_EQ(vk::live_objects(), base + 2);
    vk::Buffer b = std::move(a);
    EXPECT_EQ(vk::live_objects(), base + 2);
    vk::Image image(ctx, {8, 8}, VK_FORMAT_R8G8B8A8_UNORM, VK_IMAGE_USAGE_SAMPLED_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
    EXPECT_EQ(vk::live_objects(), base + 5);
    vk::Fence fence = vk::make_fence(ctx.device(), false);
    EXPECT_EQ(vk::live_objects(), base + 6);
  }
  EXPECT_EQ(vk::live_objects(), base);
}

// immediate_submit reuses its command buffer and fence (the validation layer keeps state for every command
// buffer ever allocated, which grew a long offscreen run); a nested call takes another pair.
TEST(LiveObjects, ImmediateSubmitReusesItsCommandBuffers) {
  vk::ContextOptions options;
  options.validation = true;
  vk::Context ctx(options);
  std::vector<VkCommandBuffer> used, nested;
  ctx.immediate_submit([&](VkCommandBuffer c) { used.push_back(c); });
  const long after_first = vk::live_objects();
  for (int i = 0; i < 50; ++i) ctx.immediate_submit([&](VkCommandBuffer c) { used.push_back(c); });
  ctx.immediate_submit([&](VkCommandBuffer c) {
    used.push_back(c);
    ctx.immediate_submit([&](VkCommandBuffer d) { nested.push_back(d); });
  });
  ctx.immediate_submit([&](VkCommandBuffer c) { used.push_back(c); });
  for (VkCommandBuffer c : used) EXPECT_EQ(c, used.front());
  ASSERT_EQ(nested.size(), 1u);
  EXPECT_NE(nested.front(), used.front());
  EXPECT_EQ(vk::live_objects(), after_first + 2) << "the nested call's pair is kept for the next nesting";
  EXPECT_EQ(ctx.validation_errors() + ctx.validation_warnings(), 0);
}

}  // namespace
}  // namespace engine
