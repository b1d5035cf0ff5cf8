#version 450
// GPU ray-pick: one invocation per triangle of the current positions, a watertight intersection test;
// the nearest hit wins through a 64-bit atomicMin on (depth bits << 32 | triangle). Non-negative floats
// order as their bit patterns.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_ARB_gpu_shader_int64 : require
#include "shared.h"
#include "ray_triangle.glsl"

layout(local_size_x = PICK_GROUP) in;
layout(std430, binding = PICK_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, binding = PICK_BINDING_TRIANGLES) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = PICK_BINDING_NEAREST) buffer Nearest { uint64_t nearest; };
layout(push_constant) uniform Constants { PickConstants pc; };

vec3 position(uint v) { return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]); }

void main() {
  uint t = gl_GlobalInvocationID.x;
  if (t >= pc.triangle_count) return;
  vec3 a = position(triangles[3 * t]), b = position(triangles[3 * t + 1]), c = position(triangles[3 * t + 2]);
  float dist;
  vec3 weights;
  if (!intersect(pc.origin.xyz, make_shear(pc.direction.xyz), a, b, c, dist, weights)) return;
  uint64_t key = (uint64_t(floatBitsToUint(dist)) << 32) | uint64_t(t);
  atomicMin(nearest, key);
}
