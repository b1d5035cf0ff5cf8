#pragma once
// The two places a frame goes, behind one interface: an offscreen image (headless rendering, tests,
// `arap render`) and a window's swapchain (the editor). Both use a classic render pass with one colour
// and one depth attachment, which Dear ImGui 1.86's Vulkan backend needs.
#include <vulkan/vulkan.h>

#include <array>
#include <functional>

namespace engine {

// The image a frame draws into.
struct FrameImage {
  VkImage image = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;  // R8G8B8A8_UNORM or B8G8R8A8_UNORM where a fill is allowed
  VkExtent2D extent{0, 0};
  std::array<float, 3> background{};  // the frame's clear colour, for the pixels a fill leaves uncovered
};

struct FrameRecorder {
  std::function<void(VkCommandBuffer, int frame)> before_pass;  // compute work (normals, raster, pick)
  // Optional: writes the whole colour image by transfer (the compute raster's result), outside the render
  // pass, with the image in TRANSFER_DST_OPTIMAL layout; the render pass then keeps it instead of clearing.
  std::function<void(VkCommandBuffer, int frame, const FrameImage&)> fill;
  std::function<void(VkCommandBuffer, int frame)> in_pass;  // draws (the hardware raster, the overlay)
};

// How both targets record a frame: before_pass; fill (between two layout transitions) or nothing; the
// render pass (`load` after a fill, else `clear` to `background`) with viewport and scissor set; in_pass.
struct FramePasses {
  VkRenderPass clear = VK_NULL_HANDLE, load = VK_NULL_HANDLE;
  VkFramebuffer framebuffer = VK_NULL_HANDLE;
  FrameImage image;
};
void record_frame(VkCommandBuffer cmd, int frame, const FrameRecorder& recorder, const FramePasses& passes,
                  const std::array<float, 3>& background);

class RenderTarget {
 public:
  virtual ~RenderTarget() = default;
  virtual VkRenderPass render_pass() const = 0;
  virtual VkExtent2D extent() const = 0;
  // The frame-in-flight slot the next draw_frame records into (per-frame buffers are indexed by it).
  virtual int frame_index() const = 0;
  // Whether a recorder may fill the image by transfer (FrameRecorder::fill): an 8-bit UNORM RGBA or BGRA
  // image that accepts transfers. Without it the compute raster cannot draw here.
  virtual bool can_fill() const = 0;
  // Records and submits one frame cleared to `background` (0..1) unless the recorder fills it. False when
  // nothing was drawn (a minimised window); the caller simply tries again next time.
  virtual bool draw_frame(const FrameRecorder& recorder, const std::array<float, 3>& background) = 0;
};

}  // namespace engine
