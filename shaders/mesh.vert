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
layout(location = 2) out vec3 out_colour;

void main() {
  out_position = in_position;
  out_normal = in_normal.xyz;
  out_colour = pc.base_colour.a > 0.5 ? state_colour(in_flags, pc.base_colour.rgb) : pc.base_colour.rgb;
  gl_Position = pc.view_projection * vec4(in_position, 1.0);
}
