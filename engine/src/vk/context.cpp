#include "engine/vk/context.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <iostream>

#include "engine/vk/check.h"
#include "engine/vk/pipeline.h"

namespace engine::vk {

namespace {

constexpr const char* validation_layer = "VK_LAYER_KHRONOS_validation";

bool has_layer(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  for (const auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

int type_rank(VkPhysicalDeviceType t) {  // discrete > integrated > virtual > cpu
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

}  // namespace

VKAPI_ATTR VkBool32 VKAPI_CALL Context::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* log = static_cast<ValidationLog*>(user);
  const char* level = "info";
  if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    ++log->errors;
    level = "error";
  } else if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    ++log->warnings;
    level = "warning";
  } else {
    return VK_FALSE;
  }
  const std::string line = fmt::format("vulkan {}: {}", level, data->pMessage ? data->pMessage : "");
  std::cerr << line << '\n';
  std::lock_guard lock(log->mutex);
  log->messages.push_back(line);
  return VK_FALSE;
}

std::vector<std::string> Context::validation_messages() const {
  std::lock_guard lock(log_->mutex);
  return log_->messages;
}

Context::Context(const ContextOptions& options) : log_(options.log ? options.log : std::make_shared<ValidationLog>()) {
#if defined(__SANITIZE_ADDRESS__)
  // LeakSanitizer: the loader unloads lavapipe and the validation layer at vkDestroyInstance, and what
  // their globals still point to would look leaked; kept mapped (RTLD_LOCAL, so nothing is interposed),
  // the leak check sees those roots (tools/sanitize).
  [[maybe_unused]] static void* const keep_icd = dlopen("libvulkan_lvp.so", RTLD_LAZY | RTLD_LOCAL | RTLD_NODELETE);
  [[maybe_unused]] static void* const keep_layer =
      dlopen("libVkLayer_khronos_validation.so", RTLD_LAZY | RTLD_LOCAL | RTLD_NODELETE);
#endif
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "arap";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> extensions = options.instance_extensions;
  std::vector<const char*> layers;
  const bool validation = options.validation;
  if (validation) {
    if (!has_layer(validation_layer))
      throw std::runtime_error(
          "validation requested but VK_LAYER_KHRONOS_validation is not installed "
          "(Debian package vulkan-validationlayers)");
    layers.push_back(validation_layer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkDebugUtilsMessengerCreateInfoEXT messenger{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  messenger.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messenger.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                          VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messenger.pfnUserCallback = &Context::on_message;
  messenger.pUserData = log_.get();
  VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pApplicationInfo = &app;
  info.enabledLayerCount = static_cast<uint32_t>(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  // With validation, synchronization validation too: the hazards between passes (a write the next pass
  // reads without a barrier) that the core checks do not see.
  const VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = enables;
  features.pNext = &messenger;  // the messenger also covers instance creation and destruction
  if (validation) {
    extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    info.pNext = &features;
  }
  VK_CHECK(vkCreateInstance(&info, nullptr, &instance_));
  try {  // from here on, whatever fails releases what was made before it
    if (validation) {
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      if (create == nullptr) throw std::runtime_error("vkCreateDebugUtilsMessengerEXT is missing from the validation layer");
      VK_CHECK(create(instance_, &messenger, nullptr, &messenger_));
    }
    if (options.make_surface) surface_ = options.make_surface(instance_);
    choose_device(options.swapchain);
  } catch (...) {
    release();
    throw;
  }
}

void Context::choose_device(bool swapchain) {
  uint32_t count = 0;
  VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));
  int best = -1, best_rank = -1;
  uint32_t best_family = 0;
  for (uint32_t d = 0; d < count; ++d) {
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(devices[d], &props);
    DeviceReport report{props.deviceName, type_name(props.deviceType), false, {}};
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &f12;
    vkGetPhysicalDeviceFeatures2(devices[d], &features);
    uint32_t families = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(devices[d], &families, nullptr);
    std::vector<VkQueueFamilyProperties> family(families);
    vkGetPhysicalDeviceQueueFamilyProperties(devices[d], &families, family.data());
    int chosen_family = -1;
    for (uint32_t q = 0; q < families && chosen_family < 0; ++q) {
      const bool gc = (family[q].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (family[q].queueFlags & VK_QUEUE_COMPUTE_BIT);
      VkBool32 present = VK_TRUE;
      if (surface_ != VK_NULL_HANDLE) vkGetPhysicalDeviceSurfaceSupportKHR(devices[d], q, surface_, &present);
      if (gc && present && family[q].timestampValidBits > 0) chosen_family = static_cast<int>(q);
    }
    uint32_t ext_count = 0;
    vkEnumerateDeviceExtensionProperties(devices[d], nullptr, &ext_count, nullptr);
    std::vector<VkExtensionProperties> exts(ext_count);
    vkEnumerateDeviceExtensionProperties(devices[d], nullptr, &ext_count, exts.data());
    bool has_swapchain = false;
    for (const auto& e : exts) has_swapchain |= std::strcmp(e.extensionName, VK_KHR_SWAPCHAIN_EXTENSION_NAME) == 0;
    if (props.apiVersion < VK_API_VERSION_1_2) report.rejected_because = "Vulkan 1.2 is not supported";
    else if (!f12.shaderBufferInt64Atomics || !features.features.shaderInt64)
      report.rejected_because = "no 64-bit buffer atomics (shaderInt64, shaderBufferInt64Atomics), which the GPU pick needs";
    else if (!features.features.fillModeNonSolid) report.rejected_because = "no fillModeNonSolid (the wireframe)";
    else if (chosen_family < 0)
      report.rejected_because = surface_ != VK_NULL_HANDLE ? "no queue family with graphics, compute, timestamps and present"
                                                           : "no queue family with graphics, compute and timestamps";
    else if (swapchain && !has_swapchain) report.rejected_because = "no VK_KHR_swapchain";
    if (report.rejected_because.empty() && type_rank(props.deviceType) > best_rank) {
      best = static_cast<int>(d);
      best_rank = type_rank(props.deviceType);
      best_family = static_cast<uint32_t>(chosen_family);
    }
    reports_.push_back(report);
  }
  if (best < 0) {
    std::string why =
        count == 0 ? "no Vulkan device found (install mesa-vulkan-drivers for lavapipe)" : "no usable Vulkan device:";
    for (const auto& r : reports_) why += fmt::format("\n  {} ({}): {}", r.name, r.type, r.rejected_because);
    throw std::runtime_error(why);
  }
  reports_[static_cast<std::size_t>(best)].chosen = true;
  physical_ = devices[static_cast<std::size_t>(best)];
  queue_family_ = best_family;
  vkGetPhysicalDeviceProperties(physical_, &properties_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue.queueFamilyIndex = queue_family_;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  f12.shaderBufferInt64Atomics = VK_TRUE;
  f12.hostQueryReset = VK_TRUE;
  VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  features.pNext = &f12;
  features.features.shaderInt64 = VK_TRUE;
  features.features.fillModeNonSolid = VK_TRUE;
  // Optional: the hardware raster's face colours read gl_PrimitiveID in the fragment shader, which SPIR-V
  // ties to the Geometry capability.
  VkPhysicalDeviceFeatures available{};
  vkGetPhysicalDeviceFeatures(physical_, &available);
  primitive_id_ = available.geometryShader == VK_TRUE;
  features.features.geometryShader = available.geometryShader;
  std::vector<const char*> device_extensions;
  if (swapchain) device_extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  // Optional: VK_EXT_calibrated_timestamps with both the device's and the monotonic clock, for the
  // profiler's trace (GPU passes placed on the CPU's clock).
  bool calibrate = false;
  {
    uint32_t n = 0;
    vkEnumerateDeviceExtensionProperties(physical_, nullptr, &n, nullptr);
    std::vector<VkExtensionProperties> exts(n);
    vkEnumerateDeviceExtensionProperties(physical_, nullptr, &n, exts.data());
    for (const auto& e : exts) calibrate |= std::strcmp(e.extensionName, VK_EXT_CALIBRATED_TIMESTAMPS_EXTENSION_NAME) == 0;
    const auto domains_of = reinterpret_cast<PFN_vkGetPhysicalDeviceCalibrateableTimeDomainsEXT>(
        vkGetInstanceProcAddr(instance_, "vkGetPhysicalDeviceCalibrateableTimeDomainsEXT"));
    if (calibrate && domains_of != nullptr) {
      uint32_t count = 0;
      domains_of(physical_, &count, nullptr);
      std::vector<VkTimeDomainEXT> domains(count);
      domains_of(physical_, &count, domains.data());
      const auto has = [&](VkTimeDomainEXT d) { return std::find(domains.begin(), domains.end(), d) != domains.end(); };
      calibrate = has(VK_TIME_DOMAIN_DEVICE_EXT) && has(VK_TIME_DOMAIN_CLOCK_MONOTONIC_EXT);
    } else {
      calibrate = false;
    }
    if (calibrate) device_extensions.push_back(VK_EXT_CALIBRATED_TIMESTAMPS_EXTENSION_NAME);
  }
  VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  info.pNext = &features;
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  info.enabledExtensionCount = static_cast<uint32_t>(device_extensions.size());
  info.ppEnabledExtensionNames = device_extensions.data();
  VK_CHECK(vkCreateDevice(physical_, &info, nullptr, &device_));
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
  if (calibrate)
    calibrated_ = reinterpret_cast<PFN_vkGetCalibratedTimestampsEXT>(vkGetDeviceProcAddr(device_, "vkGetCalibratedTimestampsEXT"));
  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool.queueFamilyIndex = queue_family_;
  VK_CHECK(vkCreateCommandPool(device_, &pool, nullptr, &pool_));
}

Context::~Context() { release(); }

bool Context::device_clock_offset(double& offset_ns) const {
  if (calibrated_ == nullptr) return false;
  VkCalibratedTimestampInfoEXT info[2] = {{VK_STRUCTURE_TYPE_CALIBRATED_TIMESTAMP_INFO_EXT, nullptr, VK_TIME_DOMAIN_DEVICE_EXT},
                                          {VK_STRUCTURE_TYPE_CALIBRATED_TIMESTAMP_INFO_EXT, nullptr, VK_TIME_DOMAIN_CLOCK_MONOTONIC_EXT}};
  uint64_t t[2] = {}, deviation = 0;
  if (calibrated_(device_, 2, info, t, &deviation) != VK_SUCCESS) return false;
  offset_ns = static_cast<double>(t[1]) - static_cast<double>(t[0]) * properties_.limits.timestampPeriod;
  return true;
}

void Context::release() {
  if (device_ != VK_NULL_HANDLE) {
    vkDeviceWaitIdle(device_);
    spare_.clear();
    if (pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
    device_ = VK_NULL_HANDLE;
  }
  if (surface_ != VK_NULL_HANDLE) vkDestroySurfaceKHR(instance_, surface_, nullptr);
  surface_ = VK_NULL_HANDLE;
  if (messenger_ != VK_NULL_HANDLE) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_ != VK_NULL_HANDLE) vkDestroyInstance(instance_, nullptr);
  instance_ = VK_NULL_HANDLE;
}

uint32_t Context::memory_type(uint32_t type_bits, VkMemoryPropertyFlags required) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & required) == required) return i;
  throw std::runtime_error(fmt::format("no Vulkan memory type with properties 0x{:x}", required));
}

void Context::immediate_submit(const std::function<void(VkCommandBuffer)>& record) const {
  Immediate im;
  if (spare_.empty()) {
    im = {CommandBuffer(device_, pool_), make_fence(device_, false)};
  } else {
    im = std::move(spare_.back());
    spare_.pop_back();
  }
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(im.cmd, &begin));  // resets it (the pool allows resets)
  record(im.cmd);
  VK_CHECK(vkEndCommandBuffer(im.cmd));
  const VkCommandBuffer raw = im.cmd;
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &raw;
  const VkFence fence = im.fence;
  VK_CHECK(vkQueueSubmit(queue_, 1, &submit, fence));
  VK_CHECK(vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX));
  VK_CHECK(vkResetFences(device_, 1, &fence));
  spare_.push_back(std::move(im));  // only once it is idle: after a throw it is dropped, not reused
}

}  // namespace engine::vk
