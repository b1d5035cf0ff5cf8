#pragma once
// One way to fail on a Vulkan error: VK_CHECK(call) throws engine::VulkanError naming the call, the
// VkResult, and where.
#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace engine {

class VulkanError : public std::runtime_error {
 public:
  VulkanError(const std::string& what, VkResult result) : std::runtime_error(what), result_(result) {}
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

const char* to_string(VkResult result);
[[noreturn]] void throw_vulkan_error(const char* call, VkResult result, const char* file, int line);

}  // namespace engine

#define VK_CHECK(call)                                                                                             \
  do {                                                                                                             \
    const VkResult vk_check_result_ = (call);                                                                      \
    if (vk_check_result_ != VK_SUCCESS) ::engine::throw_vulkan_error(#call, vk_check_result_, __FILE__, __LINE__); \
  } while (0)
