#include "engine/editor/orbit_camera.h"

#include <algorithm>
#include <cmath>

namespace engine {

void OrbitCamera::frame(const glm::dvec3& lo, const glm::dvec3& hi) {
  box_min_ = lo;
  box_max_ = hi;
  const Camera c = default_camera(lo, hi);
  target_ = c.target;
  distance_ = glm::length(c.eye - c.target);
  yaw_ = 0.0;
  pitch_ = 0.0;
}

void OrbitCamera::orbit(double dx, double dy) {
  yaw_ -= dx * 0.008;
  pitch_ = std::clamp(pitch_ + dy * 0.008, -1.55, 1.55);
}

void OrbitCamera::pan(double dx, double dy, int height) {
  const Camera c = camera();
  const glm::dvec3 forward = glm::normalize(c.target - c.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, c.up));
  const glm::dvec3 up = glm::cross(right, forward);
  const double scale = 2.0 * distance_ * std::tan(glm::radians(c.fov_y_degrees) / 2.0) / std::max(height, 1);
  target_ += (-dx * right + dy * up) * scale;
}

void OrbitCamera::zoom(double steps) {
  const double r = box_radius(box_min_, box_max_);  // relative: the mesh's units may be anything
  distance_ = std::clamp(distance_ * std::pow(0.9, steps), 1e-6 * r, 1e9 * r);
}

Camera OrbitCamera::camera() const {
  Camera c;
  c.target = target_;
  c.eye =
      target_ + distance_ * glm::dvec3(std::sin(yaw_) * std::cos(pitch_), std::sin(pitch_), std::cos(yaw_) * std::cos(pitch_));
  c.up = {0, 1, 0};
  c.fov_y_degrees = 45.0;
  fit_clip_planes(c, box_min_, box_max_);
  return c;
}

}  // namespace engine
