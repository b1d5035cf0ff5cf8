#version 450
// The hardware raster's shading (the wireframe pass draws flat colour).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "shading.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_colour;
layout(push_constant) uniform Constants { DrawConstants pc; };
layout(location = 0) out vec4 out_colour;

void main() {
  out_colour = vec4(pc.base_colour.a < 0.5 ? in_colour : headlight(in_colour, in_normal, in_position, pc.eye.xyz, pc.key_light.xyz), 1.0);
}
