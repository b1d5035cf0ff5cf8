#pragma once
// The engine's one ownership convention: every Vulkan handle it creates is held, from the moment it is
// created, by a move-only owner that destroys it: Owned<> for objects destroyed by vkDestroyX(device,
// handle, allocator), CommandBuffer for command buffers, Buffer and Image (resources.h) for memory-backed
// ones, and Context for the instance, its messenger and surface, the device and the command pool. So
// nothing leaks when a later call throws, and destruction order is the members' reverse declaration order.
#include <vulkan/vulkan.h>

#include <atomic>
#include <utility>

namespace engine::vk {

// How many Vulkan objects the engine's owners hold now: `arap profile` records it per frame, and the soak
// test (tools/soak) checks that it does not grow.
inline std::atomic<long>& live_objects() {
  static std::atomic<long> count{0};
  return count;
}

template <class T, void (*Destroy)(VkDevice, T, const VkAllocationCallbacks*)>
class Owned {
 public:
  Owned() = default;
  Owned(VkDevice device, T handle) : device_(device), handle_(handle) {
    if (handle_ != VK_NULL_HANDLE) ++live_objects();
  }
  ~Owned() { reset(); }
  Owned(Owned&& o) noexcept
      : device_(std::exchange(o.device_, VK_NULL_HANDLE)), handle_(std::exchange(o.handle_, VK_NULL_HANDLE)) {}
  Owned& operator=(Owned&& o) noexcept {
    if (this != &o) {
      reset();
      device_ = std::exchange(o.device_, VK_NULL_HANDLE);
      handle_ = std::exchange(o.handle_, VK_NULL_HANDLE);
    }
    return *this;
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;

  T get() const { return handle_; }
  operator T() const { return handle_; }  // NOLINT: passes straight into Vulkan calls
  void reset() {
    if (handle_ != VK_NULL_HANDLE) Destroy(device_, handle_, nullptr), --live_objects();
    handle_ = VK_NULL_HANDLE;
  }

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  T handle_ = VK_NULL_HANDLE;
};

using ShaderModule = Owned<VkShaderModule, vkDestroyShaderModule>;
using Pipeline = Owned<VkPipeline, vkDestroyPipeline>;
using PipelineLayout = Owned<VkPipelineLayout, vkDestroyPipelineLayout>;
using DescriptorSetLayout = Owned<VkDescriptorSetLayout, vkDestroyDescriptorSetLayout>;
using DescriptorPool = Owned<VkDescriptorPool, vkDestroyDescriptorPool>;
using QueryPool = Owned<VkQueryPool, vkDestroyQueryPool>;
using RenderPass = Owned<VkRenderPass, vkDestroyRenderPass>;
using Framebuffer = Owned<VkFramebuffer, vkDestroyFramebuffer>;
using ImageView = Owned<VkImageView, vkDestroyImageView>;
using BufferView = Owned<VkBufferView, vkDestroyBufferView>;
using Sampler = Owned<VkSampler, vkDestroySampler>;
using Fence = Owned<VkFence, vkDestroyFence>;
using Semaphore = Owned<VkSemaphore, vkDestroySemaphore>;
using Swapchain = Owned<VkSwapchainKHR, vkDestroySwapchainKHR>;

// A primary command buffer from a pool, freed back to it.
class CommandBuffer {
 public:
  CommandBuffer() = default;
  CommandBuffer(VkDevice device, VkCommandPool pool);  // allocates one
  ~CommandBuffer() { reset(); }
  CommandBuffer(CommandBuffer&& o) noexcept
      : device_(std::exchange(o.device_, VK_NULL_HANDLE)),
        pool_(std::exchange(o.pool_, VK_NULL_HANDLE)),
        handle_(std::exchange(o.handle_, VK_NULL_HANDLE)) {}
  CommandBuffer& operator=(CommandBuffer&& o) noexcept {
    if (this != &o) {
      reset();
      device_ = std::exchange(o.device_, VK_NULL_HANDLE);
      pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
      handle_ = std::exchange(o.handle_, VK_NULL_HANDLE);
    }
    return *this;
  }
  CommandBuffer(const CommandBuffer&) = delete;
  CommandBuffer& operator=(const CommandBuffer&) = delete;

  VkCommandBuffer get() const { return handle_; }
  operator VkCommandBuffer() const { return handle_; }  // NOLINT: passes straight into Vulkan calls
  void reset() {
    if (handle_ != VK_NULL_HANDLE) vkFreeCommandBuffers(device_, pool_, 1, &handle_), --live_objects();
    handle_ = VK_NULL_HANDLE;
  }

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer handle_ = VK_NULL_HANDLE;
};

}  // namespace engine::vk
