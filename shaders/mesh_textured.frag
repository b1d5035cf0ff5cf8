#version 450
// The hardware raster's textured shading: mesh.frag's, the surface's colour sampled from the texture where
// the triangle has texture coordinates (mip-mapped, by the coordinates' screen derivatives).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "shading.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_state;
layout(location = 3) in float in_surface;
layout(location = 4) in vec2 in_uv;
layout(location = 5) flat in vec4 in_face;
layout(set = 0, binding = TEXTURED_BINDING_TEXTURE) uniform sampler2D surface_texture;
layout(push_constant) uniform Constants { DrawConstants pc; };
layout(location = 0) out vec4 out_colour;

void main() {
  vec3 sampled = texture(surface_texture, in_uv).rgb;  // outside the branch: its derivatives need every lane
  vec3 surface = in_face.a > 0.5 ? sampled : in_face.rgb;
  out_colour = vec4(headlight(in_state + in_surface * surface, in_normal, in_position, pc.eye.xyz, pc.key_light.xyz), 1.0);
}
