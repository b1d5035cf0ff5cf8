#pragma once
// The editor's camera with geometry-viewer conventions (polyscope's): orbit about a target, pan in the
// view plane, zoom by the wheel; it starts as `arap render`'s default camera so that scripts can aim at
// pixels computed with the same conventions.
#include <glm/glm.hpp>

#include "engine/render/camera.h"

namespace engine {

class OrbitCamera {
 public:
  // Frames the box the way default_camera() does (from +Z, up +Y).
  void frame(const glm::dvec3& box_min, const glm::dvec3& box_max);
  // Mouse deltas in pixels; `height` scales them to the view.
  void orbit(double dx, double dy);
  void pan(double dx, double dy, int height);
  void zoom(double wheel_steps);
  Camera camera() const;

 private:
  glm::dvec3 target_{0.0}, box_min_{-1.0}, box_max_{1.0};
  double distance_ = 1.0, yaw_ = 0.0, pitch_ = 0.0;  // radians; yaw 0 pitch 0 looks from +Z
};

}  // namespace engine
