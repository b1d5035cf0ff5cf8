#include "engine/render/swapchain.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "engine/vk/barrier.h"
#include "engine/vk/check.h"
#include "engine/vk/pipeline.h"

namespace engine {

SwapchainTarget::SwapchainTarget(const vk::Context& ctx, const Window& window) : ctx_(ctx), window_(window) {
  if (ctx.surface() == VK_NULL_HANDLE)
    throw std::invalid_argument("SwapchainTarget needs a context made with the window's surface");
  uint32_t count = 0;
  VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physical_device(), ctx.surface(), &count, nullptr));
  std::vector<VkSurfaceFormatKHR> formats(count);
  VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physical_device(), ctx.surface(), &count, formats.data()));
  // UNORM, as offscreen: the same shader output gives the same pixel values in both targets.
  format_ = formats.empty() ? VK_FORMAT_B8G8R8A8_UNORM : formats[0].format;
  for (const auto& f : formats)
    if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) format_ = f.format;

  render_pass_ = vk::make_render_pass(ctx.device(), format_, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
  load_pass_ = vk::make_render_pass(ctx.device(), format_, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, true);
  for (Frame& f : frames_) {
    f.cmd = vk::CommandBuffer(ctx.device(), ctx.command_pool());
    f.done = vk::make_fence(ctx.device(), true);
    f.acquired = vk::make_semaphore(ctx.device());
  }
  rebuild();
}

SwapchainTarget::~SwapchainTarget() {
  vkDeviceWaitIdle(ctx_.device());
  for (Frame& f : frames_) {
    for (auto& d : f.deferred) d();
    f.deferred.clear();
  }
  destroy_swapchain();
}  // the owners release the rest, frames first

void SwapchainTarget::destroy_swapchain() {
  // Views and framebuffers of the swapchain's images go before the swapchain itself.
  framebuffers_.clear();
  views_.clear();
  rendered_.clear();
  images_.clear();
  depth_.reset();
  swapchain_.reset();
}

bool SwapchainTarget::rebuild() {
  VkDevice device = ctx_.device();
  VkSurfaceCapabilitiesKHR caps;
  VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(ctx_.physical_device(), ctx_.surface(), &caps));
  VkExtent2D extent = caps.currentExtent;
  if (extent.width == UINT32_MAX) extent = window_.framebuffer_extent();
  extent.width = std::clamp(extent.width, caps.minImageExtent.width, caps.maxImageExtent.width);
  extent.height = std::clamp(extent.height, caps.minImageExtent.height, caps.maxImageExtent.height);
  if (extent.width == 0 || extent.height == 0 || window_.framebuffer_extent().width == 0) return false;  // minimised
  vkDeviceWaitIdle(device);  // the old swapchain's images may still be in use
  for (Frame& f : frames_) {
    for (auto& d : f.deferred) d();
    f.deferred.clear();
  }
  VkSwapchainCreateInfoKHR info{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  info.surface = ctx_.surface();
  info.minImageCount = std::max(caps.minImageCount, 2u);
  if (caps.maxImageCount > 0) info.minImageCount = std::min(info.minImageCount + 1, caps.maxImageCount);
  info.imageFormat = format_;
  info.imageColorSpace = VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
  info.imageExtent = extent;
  info.imageArrayLayers = 1;
  // Transfer source for screenshots, destination for the compute raster's image.
  info.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
                    (caps.supportedUsageFlags & (VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT));
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  can_fill_ = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT) &&
              (format_ == VK_FORMAT_B8G8R8A8_UNORM || format_ == VK_FORMAT_R8G8B8A8_UNORM);
  info.preTransform = caps.currentTransform;
  info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  if (!(caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR))
    info.compositeAlpha = VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR;
  info.presentMode = VK_PRESENT_MODE_FIFO_KHR;  // always available; the frame rate follows the display
  info.clipped = VK_TRUE;
  info.oldSwapchain = swapchain_;
  VkSwapchainKHR created = VK_NULL_HANDLE;
  const VkResult r = vkCreateSwapchainKHR(device, &info, nullptr, &created);
  destroy_swapchain();  // the old one is retired either way
  if (r != VK_SUCCESS) throw_vulkan_error("vkCreateSwapchainKHR", r, __FILE__, __LINE__);
  swapchain_ = vk::Swapchain(device, created);
  extent_ = extent;
  uint32_t count = 0;
  VK_CHECK(vkGetSwapchainImagesKHR(device, swapchain_, &count, nullptr));
  images_.resize(count);
  VK_CHECK(vkGetSwapchainImagesKHR(device, swapchain_, &count, images_.data()));
  depth_ = vk::Image(ctx_, extent_, vk::depth_format, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
  for (VkImage image : images_) {
    views_.push_back(vk::make_image_view(device, image, format_, VK_IMAGE_ASPECT_COLOR_BIT));
    framebuffers_.push_back(vk::make_framebuffer(device, render_pass_, {views_.back(), depth_.view()}, extent_));
    rendered_.push_back(vk::make_semaphore(device));
  }
  stale_ = false;
  ++rebuilds_;
  return true;
}

