#pragma once
// The tests' own camera model, written from the documented conventions (README "Rendering"), never from
// camera.h: a pinhole at `eye` looking at `target`, `up` towards the top of the image, a vertical field of
// view; pixel (x, y) counts from the top-left, pixel centres at +0.5. The reference that ties a ray or a
// drag to the pixel it is for, so that a flipped ray or projection in the code under test shows.
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "arap/mesh.h"

namespace engine::test {

struct Pinhole {
  Eigen::Vector3d eye, forward, right, up;
  double tan_half = 0;  // tan(fov_y / 2)
  int width = 1, height = 1;

  Pinhole(const Eigen::Vector3d& eye_at, const Eigen::Vector3d& target, const Eigen::Vector3d& up_hint, double fov_y_degrees,
          int w, int h)
      : eye(eye_at), width(w), height(h) {
    forward = (target - eye).normalized();
    right = forward.cross(up_hint).normalized();
    up = right.cross(forward);
    tan_half = std::tan(fov_y_degrees * M_PI / 360.0);
  }

  // The documented default camera: from +Z at r / sin(22.5 degrees) of the box centre (r half its
  // diagonal), looking at the centre, +Y up, 45 degrees.
  static Pinhole default_for(const arap::Positions& p, int w, int h) {
    const Eigen::Vector3d lo = p.colwise().minCoeff().transpose(), hi = p.colwise().maxCoeff().transpose();
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    const double r = 0.5 * (hi - lo).norm();
    return Pinhole(centre + Eigen::Vector3d(0, 0, r / std::sin(22.5 * M_PI / 180.0)), centre, Eigen::Vector3d::UnitY(), 45.0, w,
                   h);
  }

  double aspect() const { return static_cast<double>(width) / height; }
  // Distance in front of the eye along the viewing direction.
  double depth(const Eigen::Vector3d& p) const { return (p - eye).dot(forward); }
  // Continuous pixel coordinates of p.
  Eigen::Vector2d pixel(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = p - eye;
    const double z = q.dot(forward);
    return {0.5 * width * (1.0 + q.dot(right) / (z * tan_half * aspect())), 0.5 * height * (1.0 - q.dot(up) / (z * tan_half))};
  }
  // The unit direction of the ray through pixel coordinates (x, y).
  Eigen::Vector3d direction(double x, double y) const {
    const double nx = 2.0 * x / width - 1.0, ny = 1.0 - 2.0 * y / height;
    return (forward + right * (nx * tan_half * aspect()) + up * (ny * tan_half)).normalized();
  }
  // The world length one pixel spans at a depth.
  double pixel_size(double at_depth) const { return 2.0 * at_depth * tan_half / height; }
};

// The nearest triangle a ray meets (Moller-Trumbore in double), or triangle -1.
struct RayHit {
  int triangle = -1;
  double t = 0;
};

inline RayHit cast_ray(const arap::Positions& p, const arap::Triangles& tris, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                       int skip_vertex = -1) {
  RayHit best;
  for (int f = 0; f < tris.rows(); ++f) {
    if (skip_vertex >= 0 && (tris(f, 0) == skip_vertex || tris(f, 1) == skip_vertex || tris(f, 2) == skip_vertex)) continue;
    const Eigen::Vector3d a = p.row(tris(f, 0)), b = p.row(tris(f, 1)), c = p.row(tris(f, 2));
    const Eigen::Vector3d e1 = b - a, e2 = c - a, q = d.cross(e2);
    const double det = e1.dot(q);
    if (std::abs(det) < 1e-300) continue;
    const Eigen::Vector3d s = o - a;
    const double u = s.dot(q) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d r = s.cross(e1);
    const double v = d.dot(r) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = e2.dot(r) / det;
    if (t > 0 && (best.triangle < 0 || t < best.t)) best = {f, t};
  }
  return best;
}

// Vertices in plain view of the camera: inside the image by `margin` pixels, every triangle around them
// facing the eye (so none is on a silhouette, where a ray through it grazes the surface), and no triangle
// but their own in front of them (or just behind).
inline std::vector<int> visible_vertices(const arap::Positions& p, const arap::Triangles& tris, const Pinhole& cam,
                                         double margin) {
  std::vector<char> away(static_cast<std::size_t>(p.rows()), 0);  // some triangle around the vertex turns away
  for (int f = 0; f < tris.rows(); ++f) {
    const Eigen::Vector3d a = p.row(tris(f, 0)), b = p.row(tris(f, 1)), c = p.row(tris(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const bool facing = n.dot((cam.eye - (a + b + c) / 3).normalized()) > 0.1;
    if (!facing)
      for (int k = 0; k < 3; ++k) away[static_cast<std::size_t>(tris(f, k))] = 1;
  }
  std::vector<int> out;
  for (int v = 0; v < p.rows(); ++v) {
    if (away[static_cast<std::size_t>(v)]) continue;
    const Eigen::Vector3d x = p.row(v).transpose();
    const Eigen::Vector2d px = cam.pixel(x);
    if (px.x() < margin || px.y() < margin || px.x() > cam.width - margin || px.y() > cam.height - margin) continue;
    const double dist = (x - cam.eye).norm();
    const RayHit hit = cast_ray(p, tris, cam.eye, (x - cam.eye) / dist, v);
    if (hit.triangle >= 0 && hit.t < dist * (1.0 + 1e-3)) continue;  // occluded, or something just behind it
    out.push_back(v);
  }
  return out;
}

}  // namespace engine::test
