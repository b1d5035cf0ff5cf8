#include "engine/render/window.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <stdexcept>

#include "engine/vk/check.h"

namespace engine {

namespace {

int live_windows = 0;
bool glfw_ready = false;
std::string last_glfw_error;

void on_glfw_error(int code, const char* text) { last_glfw_error = fmt::format("{} (GLFW error 0x{:x})", text, code); }

void init_glfw() {
  if (glfw_ready) return;
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit())
    throw std::runtime_error(fmt::format("no display: run under xvfb-run, or use arap render ({})",
                                         last_glfw_error.empty() ? "glfwInit failed" : last_glfw_error));
  if (!glfwVulkanSupported()) {
    glfwTerminate();
    throw std::runtime_error("GLFW finds no Vulkan loader (install libvulkan1 and mesa-vulkan-drivers)");
  }
  glfw_ready = true;
}

void release_glfw() {
  if (live_windows == 0 && glfw_ready) {
    glfwTerminate();
    glfw_ready = false;
  }
}

}  // namespace

Window::Window(int width, int height, const std::string& title, bool resizable) {
  init_glfw();
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, resizable ? GLFW_TRUE : GLFW_FALSE);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (window_ == nullptr) {
    release_glfw();
    throw std::runtime_error(fmt::format("cannot open a window: {}", last_glfw_error));
  }
  ++live_windows;
}

Window::~Window() {
  if (window_ != nullptr) glfwDestroyWindow(window_);
  --live_windows;
  release_glfw();
}

bool Window::should_close() const { return glfwWindowShouldClose(window_) != 0; }

std::vector<const char*> Window::instance_extensions() {
  init_glfw();
  uint32_t count = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&count);
  if (names == nullptr) throw std::runtime_error("GLFW cannot make Vulkan surfaces here: " + last_glfw_error);
  return std::vector<const char*>(names, names + count);  // GLFW's own strings, valid while it is initialised
}

VkSurfaceKHR Window::create_surface(VkInstance instance) const {
  VkSurfaceKHR surface;
  VK_CHECK(glfwCreateWindowSurface(instance, window_, nullptr, &surface));
  return surface;
}

VkExtent2D Window::framebuffer_extent() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {static_cast<uint32_t>(std::max(w, 0)), static_cast<uint32_t>(std::max(h, 0))};
}

}  // namespace engine
