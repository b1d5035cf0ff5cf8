#pragma once
// The two places a frame goes, behind one interface: an offscreen image (headless rendering, tests,
// `arap render`) and a window's swapchain (the editor). Both use a classic render pass with one colour
// and one depth attachment, which Dear ImGui 1.86's Vulkan backend needs.
#include <vulkan/vulkan.h>

#include <array>
#include <functional>

namespace engine {

struct FrameRecorder {
  std::function<void(VkCommandBuffer, int frame)> before_pass;  // compute work (normals, pick)
  std::function<void(VkCommandBuffer, int frame)> in_pass;      // draws
};

class RenderTarget {
 public:
  virtual ~RenderTarget() = default;
  virtual VkRenderPass render_pass() const = 0;
  virtual VkExtent2D extent() const = 0;
  // The frame-in-flight slot the next draw_frame records into (per-frame buffers are indexed by it).
  virtual int frame_index() const = 0;
  // Records and submits one frame cleared to `background` (0..1). False when nothing was drawn (a
  // minimised window); the caller simply tries again next time.
  virtual bool draw_frame(const FrameRecorder& recorder, const std::array<float, 3>& background) = 0;
};

}  // namespace engine
