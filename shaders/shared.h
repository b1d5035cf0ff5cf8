// Structs that cross the C++ / GLSL boundary, included by both (niagara's habit): one definition, so the
// layouts cannot drift apart. std430 / push-constant rules: vec4 and mat4 only, scalars grouped by four.
#ifndef ARAP_SHADERS_SHARED_H
#define ARAP_SHADERS_SHARED_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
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

// Descriptor bindings (set 0) of each compute pass, and how many it has. The C++ side writes the sets by
// these names, the shaders declare their buffers by them: a binding cannot be matched by hand.
#define NORMALS_BINDING_POSITIONS 0
#define NORMALS_BINDING_TRIANGLES 1
#define NORMALS_BINDING_OFFSETS 2
#define NORMALS_BINDING_INCIDENT 3
#define NORMALS_BINDING_NORMALS 4
#define NORMALS_BINDINGS 5
#define PICK_BINDING_POSITIONS 0
#define PICK_BINDING_TRIANGLES 1
#define PICK_BINDING_NEAREST 2
#define PICK_BINDINGS 3
#define RESOLVE_BINDING_POSITIONS 0
#define RESOLVE_BINDING_TRIANGLES 1
#define RESOLVE_BINDING_NEAREST 2
#define RESOLVE_BINDING_RESULT 3
#define RESOLVE_BINDINGS 4

// Vertex inputs of mesh.vert: one vertex buffer binding per location.
#define MESH_INPUT_POSITION 0
#define MESH_INPUT_NORMAL 1
#define MESH_INPUT_FLAGS 2

// Timestamp query slots within a frame; frame f's slots start at f * QUERIES_PER_FRAME.
#define QUERY_NORMALS_BEGIN 0
#define QUERY_NORMALS_END 1
#define QUERY_MESH_BEGIN 2
#define QUERY_MESH_END 3
#define QUERY_PICK_BEGIN 4
#define QUERY_PICK_END 5
#define QUERY_OVERLAY_BEGIN 6
#define QUERY_OVERLAY_END 7
#define QUERIES_PER_FRAME 8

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
  uint vertex;  // the triangle's corner nearest the hit point
  uint pad0;
  vec4 barycentric;  // xyz: weights of the triangle's corners 0, 1, 2
  vec4 position;     // xyz: hit point; w: ray parameter t
};

#ifdef __cplusplus
}  // namespace engine::gpu
#endif
#endif
