#pragma once
// The offscreen target: a colour (RGBA8) and a depth image, a classic render pass (what Dear ImGui
// 1.86's Vulkan backend needs), and a readback of the colour image. Headless: no window, no display.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/render/target.h"
#include "engine/vk/owned.h"
#include "engine/vk/resources.h"

namespace engine {

class OffscreenTarget final : public RenderTarget {
 public:
  OffscreenTarget(const vk::Context& ctx, uint32_t width, uint32_t height);
  ~OffscreenTarget();
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;

  VkRenderPass render_pass() const override { return render_pass_; }
  VkExtent2D extent() const override { return extent_; }
  int frame_index() const override { return 0; }  // each frame completes before the next
  bool can_fill() const override { return true; }
  // Draws, copies the image out and waits: pixels() then holds it.
  bool draw_frame(const FrameRecorder& recorder, const std::array<float, 3>& background) override;

  // One frame (slot 0) as draw_frame, copied out unless `readback` is false (frame timing); waits for
  // completion.
  void render(const FrameRecorder& recorder, const std::array<float, 3>& background, bool readback = true);

  // The last frame's pixels: RGBA8, rows from the top.
  const std::vector<uint8_t>& pixels() const { return pixels_; }

 private:
  const vk::Context& ctx_;
  VkExtent2D extent_;
  vk::Image colour_, depth_;
  vk::RenderPass render_pass_, load_pass_;
  vk::Framebuffer framebuffer_;
  vk::Buffer readback_;
  std::vector<uint8_t> pixels_;
};

// Writes RGBA8 pixels as a PNG (stb_image_write); throws std::runtime_error naming the file on failure.
void write_png(const std::string& path, const std::vector<uint8_t>& rgba, uint32_t width, uint32_t height);
// Fails (arap::Error) for a name that does not end in .png: the editor's one path field may still hold the
// open mesh's name, which a screenshot would replace.
void require_png_name(const std::string& path);

}  // namespace engine
