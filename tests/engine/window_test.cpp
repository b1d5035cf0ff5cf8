// A real window under Xvfb: open, draw, resize, minimise, restore, screenshot the swapchain image, close,
// with the validation layers on and no message; with either raster (the compute one writes the image's
// bytes itself, in the swapchain's B, G, R, A order).
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include "arap/diagnostics.h"
#include "arap/generate.h"
#include "engine/render/mesh_renderer.h"
#include "engine/render/offscreen.h"
#include "engine/render/swapchain.h"

namespace engine {
namespace {

class Window : public ::testing::TestWithParam<Raster> {};

TEST_P(Window, OpenResizeMinimiseRestoreClose) {
  auto log = std::make_shared<vk::ValidationLog>();
  {
    engine::Window window(320, 240, "arap window test");
    vk::ContextOptions options;
    options.validation = true;
    options.log = log;
    options.instance_extensions = engine::Window::instance_extensions();
    options.swapchain = true;
    options.make_surface = [&](VkInstance instance) { return window.create_surface(instance); };
    vk::Context ctx(options);
    SwapchainTarget target(ctx, window);
    ASSERT_TRUE(target.can_fill());
    const arap::Mesh mesh = arap::make_icosphere(2);
    MeshRenderer renderer(ctx, target.render_pass(), mesh);
    const arap::MeshStats s = arap::compute_stats(mesh);
    const Camera camera =
        default_camera({s.bbox_min.x(), s.bbox_min.y(), s.bbox_min.z()}, {s.bbox_max.x(), s.bbox_max.y(), s.bbox_max.z()});
    auto draw = [&] {
      const VkExtent2D e = target.extent();
      DrawSettings settings;
      settings.raster = GetParam();
      settings.extent = e;
      settings.look_through(camera, e.height > 0 ? static_cast<double>(e.width) / e.height : 1.0);
      glfwPollEvents();
      return target.draw_frame(mesh_frame(renderer, settings), {51 / 255.0f, 77 / 255.0f, 102 / 255.0f});
    };
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(draw());
    EXPECT_EQ(target.extent().width, 320u);

    glfwSetWindowSize(window.handle(), 400, 300);
    for (int i = 0; i < 20 && target.extent().width != 400u; ++i) draw();
    EXPECT_EQ(target.extent().width, 400u);
    EXPECT_EQ(target.extent().height, 300u);

    glfwIconifyWindow(window.handle());
    for (int i = 0; i < 10; ++i) draw();  // drawn or skipped, never an error
    glfwRestoreWindow(window.handle());
    for (int i = 0; i < 10; ++i) draw();

    target.request_screenshot();
    for (int i = 0; i < 4 && !target.has_screenshot(); ++i) draw();
    ASSERT_TRUE(target.has_screenshot());
    const auto& shot = target.screenshot();
    const VkExtent2D e = target.screenshot_extent();
    write_png(std::string("window_test_") + to_string(GetParam()) + ".png", shot, e.width, e.height);
    const std::size_t centre = (static_cast<std::size_t>(e.height / 2) * e.width + e.width / 2) * 4;
    EXPECT_NE(shot[centre + 2], 102) << "the centre shows the mesh, not the background";
    EXPECT_EQ(shot[0], 51);  // a corner shows the background exactly (0.2 * 255)
    EXPECT_EQ(shot[1], 77);
    EXPECT_EQ(shot[2], 102);
    EXPECT_GE(target.swapchain_rebuilds(), 2);
    glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
    EXPECT_TRUE(window.should_close());
  }
  EXPECT_EQ(log->errors.load(), 0);
  EXPECT_EQ(log->warnings.load(), 0);
  for (const auto& m : log->messages) ADD_FAILURE() << m;
}

INSTANTIATE_TEST_SUITE_P(Rasters, Window, ::testing::Values(Raster::hardware, Raster::compute),
                         [](const ::testing::TestParamInfo<Raster>& info) { return std::string(to_string(info.param)); });

}  // namespace
}  // namespace engine
