#version 450
// Per-vertex normals of the current positions: each vertex sums cross(n_j - v, n_j+1 - v) over the runs of
// its neighbours that normal_fans.h builds once, one position load per entry (no float atomics, no
// per-face pass), and normalises. (Before: a per-face pass, then a gather of the face normals by incident
// triangle: 1.3 times the loads, a store per triangle and a dispatch more, 1.5 times the time at 416k and
// 2.1 times on armadillo; docs/PERFORMANCE.md, session 25.)
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = NORMALS_GROUP) in;
layout(binding = NORMALS_BINDING_POSITIONS) uniform samplerBuffer positions;  // rgb32f
layout(binding = NORMALS_BINDING_OFFSETS) uniform usamplerBuffer offsets;     // r32ui
layout(binding = NORMALS_BINDING_FANS) uniform usamplerBuffer fans;           // r32ui
layout(binding = NORMALS_BINDING_NORMALS, rgba32f) uniform writeonly imageBuffer normals;
layout(push_constant) uniform Constants { NormalsConstants pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.count) return;
  vec3 p = texelFetch(positions, int(v)).xyz, sum = vec3(0.0), previous = vec3(0.0);
  uint end = texelFetch(offsets, int(v + 1)).x;
  for (uint q = texelFetch(offsets, int(v)).x; q < end; ++q) {
    uint e = texelFetch(fans, int(q)).x;
    vec3 d = texelFetch(positions, int(e & ~NORMALS_FAN_START)).xyz - p;
    // A run's first entry closes no triangle.
    sum += (e & NORMALS_FAN_START) != 0u ? vec3(0.0) : cross(previous, d);
    previous = d;
  }
  float len = length(sum);
  imageStore(normals, int(v), vec4(len > 0.0 ? sum / len : vec3(0.0, 0.0, 1.0), 0.0));
}
