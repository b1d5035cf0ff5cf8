// Structs that cross the C++ / GLSL boundary, included by both (niagara's habit): one definition, so the
// layouts cannot drift apart. std430 / push-constant rules: vec4 and mat4 only, scalars grouped by four.
#ifndef ARAP_SHADERS_SHARED_H
#define ARAP_SHADERS_SHARED_H

#ifdef __cplusplus
#include <glm/glm.hpp>
#include <cstdint>
namespace engine::gpu {
using glm::mat4;
using glm::vec4;
using uint = std::uint32_t;
#endif

// Per-vertex state bits (the flags buffer), and the colours they select.
#define VERTEX_FIXED 1u
#define VERTEX_HANDLE 2u
#define VERTEX_HOVERED 4u
#define VERTEX_SELECTED 8u

// Local sizes of the compute shaders.
#define NORMALS_GROUP 64
#define PICK_GROUP 64

struct DrawConstants {
  mat4 view_projection;
  vec4 eye;          // xyz: camera position (for the headlight)
  vec4 base_colour;  // rgb of the surface; a: 1 shaded, 0 flat colour (the wireframe)
};

struct NormalsConstants {
  uint vertex_count;
  uint pad0, pad1, pad2;
};

struct PickConstants {
  vec4 origin;     // xyz: ray origin
  vec4 direction;  // xyz: ray direction (not necessarily unit)
  uint triangle_count;
  uint pad0, pad1, pad2;
};

// What pick_resolve.comp writes: the nearest hit of the ray, or hit = 0.
struct PickResult {
  uint hit;
  uint triangle;
  uint vertex;   // the triangle's corner nearest the hit point
  uint pad0;
  vec4 barycentric;  // xyz: weights of the triangle's corners 0, 1, 2
  vec4 position;     // xyz: hit point; w: ray parameter t
};

#ifdef __cplusplus
}  // namespace engine::gpu
#endif
#endif
