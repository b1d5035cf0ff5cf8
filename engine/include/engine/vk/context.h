#pragma once
// The Vulkan instance, the chosen physical device, the logical device with one graphics+compute queue,
// a command pool, and the debug messenger that counts validation messages by severity. The UI thread owns
// it and every object made from it.
#include <vulkan/vulkan.h>

#include "engine/vk/owned.h"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace engine::vk {

// Validation messages by severity. Shared, so that a test can still read it after the context is gone
// (messages about leaked objects come at destruction).
struct ValidationLog {
  std::atomic<int> errors{0}, warnings{0};
  std::mutex mutex;
  std::vector<std::string> messages;
};

struct ContextOptions {
  bool validation = false;                       // VK_LAYER_KHRONOS_validation and a debug messenger
  std::vector<const char*> instance_extensions;  // e.g. what GLFW needs for a surface
  bool swapchain = false;                        // require VK_KHR_swapchain on the device
  // Made once the instance exists, before the device is chosen (a window's surface); may be null.
  std::function<VkSurfaceKHR(VkInstance)> make_surface;
  std::shared_ptr<ValidationLog> log;  // made by the context when not given
};

// Why each physical device was accepted or rejected, for error messages and `arap render --verbose`.
struct DeviceReport {
  std::string name;
  std::string type;  // discrete, integrated, virtual, cpu, other
  bool chosen = false;
  std::string rejected_because;  // empty when usable
};

class Context {
 public:
  explicit Context(const ContextOptions& options);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  VkSurfaceKHR surface() const { return surface_; }
  VkCommandPool command_pool() const { return pool_; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  // Whether fragment shaders may read gl_PrimitiveID (the geometryShader feature, enabled where present).
  bool fragment_primitive_id() const { return primitive_id_; }
  const std::vector<DeviceReport>& device_reports() const { return reports_; }

  // The device's timestamp clock against CLOCK_MONOTONIC (steady_clock's, on Linux), by
  // VK_EXT_calibrated_timestamps where the device has it: monotonic ns = ticks x timestampPeriod + offset.
  // False where it cannot be calibrated.
  bool device_clock_offset(double& offset_ns) const;

  // A memory type with `required` properties among `type_bits`; throws when there is none.
  uint32_t memory_type(uint32_t type_bits, VkMemoryPropertyFlags required) const;

  // Records with `record`, submits, and waits (uploads, readbacks, one-off work, the offscreen frame).
  // Its command buffers and fences are reused: the validation layer keeps about 3 KB for every command
  // buffer ever allocated, which grew a long offscreen run by 10 MB an hour of frames.
  void immediate_submit(const std::function<void(VkCommandBuffer)>& record) const;

  // Validation messages seen so far, by severity (warnings and errors fail the tests).
  int validation_errors() const { return log_->errors.load(); }
  int validation_warnings() const { return log_->warnings.load(); }
  std::vector<std::string> validation_messages() const;
  const std::shared_ptr<ValidationLog>& log() const { return log_; }

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT types,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data, void* self);
  void choose_device(bool swapchain);
  void release();

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  bool primitive_id_ = false;
  VkPhysicalDeviceMemoryProperties memory_{};
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  struct Immediate {
    CommandBuffer cmd;
    Fence fence;
  };
  mutable std::vector<Immediate> spare_;  // a stack: a nested immediate_submit takes the next one
  std::vector<DeviceReport> reports_;
  std::shared_ptr<ValidationLog> log_;
  PFN_vkGetCalibratedTimestampsEXT calibrated_ = nullptr;  // null without VK_EXT_calibrated_timestamps
};

}  // namespace engine::vk
