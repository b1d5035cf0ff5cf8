#version 450
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "shading.glsl"

layout(location = MESH_INPUT_POSITION) in vec3 in_position;
layout(location = MESH_INPUT_NORMAL) in vec4 in_normal;
layout(location = MESH_INPUT_FLAGS) in uint in_flags;
layout(push_constant) uniform Constants { DrawConstants pc; };

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
// The state colour where the vertex has one, and the weight of the surface's colour where it has none:
// interpolated apart, so that the fragment shader can put the triangle's face colour under the states
// as the compute raster does.
layout(location = 2) out vec3 out_state;
layout(location = 3) out float out_surface;

void main() {
  out_position = in_position;
  out_normal = in_normal.xyz;
  bool state = pc.base_colour.a > 0.5 && has_state_colour(in_flags);  // the wireframe is flat colour
  out_state = state ? state_colour(in_flags, vec3(0.0)) : vec3(0.0);
  out_surface = state ? 0.0 : 1.0;
  gl_Position = pc.view_projection * vec4(in_position, 1.0);
}
