#pragma once
// The window target: a swapchain with two frames in flight. It survives resizes, minimising (zero
// extent: frames are skipped until the window has a size again) and out-of-date or suboptimal results
// (the swapchain is rebuilt). Destruction of per-frame objects is deferred until that frame's fence has
// signalled, so nothing the GPU may still read is freed (Granite's and vulkan-guide's habit).
#include <functional>
#include <vector>

#include "engine/render/target.h"
#include "engine/render/window.h"
#include "engine/vk/owned.h"
#include "engine/vk/resources.h"

namespace engine {

class SwapchainTarget final : public RenderTarget {
 public:
  SwapchainTarget(const vk::Context& ctx, const Window& window);
  ~SwapchainTarget() override;
  SwapchainTarget(const SwapchainTarget&) = delete;
  SwapchainTarget& operator=(const SwapchainTarget&) = delete;

  VkRenderPass render_pass() const override { return render_pass_; }
  VkExtent2D extent() const override { return extent_; }
  int frame_index() const override { return frame_; }
  bool can_fill() const override { return can_fill_; }
  bool draw_frame(const FrameRecorder& recorder, const std::array<float, 3>& background) override;

  // Runs `destroy` once the frame being recorded now has finished on the GPU.
  void defer(std::function<void()> destroy);
  // The next frame's image is copied out as well; screenshot() then holds it (RGBA8, rows from the top).
  void request_screenshot() {
    screenshot_requested_ = true;
    screenshot_.clear();
  }
  bool has_screenshot() const { return !screenshot_.empty(); }
  const std::vector<uint8_t>& screenshot() const { return screenshot_; }
  VkExtent2D screenshot_extent() const { return screenshot_extent_; }
  int swapchain_rebuilds() const { return rebuilds_; }

 private:
  struct Frame {
    vk::CommandBuffer cmd;
    vk::Fence done;
    vk::Semaphore acquired;
    std::vector<std::function<void()>> deferred;
    vk::Buffer readback;  // the screenshot copy, when one was asked for
    bool screenshot_pending = false;
    VkExtent2D screenshot_extent{};
  };
  bool rebuild();  // false while the window has no size
  void destroy_swapchain();
  void wait_frame(Frame& f);

  const vk::Context& ctx_;
  const Window& window_;
  // Declared so that the reverse order destroys what depends on a thing before it.
  vk::Swapchain swapchain_;
  VkFormat format_ = VK_FORMAT_B8G8R8A8_UNORM;
  VkExtent2D extent_{0, 0};
  vk::RenderPass render_pass_, load_pass_;
  std::vector<VkImage> images_;  // owned by the swapchain
  std::vector<vk::ImageView> views_;
  std::vector<vk::Framebuffer> framebuffers_;
  std::vector<vk::Semaphore> rendered_;  // per swapchain image: presentation waits on it
  vk::Image depth_;
  Frame frames_[2];
  int frame_ = 0;
  bool stale_ = true;
  bool can_fill_ = false;
  int rebuilds_ = 0;
  bool screenshot_requested_ = false;
  std::vector<uint8_t> screenshot_;
  VkExtent2D screenshot_extent_{};
};

}  // namespace engine
