#include "arap/weights.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

namespace arap {

CornerWeights corner_weights(const Mesh& mesh, Weights weights) {
  CornerWeights c(mesh.triangle_count(), 3);
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    if (weights == Weights::uniform) {
      c.row(f).setConstant(0.5);
      continue;
    }
    Eigen::Vector3d p[3];
    for (int k = 0; k < 3; ++k) p[k] = mesh.positions.row(mesh.triangles(f, k));
    double dot[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], v = p[(k + 2) % 3] - p[k];
      dot[k] = u.dot(v);
    }
    // |u x v| is twice the area whichever corner it is taken at; use the longest-edge-free corner 0 form.
    const double cross = (p[1] - p[0]).cross(p[2] - p[0]).stableNorm();  // no overflow of the squares
    const double largest = std::max({std::abs(dot[0]), std::abs(dot[1]), std::abs(dot[2])});
    double scale;                                                               // cot_k = dot_k * scale
    if (largest == 0.0) scale = 0.0;                                            // all three corners coincide
    else if (largest > max_cotangent * cross) scale = max_cotangent / largest;  // needle or zero area
    else scale = 1.0 / cross;
    for (int k = 0; k < 3; ++k) {
      double w = 0.5 * dot[k] * scale;
      if (weights == Weights::cotangent_clamped) w = std::max(w, 0.0);
      c(f, k) = w;
    }
  }
  return c;
}

const char* to_string(Weights w) {
  switch (w) {
    case Weights::cotangent: return "cotangent";
    case Weights::cotangent_clamped: return "cotangent-clamped";
    case Weights::uniform: return "uniform";
  }
  return "?";
}

bool parse_weights(const std::string& text, Weights& out) {
  for (Weights w : {Weights::cotangent, Weights::cotangent_clamped, Weights::uniform})
    if (text == to_string(w)) {
      out = w;
      return true;
    }
  return false;
}

}  // namespace arap
