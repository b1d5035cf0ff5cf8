#include "engine/render/offscreen.h"

#include <fmt/format.h>
#include <stb_image_write.h>

#include <cstring>
#include <stdexcept>

#include "arap/error.h"
#include "arap/mesh_io.h"
#include "engine/vk/barrier.h"
#include "engine/vk/pipeline.h"

namespace engine {

constexpr VkFormat colour_format = VK_FORMAT_R8G8B8A8_UNORM;

OffscreenTarget::OffscreenTarget(const vk::Context& ctx, uint32_t width, uint32_t height) : ctx_(ctx), extent_{width, height} {
  if (width == 0 || height == 0 || width > 16384 || height > 16384)
    throw std::invalid_argument(fmt::format("image size {}x{} is out of range (1 to 16384)", width, height));
  colour_ = vk::Image(ctx, extent_, colour_format,
                      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                      VK_IMAGE_ASPECT_COLOR_BIT);
  depth_ = vk::Image(ctx, extent_, vk::depth_format, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
  render_pass_ = vk::make_render_pass(ctx.device(), colour_format, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
  load_pass_ = vk::make_render_pass(ctx.device(), colour_format, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, true);
  framebuffer_ = vk::make_framebuffer(ctx.device(), render_pass_, {colour_.view(), depth_.view()}, extent_);
  readback_ = vk::Buffer(ctx, VkDeviceSize{width} * height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
}

OffscreenTarget::~OffscreenTarget() { vkDeviceWaitIdle(ctx_.device()); }  // the owners release the rest

void OffscreenTarget::render(const FrameRecorder& recorder, const std::array<float, 3>& background, bool readback) {
  ctx_.immediate_submit([&](VkCommandBuffer cmd) {
    record_frame(cmd, 0, recorder, {render_pass_, load_pass_, framebuffer_, {colour_.handle(), colour_format, extent_}},
                 background);
    if (!readback) return;
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {extent_.width, extent_.height, 1};
    vkCmdCopyImageToBuffer(cmd, colour_.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback_.handle(), 1, &region);
    vk::buffer_barrier(cmd, readback_.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                       {VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT});
  });
  if (!readback) return;
  pixels_.resize(static_cast<std::size_t>(extent_.width) * extent_.height * 4);
  std::memcpy(pixels_.data(), readback_.mapped(), pixels_.size());
}

bool OffscreenTarget::draw_frame(const FrameRecorder& recorder, const std::array<float, 3>& background) {
  render(recorder, background);
  return true;
}

void require_png_name(const std::string& path) {
  if (arap::lowercase_extension(path) != ".png")
    throw arap::Error(fmt::format("{}: a screenshot is a PNG: choose a name ending in .png", path));
}

void write_png(const std::string& path, const std::vector<uint8_t>& rgba, uint32_t width, uint32_t height) {
  if (rgba.size() != static_cast<std::size_t>(width) * height * 4) throw std::runtime_error("write_png: wrong pixel count");
  const std::string tmp = path + ".tmp.png";
  if (!stbi_write_png(tmp.c_str(), static_cast<int>(width), static_cast<int>(height), 4, rgba.data(),
                      static_cast<int>(width) * 4))
    throw arap::Error(fmt::format("{}: cannot write the PNG: {}", path, std::strerror(errno)));  // a user's path
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    std::remove(tmp.c_str());
    throw arap::Error(fmt::format("{}: cannot write the PNG: {}", path, std::strerror(error)));
  }
}

}  // namespace engine
