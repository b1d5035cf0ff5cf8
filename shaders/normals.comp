#version 450
// Per-vertex normals of the current positions: a gather of faces.comp's area-weighted normals over each
// vertex's incident triangles from a CSR adjacency built once (no float atomics), normalised.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = NORMALS_GROUP) in;
layout(binding = NORMALS_BINDING_OFFSETS) uniform usamplerBuffer offsets;    // r32ui
layout(binding = NORMALS_BINDING_INCIDENT) uniform usamplerBuffer incident;  // r32ui
layout(binding = NORMALS_BINDING_NORMALS, rgba32f) uniform writeonly imageBuffer normals;
layout(binding = NORMALS_BINDING_FACES_READ) uniform samplerBuffer faces;  // rgba32f
layout(push_constant) uniform Constants { NormalsConstants pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.count) return;
  vec3 sum = vec3(0.0);
  uint end = texelFetch(offsets, int(v + 1)).x;
  for (uint q = texelFetch(offsets, int(v)).x; q < end; ++q) sum += texelFetch(faces, int(texelFetch(incident, int(q)).x)).xyz;
  float len = length(sum);
  imageStore(normals, int(v), vec4(len > 0.0 ? sum / len : vec3(0.0, 0.0, 1.0), 0.0));
}
