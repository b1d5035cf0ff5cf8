#include "engine/render/camera.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>
#include <stdexcept>

namespace engine {

glm::dmat4 Camera::view() const { return glm::lookAtRH(eye, target, up); }

glm::dmat4 Camera::projection(double aspect) const {
  glm::dmat4 p = glm::perspectiveRH_ZO(glm::radians(fov_y_degrees), aspect, near_plane, far_plane);
  p[1][1] = -p[1][1];
  return p;
}

Ray Camera::ray(double x, double y, int width, int height) const {
  const glm::dvec3 forward = this->forward(), right = this->right(), true_up = screen_up();
  const double t = std::tan(glm::radians(fov_y_degrees) / 2.0);
  const double aspect = static_cast<double>(width) / height;
  const double nx = 2.0 * x / width - 1.0, ny = 1.0 - 2.0 * y / height;
  return {eye, glm::normalize(forward + right * (nx * t * aspect) + true_up * (ny * t))};
}

double box_radius(const glm::dvec3& lo, const glm::dvec3& hi) {
  const glm::dvec3 size = glm::abs(hi - lo);
  const double largest = std::max({size.x, size.y, size.z});
  return largest > 0 && std::isfinite(largest) ? 0.5 * largest * glm::length(size / largest) : 1.0;
}

void fit_clip_planes(Camera& c, const glm::dvec3& lo, const glm::dvec3& hi) {
  const double r = box_radius(lo, hi);
  const double d = glm::length(0.5 * (lo + hi) - c.eye);
  c.far_plane = d + 1.05 * r;
  c.near_plane = std::max(d - 1.05 * r, c.far_plane * 1e-4);
}

ViewBasis parse_up_axis(const std::string& text) {
  std::string t = text;
  double sign = 1.0;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
    sign = t[0] == '-' ? -1.0 : 1.0;
    t.erase(0, 1);
  }
  if (t.size() != 1 || std::string("xyzXYZ").find(t[0]) == std::string::npos)
    throw std::invalid_argument(fmt::format("up axis '{}' is not x, y or z (optionally signed: -z)", text));
  const int axis = std::tolower(static_cast<unsigned char>(t[0])) - 'x';
  ViewBasis b;
  b.up = glm::dvec3(0.0);
  b.up[axis] = sign;
  // Front: +Z for an up axis of x or y, and -Y for +z (+Y for -z), so that +X stays to the right where it can.
  b.front = axis == 2 ? glm::dvec3(0, -sign, 0) : glm::dvec3(0, 0, 1);
  b.right = glm::cross(b.up, b.front);
  return b;
}

std::string up_axis_name(const ViewBasis& b) {
  for (int k = 0; k < 3; ++k)
    if (b.up[k] != 0.0) return fmt::format("{}{}", b.up[k] < 0 ? '-' : '+', static_cast<char>('x' + k));
  return "+y";
}

glm::dvec3 view_direction(const ViewBasis& b, ViewAngles a) {
  return std::sin(a.yaw) * std::cos(a.pitch) * b.right + std::sin(a.pitch) * b.up +
         std::cos(a.yaw) * std::cos(a.pitch) * b.front;
}

ViewAngles default_view_angles(const glm::dvec3& lo, const glm::dvec3& hi, const ViewBasis& b) {
  const glm::dvec3 size = glm::abs(hi - lo);
  const double largest = std::max({size.x, size.y, size.z});
  if (!(largest > 0) || !std::isfinite(largest)) return {};
  const glm::dvec3 e = size / largest;  // relative: the units may be anything
  const double er = std::abs(glm::dot(e, b.right)), eu = std::abs(glm::dot(e, b.up)), ef = std::abs(glm::dot(e, b.front));
  // The area of the box's silhouette seen along a direction (its faces' areas, each foreshortened).
  const auto area = [&](ViewAngles a) {
    const glm::dvec3 d = view_direction(b, a);
    return er * eu * std::abs(glm::dot(d, b.front)) + eu * ef * std::abs(glm::dot(d, b.right)) +
           er * ef * std::abs(glm::dot(d, b.up));
  };
  const double quarter = glm::radians(45.0);
  ViewAngles best{};
  for (const ViewAngles a : {ViewAngles{quarter, 0.0}, ViewAngles{0.0, quarter}, ViewAngles{quarter, std::asin(1.0 / std::sqrt(3.0))}})
    if (area(a) > area(best)) best = a;
  return area(ViewAngles{}) < area(best) / 3.0 ? best : ViewAngles{};
}

