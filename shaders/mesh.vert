#version 450
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = MESH_INPUT_POSITION) in vec3 in_position;
layout(location = MESH_INPUT_NORMAL) in vec4 in_normal;
layout(location = MESH_INPUT_FLAGS) in uint in_flags;
layout(push_constant) uniform Constants { DrawConstants pc; };

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec3 out_colour;

vec3 state_colour(uint flags) {
  if ((flags & VERTEX_HOVERED) != 0u) return vec3(1.0, 0.9, 0.2);
  if ((flags & VERTEX_SELECTED) != 0u) return vec3(0.3, 0.9, 0.4);
  if ((flags & VERTEX_HANDLE) != 0u) return vec3(0.95, 0.35, 0.15);
  if ((flags & VERTEX_FIXED) != 0u) return vec3(0.25, 0.45, 0.95);
  return pc.base_colour.rgb;
}

void main() {
  out_position = in_position;
  out_normal = in_normal.xyz;
  out_colour = pc.base_colour.a > 0.5 ? state_colour(in_flags) : pc.base_colour.rgb;
  gl_Position = pc.view_projection * vec4(in_position, 1.0);
}
