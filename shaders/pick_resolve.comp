#version 450
// Turns the winning key of pick.comp into the full result: barycentrics, the hit point, the nearest corner.
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_gpu_shader_int64 : require
#include "shared.h"
#include "ray_triangle.glsl"

layout(local_size_x = 1) in;
layout(std430, binding = RESOLVE_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, binding = RESOLVE_BINDING_TRIANGLES) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = RESOLVE_BINDING_NEAREST) readonly buffer Nearest { uint64_t nearest; };
layout(std430, binding = RESOLVE_BINDING_RESULT) writeonly buffer Result { PickResult result; };
layout(push_constant) uniform Constants { PickConstants pc; };

vec3 position(uint v) { return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]); }

void main() {
  if (nearest == 0xffffffffffffffffUL) {
    result.hit = 0u;
    return;
  }
  uint t = uint(nearest & 0xffffffffUL);
  float dist = uintBitsToFloat(uint(nearest >> 32));
  uint i0 = triangles[3 * t], i1 = triangles[3 * t + 1], i2 = triangles[3 * t + 2];
  vec3 a = position(i0), b = position(i1), c = position(i2);
  float again;
  vec3 w;
  intersect(pc.origin.xyz, make_shear(pc.direction.xyz), a, b, c, again, w);  // the same test as pick.comp
  vec3 hit = pc.origin.xyz + dist * pc.direction.xyz;
  float da = distance(hit, a), db = distance(hit, b), dc = distance(hit, c);
  uint corner = da <= db && da <= dc ? i0 : (db <= dc ? i1 : i2);
  result.hit = 1u;
  result.triangle = t;
  result.vertex = corner;
  result.barycentric = vec4(w, 0.0);
  result.position = vec4(hit, dist);
}