void SwapchainTarget::wait_frame(Frame& f) {
  const VkFence done = f.done;
  VK_CHECK(vkWaitForFences(ctx_.device(), 1, &done, VK_TRUE, UINT64_MAX));
  for (auto& d : f.deferred) d();
  f.deferred.clear();
  if (f.screenshot_pending) {
    const VkExtent2D e = f.screenshot_extent;
    screenshot_.resize(static_cast<std::size_t>(e.width) * e.height * 4);
    const auto* src = f.readback.as<uint8_t>();
    const bool bgra = format_ == VK_FORMAT_B8G8R8A8_UNORM || format_ == VK_FORMAT_B8G8R8A8_SRGB;
    for (std::size_t i = 0; i < screenshot_.size(); i += 4) {
      screenshot_[i] = src[i + (bgra ? 2 : 0)];
      screenshot_[i + 1] = src[i + 1];
      screenshot_[i + 2] = src[i + (bgra ? 0 : 2)];
      screenshot_[i + 3] = 255;
    }
    screenshot_extent_ = e;
    f.screenshot_pending = false;
  }
}

void SwapchainTarget::defer(std::function<void()> destroy) { frames_[frame_].deferred.push_back(std::move(destroy)); }

bool SwapchainTarget::draw_frame(const FrameRecorder& recorder, const std::array<float, 3>& background) {
  const VkExtent2D window_extent = window_.framebuffer_extent();
  if (window_extent.width == 0 || window_extent.height == 0) return false;  // minimised
  if ((stale_ || window_extent.width != extent_.width || window_extent.height != extent_.height) && !rebuild()) return false;
  Frame& f = frames_[frame_];
  wait_frame(f);
  uint32_t image = 0;
  VkResult r = vkAcquireNextImageKHR(ctx_.device(), swapchain_, UINT64_MAX, f.acquired, VK_NULL_HANDLE, &image);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    stale_ = true;
    return false;
  }
  if (r != VK_SUCCESS && r != VK_SUBOPTIMAL_KHR) throw_vulkan_error("vkAcquireNextImageKHR", r, __FILE__, __LINE__);
  if (r == VK_SUBOPTIMAL_KHR) stale_ = true;  // present this one, rebuild before the next
  const VkFence done = f.done;
  VK_CHECK(vkResetFences(ctx_.device(), 1, &done));
  VK_CHECK(vkResetCommandBuffer(f.cmd, 0));
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(f.cmd, &begin));
  record_frame(f.cmd, frame_, recorder, {render_pass_, load_pass_, framebuffers_[image], {images_[image], format_, extent_}},
               background);
  if (screenshot_requested_) {
    const VkDeviceSize bytes = VkDeviceSize{extent_.width} * extent_.height * 4;
    if (f.readback.size() != bytes) f.readback = vk::Buffer(ctx_, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    vk::image_barrier(f.cmd, images_[image], VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR,
                      VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                      {VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT},
                      {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT});
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {extent_.width, extent_.height, 1};
    vkCmdCopyImageToBuffer(f.cmd, images_[image], VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, f.readback.handle(), 1, &region);
    vk::image_barrier(f.cmd, images_[image], VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                      VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT},
                      {VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0});
    f.screenshot_pending = true;
    f.screenshot_extent = extent_;
    screenshot_requested_ = false;
  }
  VK_CHECK(vkEndCommandBuffer(f.cmd));
  // The image is first written by the render pass, or by the fill's transfer.
  const VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  const VkSemaphore acquired = f.acquired, rendered = rendered_[image];
  const VkCommandBuffer cmd = f.cmd;
  const VkSwapchainKHR swapchain = swapchain_;
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.waitSemaphoreCount = 1;
  submit.pWaitSemaphores = &acquired;
  submit.pWaitDstStageMask = &wait_stage;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &cmd;
  submit.signalSemaphoreCount = 1;
  submit.pSignalSemaphores = &rendered;
  VK_CHECK(vkQueueSubmit(ctx_.queue(), 1, &submit, f.done));
  VkPresentInfoKHR present{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  present.waitSemaphoreCount = 1;
  present.pWaitSemaphores = &rendered;
  present.swapchainCount = 1;
  present.pSwapchains = &swapchain;
  present.pImageIndices = &image;
  r = vkQueuePresentKHR(ctx_.queue(), &present);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) stale_ = true;
  else if (r != VK_SUCCESS) throw_vulkan_error("vkQueuePresentKHR", r, __FILE__, __LINE__);
  frame_ = (frame_ + 1) % 2;
  return true;
}

}  // namespace engine
