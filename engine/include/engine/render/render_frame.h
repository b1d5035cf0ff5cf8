#pragma once
// The frame the GPU draws in. Positions reach the GPU as float32 of (p - origin) * scale, with origin the
// rest mesh's bounding-box centre and scale the power of two that brings its diagonal nearest 1. float32
// then keeps the mesh's own precision whatever its units and offset (a survey mesh at 5e6 m had half a
// metre of error, a part at 1e12 or 1e-12 overflowed or underflowed the normals' lengths), and the cameras,
// rays and picks, all in world units and double precision, are mapped in and out here.
#include <glm/glm.hpp>

#include <cmath>

#include "arap/mesh.h"

namespace engine {

struct RenderFrame {
  glm::dvec3 origin{0.0};
  double scale = 1.0;  // a power of two, so that scaling is exact both ways

  static RenderFrame of(const arap::Positions& rest) {
    RenderFrame f;
    if (rest.rows() == 0 || !rest.allFinite()) return f;
    const Eigen::RowVector3d lo = rest.colwise().minCoeff(), hi = rest.colwise().maxCoeff();
    f.origin = glm::dvec3(0.5 * (lo(0) + hi(0)), 0.5 * (lo(1) + hi(1)), 0.5 * (lo(2) + hi(2)));
    const double diagonal = (hi - lo).norm();
    if (diagonal > 0 && std::isfinite(diagonal)) f.scale = std::ldexp(1.0, -static_cast<int>(std::lround(std::log2(diagonal))));
    return f;
  }
  glm::dvec3 to_frame(const glm::dvec3& p) const { return (p - origin) * scale; }
  glm::dvec3 to_world(const glm::dvec3& q) const { return q / scale + origin; }
  // Frame coordinates to world ones, as a matrix: a world view-projection times this draws the frame's.
  glm::dmat4 frame_to_world() const {
    glm::dmat4 m(1.0 / scale);
    m[3] = glm::dvec4(origin, 1.0);
    return m;
  }
  // 3 floats per vertex, as the GPU's position buffers hold them.
  void write(const arap::Positions& p, float* out) const {
    for (Eigen::Index v = 0; v < p.rows(); ++v)
      for (int k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>((p(v, k) - origin[k]) * scale);
  }
};

}  // namespace engine
