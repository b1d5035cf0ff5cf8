#version 450
// The hardware raster's shading (the wireframe pass draws flat colour). Built twice: mesh_faces.frag
// defines FACE_COLOURS and reads the triangle's colour by gl_PrimitiveID, which needs the device's
// geometryShader feature (SPIR-V's Geometry capability); this one never reads it.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "shading.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_state;
layout(location = 3) in float in_surface;
layout(push_constant) uniform Constants { DrawConstants pc; };
layout(location = 0) out vec4 out_colour;
#ifdef FACE_COLOURS
layout(set = 0, binding = DRAW_BINDING_FACE_COLOURS) uniform samplerBuffer face_colours;  // rgba8, by triangle
#endif

void main() {
  vec3 surface = pc.base_colour.rgb;
#ifdef FACE_COLOURS
  if (pc.face_colours != 0u && pc.base_colour.a > 0.5) surface = texelFetch(face_colours, gl_PrimitiveID).rgb;
#endif
  vec3 colour = in_state + in_surface * surface;
  out_colour = vec4(pc.base_colour.a < 0.5 ? colour : headlight(colour, in_normal, in_position, pc.eye.xyz, pc.key_light.xyz), 1.0);
}
