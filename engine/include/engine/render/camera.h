#pragma once
// A look-at perspective camera with the conventions `arap render`, the editor and the tests share:
// the up axis (world +Y unless chosen) appears up in the image; pixel (x, y) counts from the top-left with
// pixel centres at +0.5.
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
  // The unit directions of the view: into the screen, to its right, and up it.
  glm::dvec3 forward() const { return glm::normalize(target - eye); }
  glm::dvec3 right() const { return glm::normalize(glm::cross(forward(), up)); }
  glm::dvec3 screen_up() const { return glm::cross(right(), forward()); }
};

// The directions the default views are taken in: `up` appears up in the image, and the front view looks
// from `front` (toward -front), with `right` = up x front to its right. +Y up faces +Z (the graphics
// habit); +Z up faces -Y (CAD, scanners and Blender: the front view looks along +Y).
struct ViewBasis {
  glm::dvec3 right{1, 0, 0}, up{0, 1, 0}, front{0, 0, 1};
};

// "x", "y", "z", optionally signed ("+z", "-y"); throws std::invalid_argument naming the text.
ViewBasis parse_up_axis(const std::string& text);
// The name parse_up_axis reads back: "+y", "-z"...
std::string up_axis_name(const ViewBasis& basis);

// An orbit about the target: yaw turns the eye from `front` toward `right`, pitch raises it toward `up`.
struct ViewAngles {
  double yaw = 0.0, pitch = 0.0;  // radians
};
// The unit direction from the target toward the eye.
glm::dvec3 view_direction(const ViewBasis& basis, ViewAngles angles);

// The front view, unless the box seen from the front shows less than a third of the area it shows from the
// best of three oblique views (turned 45 degrees toward `right`, raised 45 degrees, or both as an isometric
// view): a sheet lying flat or a rod pointing at the camera would show only an edge or an end.
ViewAngles default_view_angles(const glm::dvec3& box_min, const glm::dvec3& box_max, const ViewBasis& basis = {});

// Half the box's diagonal, without overflow or underflow whatever the units (1 for a box of no size).
double box_radius(const glm::dvec3& box_min, const glm::dvec3& box_max);

// Looks at the box centre from default_view_angles: eye = centre + d view_direction, up `basis.up`, 45
// degrees vertical field of view, d = r / sin(22.5 degrees) with r half the box diagonal; near and far
// planes enclose the box. For most meshes with +Y up: eye = centre + d (0, 0, 1).
Camera default_camera(const glm::dvec3& box_min, const glm::dvec3& box_max, const ViewBasis& basis = {});
// The camera of an orbit: up `basis.up`, 45 degrees, the clip planes fitted to the box.
Camera orbit_camera(const glm::dvec3& target, double distance, ViewAngles angles, const ViewBasis& basis,
                    const glm::dvec3& box_min, const glm::dvec3& box_max);

// Sets near and far so that the bounding sphere of the box lies between them.
void fit_clip_planes(Camera& camera, const glm::dvec3& box_min, const glm::dvec3& box_max);

// "eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG", each key optional, over `base`; throws std::invalid_argument
// naming the bad part.
Camera parse_camera(const std::string& text, Camera base);

// The default camera of the box, or `text` (as parse_camera) over it with its clip planes fitted to the box
// again; empty text is the default. Throws std::invalid_argument as parse_camera.
Camera camera_for_box(const std::string& text, const glm::dvec3& box_min, const glm::dvec3& box_max,
                      const ViewBasis& basis = {});

}  // namespace engine
