#version 450
// The hardware raster's textured draw: a vertex per triangle corner (gl_VertexIndex = 3 triangle + corner,
// no index buffer), so that corners of one vertex on a texture seam take their own coordinates. It reads the
// vertex from the same texel buffers as the compute raster and passes on what mesh.vert does, with the
// corner's texture coordinate and the triangle's face colour (flat: no gl_PrimitiveID is needed).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "shading.glsl"

layout(set = 0, binding = TEXTURED_BINDING_TRIANGLES) uniform usamplerBuffer triangles;  // rgb32ui
layout(set = 0, binding = TEXTURED_BINDING_POSITIONS) uniform samplerBuffer positions;   // rgb32f
layout(set = 0, binding = TEXTURED_BINDING_NORMALS) uniform samplerBuffer normals;       // rgba32f
layout(set = 0, binding = TEXTURED_BINDING_FLAGS) uniform usamplerBuffer flags;          // r32ui
layout(set = 0, binding = TEXTURED_BINDING_FACE_COLOURS) uniform samplerBuffer face_colours;  // rgba8
layout(set = 0, binding = TEXTURED_BINDING_UVS) uniform samplerBuffer uvs;               // rg32f, 3 a triangle
layout(push_constant) uniform Constants { DrawConstants pc; };

layout(location = 0) out vec3 out_position;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec3 out_state;
layout(location = 3) out float out_surface;
layout(location = 4) out vec2 out_uv;
layout(location = 5) flat out vec4 out_face;  // rgb: the triangle's colour; a: 1 where it is textured

void main() {
  int triangle = gl_VertexIndex / 3, corner = gl_VertexIndex - 3 * triangle;
  uint v = texelFetch(triangles, triangle)[corner];
  vec3 position = texelFetch(positions, int(v)).xyz;
  uint state_flags = texelFetch(flags, int(v)).x;
  out_position = position;
  out_normal = texelFetch(normals, int(v)).xyz;
  bool state = has_state_colour(state_flags);
  out_state = state ? state_colour(state_flags, vec3(0.0)) : vec3(0.0);
  out_surface = state ? 0.0 : 1.0;
  vec2 uv = texelFetch(uvs, gl_VertexIndex).xy;
  bool textured = !isnan(uv.x);
  out_uv = textured ? image_uv(uv) : vec2(0.0);
  out_face = vec4(pc.face_colours != 0u ? texelFetch(face_colours, triangle).rgb : pc.base_colour.rgb, textured ? 1.0 : 0.0);
  gl_Position = pc.view_projection * vec4(position, 1.0);
}