Camera orbit_camera(const glm::dvec3& target, double distance, ViewAngles angles, const ViewBasis& basis,
                    const glm::dvec3& lo, const glm::dvec3& hi) {
  Camera c;
  c.target = target;
  c.eye = target + distance * view_direction(basis, angles);
  c.up = basis.up;
  c.fov_y_degrees = 45.0;
  fit_clip_planes(c, lo, hi);
  return c;
}

Camera default_camera(const glm::dvec3& lo, const glm::dvec3& hi, const ViewBasis& basis) {
  const double d = box_radius(lo, hi) / std::sin(glm::radians(22.5));
  return orbit_camera(0.5 * (lo + hi), d, default_view_angles(lo, hi, basis), basis, lo, hi);
}

namespace {

glm::dvec3 parse_vec3(const std::string& key, const std::string& value) {
  glm::dvec3 v;
  char comma1 = 0, comma2 = 0;
  std::istringstream in(value);
  if (!(in >> v.x >> comma1 >> v.y >> comma2 >> v.z) || comma1 != ',' || comma2 != ',' || !(in >> std::ws).eof() ||
      !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
    throw std::invalid_argument(fmt::format("camera: {}={} is not three numbers X,Y,Z", key, value));
  return v;
}

}  // namespace

Camera parse_camera(const std::string& text, Camera c) {
  std::istringstream in(text);
  std::string part;
  while (in >> part) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) throw std::invalid_argument(fmt::format("camera: '{}' is not KEY=VALUE", part));
    const std::string key = part.substr(0, eq), value = part.substr(eq + 1);
    if (key == "eye") c.eye = parse_vec3(key, value);
    else if (key == "target") c.target = parse_vec3(key, value);
    else if (key == "up") c.up = parse_vec3(key, value);
    else if (key == "fov") {
      std::size_t used = 0;
      double fov = 0;
      try {
        fov = std::stod(value, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != value.size() || !(fov > 0.5 && fov < 179.5))
        throw std::invalid_argument(fmt::format("camera: fov={} must be degrees in (0.5, 179.5)", value));
      c.fov_y_degrees = fov;
    } else {
      throw std::invalid_argument(fmt::format("camera: unknown key '{}' (eye, target, up, fov)", key));
    }
  }
  // Relative tests: the mesh's units may be anything.
  const glm::dvec3 view = c.target - c.eye;
  if (!(glm::length(view) > 1e-12 * std::max(glm::length(c.eye), glm::length(c.target))))
    throw std::invalid_argument("camera: eye and target coincide");
  if (!(glm::length(c.up) > 0)) throw std::invalid_argument("camera: up=0,0,0 is no direction");
  if (glm::length(glm::cross(glm::normalize(view), glm::normalize(c.up))) < 1e-9)
    throw std::invalid_argument("camera: up is parallel to the viewing direction");
  return c;
}

Camera camera_for_box(const std::string& text, const glm::dvec3& box_min, const glm::dvec3& box_max,
                      const ViewBasis& basis) {
  Camera camera = default_camera(box_min, box_max, basis);
  if (text.empty()) return camera;
  camera = parse_camera(text, camera);
  fit_clip_planes(camera, box_min, box_max);
  return camera;
}

}  // namespace engine
