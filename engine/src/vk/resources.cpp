#include "engine/vk/resources.h"

#include <algorithm>
#include <cstring>

#include "engine/vk/barrier.h"
#include "engine/vk/check.h"
#include "engine/vk/owned.h"

namespace engine::vk {

namespace {

VkDeviceMemory allocate(const Context& ctx, const VkMemoryRequirements& req, VkMemoryPropertyFlags properties) {
  VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = ctx.memory_type(req.memoryTypeBits, properties);
  VkDeviceMemory memory;
  VK_CHECK(vkAllocateMemory(ctx.device(), &alloc, nullptr, &memory));
  ++live_objects();
  return memory;
}

}  // namespace

Buffer::Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible)
    : device_(ctx.device()), size_(size) {
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = size > 0 ? size : 16;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VK_CHECK(vkCreateBuffer(device_, &info, nullptr, &buffer_));
  ++live_objects();
  try {  // a constructor that throws runs no destructor: release by hand
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(device_, buffer_, &req);
    memory_ = allocate(ctx, req,
                       host_visible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                    : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    VK_CHECK(vkBindBufferMemory(device_, buffer_, memory_, 0));
    if (host_visible) VK_CHECK(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
  } catch (...) {
    reset();
    throw;
  }
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    reset();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    size_ = std::exchange(o.size_, 0);
    mapped_ = std::exchange(o.mapped_, nullptr);
  }
  return *this;
}

void Buffer::reset() {
  if (device_ == VK_NULL_HANDLE) return;
  if (buffer_ != VK_NULL_HANDLE) vkDestroyBuffer(device_, buffer_, nullptr), --live_objects();
  if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr), --live_objects();  // unmaps too
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
  device_ = VK_NULL_HANDLE;
}

Image::Image(const Context& ctx, VkExtent2D extent, VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect,
             uint32_t mips)
    : device_(ctx.device()), format_(format), extent_(extent), mips_(mips) {
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {extent.width, extent.height, 1};
  info.mipLevels = mips;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VK_CHECK(vkCreateImage(device_, &info, nullptr, &image_));
  ++live_objects();
  try {
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(device_, image_, &req);
    memory_ = allocate(ctx, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    VK_CHECK(vkBindImageMemory(device_, image_, memory_, 0));
    VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.image = image_;
    view.viewType = VK_IMAGE_VIEW_TYPE_2D;
    view.format = format;
    view.subresourceRange = {aspect, 0, mips, 0, 1};
    VK_CHECK(vkCreateImageView(device_, &view, nullptr, &view_));
    ++live_objects();
  } catch (...) {
    reset();
    throw;
  }
}

Image& Image::operator=(Image&& o) noexcept {
  if (this != &o) {
    reset();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    image_ = std::exchange(o.image_, VK_NULL_HANDLE);
    view_ = std::exchange(o.view_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    format_ = o.format_;
    extent_ = o.extent_;
    mips_ = o.mips_;
  }
  return *this;
}

void Image::reset() {
  if (device_ == VK_NULL_HANDLE) return;
  if (view_ != VK_NULL_HANDLE) vkDestroyImageView(device_, view_, nullptr), --live_objects();
  if (image_ != VK_NULL_HANDLE) vkDestroyImage(device_, image_, nullptr), --live_objects();
  if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr), --live_objects();
  view_ = VK_NULL_HANDLE;
  image_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  device_ = VK_NULL_HANDLE;
}

Buffer upload_buffer(const Context& ctx, const void* data, VkDeviceSize size, VkBufferUsageFlags usage) {
  Buffer staging(ctx, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  if (size > 0) std::memcpy(staging.mapped(), data, size);
  Buffer target(ctx, size, usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  if (size > 0)
    ctx.immediate_submit([&](VkCommandBuffer cmd) {
      VkBufferCopy region{0, 0, size};
      vkCmdCopyBuffer(cmd, staging.handle(), target.handle(), 1, &region);
    });
  return target;
}

Image upload_texture(const Context& ctx, int width, int height, const std::uint8_t* rgba) {
  constexpr VkFormat format = VK_FORMAT_R8G8B8A8_UNORM;
  VkFormatProperties props;
  vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &props);
  constexpr VkFormatFeatureFlags blit =
      VK_FORMAT_FEATURE_BLIT_SRC_BIT | VK_FORMAT_FEATURE_BLIT_DST_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT;
  const bool chain = (props.optimalTilingFeatures & blit) == blit;
  uint32_t mips = 1;
  while (chain && (std::max(width, height) >> mips) > 0) ++mips;
  const VkDeviceSize size = VkDeviceSize{4} * static_cast<VkDeviceSize>(width) * static_cast<VkDeviceSize>(height);
  Buffer staging(ctx, size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  std::memcpy(staging.mapped(), rgba, size);
  Image image(ctx, {static_cast<uint32_t>(width), static_cast<uint32_t>(height)}, format,
              VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
              VK_IMAGE_ASPECT_COLOR_BIT, mips);
  constexpr Scope none{VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0}, write{VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                  read{VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT},
                  shaders{VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT};
  constexpr VkImageAspectFlags colour = VK_IMAGE_ASPECT_COLOR_BIT;
  ctx.immediate_submit([&](VkCommandBuffer cmd) {
    image_barrier(cmd, image.handle(), colour, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, none, write, 0, mips);
    VkBufferImageCopy region{};
    region.imageSubresource = {colour, 0, 0, 1};
    region.imageExtent = {static_cast<uint32_t>(width), static_cast<uint32_t>(height), 1};
    vkCmdCopyBufferToImage(cmd, staging.handle(), image.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    // Each level from the one above, halved with a linear filter.
    int32_t w = width, h = height;
    for (uint32_t level = 1; level < mips; ++level) {
      image_barrier(cmd, image.handle(), colour, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, write,
                    read, level - 1);
      VkImageBlit b{};
      b.srcSubresource = {colour, level - 1, 0, 1};
      b.srcOffsets[1] = {w, h, 1};
      w = std::max(w / 2, 1), h = std::max(h / 2, 1);
      b.dstSubresource = {colour, level, 0, 1};
      b.dstOffsets[1] = {w, h, 1};
      vkCmdBlitImage(cmd, image.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, image.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                     1, &b, VK_FILTER_LINEAR);
      image_barrier(cmd, image.handle(), colour, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, read,
                    shaders, level - 1);
    }
    image_barrier(cmd, image.handle(), colour, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, write,
                  shaders, mips - 1);
  });
  return image;
}

}  // namespace engine::vk
