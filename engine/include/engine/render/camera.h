#pragma once
// A look-at perspective camera with the conventions `arap render`, the editor and the tests share:
// world +Y appears up in the image; pixel (x, y) counts from the top-left with pixel centres at +0.5.
#include <glm/glm.hpp>
#include <string>

namespace engine {

struct Ray {
  glm::dvec3 origin;
  glm::dvec3 direction;  // unit
};

struct Camera {
  glm::dvec3 eye{0, 0, 1}, target{0, 0, 0}, up{0, 1, 0};
  double fov_y_degrees = 45.0;
  double near_plane = 0.01, far_plane = 100.0;

  glm::dmat4 view() const;
  // Vulkan clip space: depth in [0, 1], y flipped so that world +Y is up in the image.
  glm::dmat4 projection(double aspect) const;
  glm::dmat4 view_projection(double aspect) const { return projection(aspect) * view(); }
  // The ray through pixel coordinates (x, y) of a width x height image.
  Ray ray(double x, double y, int width, int height) const;
};

// Half the box's diagonal, without overflow or underflow whatever the units (1 for a box of no size).
double box_radius(const glm::dvec3& box_min, const glm::dvec3& box_max);

// Looks at the box centre from +Z: eye = centre + d (0, 0, 1), up +Y, 45 degrees vertical field of view,
// d = r / sin(22.5 degrees) with r half the box diagonal; near and far planes enclose the box.
Camera default_camera(const glm::dvec3& box_min, const glm::dvec3& box_max);

// Sets near and far so that the bounding sphere of the box lies between them.
void fit_clip_planes(Camera& camera, const glm::dvec3& box_min, const glm::dvec3& box_max);

// "eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG", each key optional, over `base`; throws std::invalid_argument
// naming the bad part.
Camera parse_camera(const std::string& text, Camera base);

// The default camera of the box, or `text` (as parse_camera) over it with its clip planes fitted to the box
// again; empty text is the default. Throws std::invalid_argument as parse_camera.
Camera camera_for_box(const std::string& text, const glm::dvec3& box_min, const glm::dvec3& box_max);

}  // namespace engine
