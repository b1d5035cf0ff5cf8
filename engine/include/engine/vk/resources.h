#pragma once
// Thin move-only owners of Vulkan objects. Buffers that the host writes are mapped for life (niagara's
// habit). Memory is one allocation per resource: the renderer has a handful of them.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <utility>

#include "engine/vk/context.h"

namespace engine::vk {

class Buffer {
 public:
  Buffer() = default;
  // host_visible: HOST_VISIBLE | HOST_COHERENT memory, mapped for the buffer's life.
  Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible);
  ~Buffer() { reset(); }
  Buffer(Buffer&& o) noexcept { *this = std::move(o); }
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }
  template <class T>
  T* as() const {
    return static_cast<T*>(mapped_);
  }
  explicit operator bool() const { return buffer_ != VK_NULL_HANDLE; }
  void reset();

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
};

class Image {
 public:
  Image() = default;
  // `mips` levels, the view seeing them all.
  Image(const Context& ctx, VkExtent2D extent, VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect,
        uint32_t mips = 1);
  ~Image() { reset(); }
  Image(Image&& o) noexcept { *this = std::move(o); }
  Image& operator=(Image&& o) noexcept;
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;

  VkImage handle() const { return image_; }
  VkImageView view() const { return view_; }
  VkFormat format() const { return format_; }
  VkExtent2D extent() const { return extent_; }
  uint32_t mips() const { return mips_; }
  void reset();

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  VkImage image_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkExtent2D extent_{};
  uint32_t mips_ = 1;
};

// A buffer filled from host data through a staging copy (device-local when the device has such memory).
Buffer upload_buffer(const Context& ctx, const void* data, VkDeviceSize size, VkBufferUsageFlags usage);

// A sampled RGBA8 image of `width` x `height` pixels (rows from the top), with its mip chain where the device
// can blit the format linearly, left in SHADER_READ_ONLY_OPTIMAL.
Image upload_texture(const Context& ctx, int width, int height, const std::uint8_t* rgba);

}  // namespace engine::vk
