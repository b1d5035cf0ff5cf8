#version 450
// Per-vertex normals of the current positions: a gather of faces.comp's area-weighted normals over each
// vertex's incident triangles from a CSR adjacency built once (no float atomics), normalised.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = NORMALS_GROUP) in;
layout(std430, binding = NORMALS_BINDING_OFFSETS) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = NORMALS_BINDING_INCIDENT) readonly buffer Incident { uint incident[]; };
layout(std430, binding = NORMALS_BINDING_NORMALS) writeonly buffer Normals { vec4 normals[]; };
layout(std430, binding = NORMALS_BINDING_FACES) readonly buffer Faces { vec4 faces[]; };
layout(push_constant) uniform Constants { NormalsConstants pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.count) return;
  vec3 sum = vec3(0.0);
  for (uint q = offsets[v]; q < offsets[v + 1]; ++q) sum += faces[incident[q]].xyz;
  float len = length(sum);
  normals[v] = vec4(len > 0.0 ? sum / len : vec3(0.0, 0.0, 1.0), 0.0);
}
