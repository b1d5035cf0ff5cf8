#version 450
// Per-vertex normals of the current positions: a gather over each vertex's incident triangles from a CSR
// adjacency built once (no float atomics), area-weighted, normalised.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = NORMALS_GROUP) in;
layout(std430, binding = NORMALS_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, binding = NORMALS_BINDING_TRIANGLES) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = NORMALS_BINDING_OFFSETS) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = NORMALS_BINDING_INCIDENT) readonly buffer Incident { uint incident[]; };
layout(std430, binding = NORMALS_BINDING_NORMALS) writeonly buffer Normals { vec4 normals[]; };
layout(push_constant) uniform Constants { NormalsConstants pc; };

vec3 position(uint v) { return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]); }

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.vertex_count) return;
  vec3 sum = vec3(0.0);
  for (uint q = offsets[v]; q < offsets[v + 1]; ++q) {
    uint t = incident[q];
    vec3 a = position(triangles[3 * t]), b = position(triangles[3 * t + 1]), c = position(triangles[3 * t + 2]);
    sum += cross(b - a, c - a);  // twice the area times the unit normal
  }
  float len = length(sum);
  normals[v] = vec4(len > 0.0 ? sum / len : vec3(0.0, 0.0, 1.0), 0.0);
}
