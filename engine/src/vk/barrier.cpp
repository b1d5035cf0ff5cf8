#include "engine/vk/barrier.h"

namespace engine::vk {

void memory_barrier(VkCommandBuffer cmd, Scope src, Scope dst) {
  VkMemoryBarrier b{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  b.srcAccessMask = src.access;
  b.dstAccessMask = dst.access;
  vkCmdPipelineBarrier(cmd, src.stage, dst.stage, 0, 1, &b, 0, nullptr, 0, nullptr);
}

void buffer_barrier(VkCommandBuffer cmd, VkBuffer buffer, Scope src, Scope dst) {
  VkBufferMemoryBarrier b{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
  b.srcAccessMask = src.access;
  b.dstAccessMask = dst.access;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.buffer = buffer;
  b.offset = 0;
  b.size = VK_WHOLE_SIZE;
  vkCmdPipelineBarrier(cmd, src.stage, dst.stage, 0, 0, nullptr, 1, &b, 0, nullptr);
}

void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout from, VkImageLayout to, Scope src,
                   Scope dst, uint32_t mip, uint32_t mips) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src.access;
  b.dstAccessMask = dst.access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {aspect, mip, mips, 0, 1};
  vkCmdPipelineBarrier(cmd, src.stage, dst.stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

}  // namespace engine::vk
