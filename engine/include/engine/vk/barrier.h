#pragma once
// The one family of pipeline barriers: every synchronisation the engine records goes through these, so
// that each names its source and destination stage and access in the same order.
#include <vulkan/vulkan.h>

#include <cstdint>

namespace engine::vk {

struct Scope {
  VkPipelineStageFlags stage;
  VkAccessFlags access;
};

// A global memory dependency: everything `src` wrote is visible to `dst`.
void memory_barrier(VkCommandBuffer cmd, Scope src, Scope dst);
// The same, for one whole buffer.
void buffer_barrier(VkCommandBuffer cmd, VkBuffer buffer, Scope src, Scope dst);
// A dependency on one image (mips [mip, mip + mips) of its first layer), with a layout transition from -> to.
void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout from, VkImageLayout to, Scope src,
                   Scope dst, uint32_t mip = 0, uint32_t mips = 1);

}  // namespace engine::vk
