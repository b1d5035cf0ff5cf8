#pragma once
// The editor's camera with geometry-viewer conventions (polyscope's): orbit about a target, pan in the
// view plane, zoom by the wheel; it starts as `arap render`'s default camera so that scripts can aim at
// pixels computed with the same conventions.
#include <glm/glm.hpp>

#include "engine/render/camera.h"

namespace engine {

class OrbitCamera {
 public:
  // Frames the box the way default_camera() does (from +Z, up +Y, unless the box is flat or thin that way).
  void frame(const glm::dvec3& box_min, const glm::dvec3& box_max);
  // The up axis the orbit turns about, and the default view's directions; frame() again to look from them.
  void set_basis(const ViewBasis& basis) { basis_ = basis; }
  const ViewBasis& basis() const { return basis_; }
  // Mouse deltas in pixels; `height` scales them to the view.
  void orbit(double dx, double dy);
  void pan(double dx, double dy, int height);
  void zoom(double wheel_steps);
  Camera camera() const;

 private:
  glm::dvec3 target_{0.0}, box_min_{-1.0}, box_max_{1.0};
  double distance_ = 1.0;
  ViewAngles angles_;  // yaw 0 pitch 0 looks from basis_.front
  ViewBasis basis_;
};

}  // namespace engine
