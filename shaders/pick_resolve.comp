#version 450
// Turns a winning key into the full result: barycentrics, the hit point, the nearest corner. The key is
// pick.comp's (the ray cast) or the visibility buffer's at the cursor (what is on screen): either way
// only its triangle is used, met by the ray (the same test as pick.comp's, or the triangle's plane).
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
  result.hit = 0u;
  if (uint(nearest >> 32) == VISIBILITY_EMPTY) return;
  uint t = uint(nearest & 0xffffffffUL);
  uint i0 = triangles[3 * t], i1 = triangles[3 * t + 1], i2 = triangles[3 * t + 2];
  vec3 a = position(i0), b = position(i1), c = position(i2);
  float dist;
  vec3 w;
  if (!intersect(pc.origin.xyz, make_shear(pc.direction.xyz), a, b, c, dist, w)) {
    // The cursor's ray passes just beside the triangle the visibility buffer holds at its pixel (whose
    // centre the triangle covers): its plane.
    PlaneHit h = plane_hit(pc.origin.xyz, a, b, c);
    vec3 u = plane_u(h, pc.direction.xyz);
    float s = u.x + u.y + u.z;
    if (s == 0.0) return;  // the ray lies in the triangle's plane
    w = u / s;
    dist = h.volume / s;
  }
  vec3 hit = pc.origin.xyz + dist * pc.direction.xyz;
  float da = distance(hit, a), db = distance(hit, b), dc = distance(hit, c);
  uint corner = da <= db && da <= dc ? i0 : (db <= dc ? i1 : i2);
  result.hit = 1u;
  result.triangle = t;
  result.vertex = corner;
  result.barycentric = vec4(w, 0.0);
  result.position = vec4(hit, dist);
}
