#version 450
// The compute raster's small-triangle path: one invocation per triangle walks the pixel centres of its
// bounding box and keeps the nearest triangle per pixel with a 64-bit atomicMin (Schuetz, Kerbl and
// Wimmer 2021). Triangles with a large box, and those the near plane cuts, go to raster_large.comp.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_ARB_gpu_shader_int64 : require
#include "shared.h"
#include "raster.glsl"

layout(local_size_x = RASTER_GROUP) in;
layout(binding = RASTER_BINDING_SCREEN) uniform samplerBuffer screen;        // rgba32f
layout(binding = RASTER_BINDING_TRIANGLES) uniform usamplerBuffer triangles;  // rgb32ui
layout(std430, binding = RASTER_BINDING_VISIBILITY) buffer Visibility { uint64_t visibility[]; };
layout(std430, binding = RASTER_BINDING_LARGE) buffer Large { uint large[]; };
layout(std430, binding = RASTER_BINDING_DISPATCH) buffer Dispatch { DispatchArgs args; };
layout(push_constant) uniform Constants { RasterConstants pc; };

void defer(uint entry) {
  uint i = atomicAdd(args.count, 1u);
  large[i] = entry;
  if (i * LARGE_SPLITS < LARGE_MAX_GROUPS) atomicAdd(args.x, LARGE_SPLITS);
}

void main() {
  uint t = gl_GlobalInvocationID.x;
  if (t >= pc.count) return;
  uvec3 i = texelFetch(triangles, int(t)).xyz;
  vec4 a = texelFetch(screen, int(i.x)), b = texelFetch(screen, int(i.y)), c = texelFetch(screen, int(i.z));
  int before = int(a.w < 0.0) + int(b.w < 0.0) + int(c.w < 0.0);
  if (before == 3) return;  // wholly before the near plane
  if (before > 0) {
    // Clipped against the near plane: a triangle (one vertex in front) or a quad (two), in halves.
    defer(t << 1);
    if (before == 1) defer(t << 1 | 1u);
    return;
  }
  if (min(min(a.z, b.z), c.z) > 1.0) return;  // wholly beyond the far plane
  RasterTriangle r;
  if (!setup_triangle(a.xyz, b.xyz, c.xyz, r)) return;
  ivec4 box = pixel_box(r, pc.width, pc.height);
  if (box.x > box.z || box.y > box.w) return;  // no pixel centre inside: most triangles of a dense mesh
  if ((box.z - box.x + 1) * (box.w - box.y + 1) > int(pc.large_threshold)) {
    defer(t << 1);
    return;
  }
  // One loop over the box's pixels, not one per row: in SIMD a loop runs as long as its longest lane, and
  // nested loops as long as the tallest box times the widest one.
  for (ivec2 p = box.xy; p.y <= box.w; p = p.x < box.z ? ivec2(p.x + 1, p.y) : ivec2(box.x, p.y + 1)) {
    uint64_t key;
    if (cover(r, p, t, key)) atomicMin(visibility[uint(p.y) * pc.width + uint(p.x)], key);
  }
}
