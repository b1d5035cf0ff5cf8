#pragma once
// A GLFW window (no OpenGL context) and its Vulkan surface.
#include <vulkan/vulkan.h>

#include <string>
#include <vector>

struct GLFWwindow;

namespace engine {

class Window {
 public:
  // Throws std::runtime_error when there is no display (the message says how to get one).
  Window(int width, int height, const std::string& title, bool resizable = true);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  GLFWwindow* handle() const { return window_; }
  bool should_close() const;
  // The instance extensions a surface needs.
  static std::vector<const char*> instance_extensions();
  VkSurfaceKHR create_surface(VkInstance instance) const;
  // Framebuffer size in pixels (0 x 0 while minimised).
  VkExtent2D framebuffer_extent() const;

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace engine
