#include "engine/editor/orbit_camera.h"

#include <algorithm>
#include <cmath>

namespace engine {

void OrbitCamera::frame(const glm::dvec3& lo, const glm::dvec3& hi) {
  box_min_ = lo;
  box_max_ = hi;
  const Camera c = default_camera(lo, hi, basis_);
  target_ = c.target;
  distance_ = glm::length(c.eye - c.target);
  angles_ = default_view_angles(lo, hi, basis_);
}

void OrbitCamera::orbit(double dx, double dy) {
  angles_.yaw -= dx * 0.008;
  angles_.pitch = std::clamp(angles_.pitch + dy * 0.008, -1.55, 1.55);
}

void OrbitCamera::pan(double dx, double dy, int height) {
  const Camera c = camera();
  const glm::dvec3 right = c.right(), up = c.screen_up();
  const double scale = 2.0 * distance_ * std::tan(glm::radians(c.fov_y_degrees) / 2.0) / std::max(height, 1);
  target_ += (-dx * right + dy * up) * scale;
}

void OrbitCamera::zoom(double steps) {
  const double r = box_radius(box_min_, box_max_);  // relative: the mesh's units may be anything
  distance_ = std::clamp(distance_ * std::pow(0.9, steps), 1e-6 * r, 1e9 * r);
}

Camera OrbitCamera::camera() const { return orbit_camera(target_, distance_, angles_, basis_, box_min_, box_max_); }

}  // namespace engine
