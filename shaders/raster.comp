#version 450
// The compute raster's small-triangle path: one invocation per triangle walks the pixel centres of its
// bounding box and keeps the nearest triangle per pixel with a 64-bit atomicMin (Schuetz, Kerbl and
// Wimmer 2021). Thin triangles (a box mostly empty) go to raster_thin.comp; triangles of many pixels, and
// those the near plane cuts, to raster_large.comp.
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
layout(std430, binding = RASTER_BINDING_DISPATCH) buffer Dispatch { DispatchArgs lists[2]; };  // RasterDispatch: large, thin
layout(push_constant) uniform Constants { RasterConstants pc; };

// Appends an entry to the large list (from the front of the list buffer) or the thin one (from its back: a
// triangle is one thin entry or at most two large ones, so the two never meet). One call site for both,
// since llvmpipe runs each atomic as a loop over the lanes, active or not.
void defer(uint entry, bool thin) {
  uint list = thin ? 1u : 0u;
  uint i = atomicAdd(lists[list].count, 1u);
  large[thin ? 2u * pc.count - 1u - i : i] = entry;
  if (thin ? i % RASTER_GROUP == 0u : i * LARGE_SPLITS < LARGE_MAX_GROUPS) atomicAdd(lists[list].x, thin ? 1u : LARGE_SPLITS);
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
    defer(t << 1, false);
    if (before == 1) defer(t << 1 | 1u, false);
    return;
  }
  if (min(min(a.z, b.z), c.z) > 1.0) return;  // wholly beyond the far plane
  RasterTriangle r;
  if (!setup_triangle(a.xyz, b.xyz, c.xyz, r)) return;
  ivec4 box = pixel_box(r, pc.width, pc.height);
  if (box.x > box.z || box.y > box.w) return;  // no pixel centre inside: most triangles of a dense mesh
  // The box walked whole unless it is mostly empty (a sliver's): then row by row, over the columns the
  // triangle reaches in each (raster_thin.comp), or, past the threshold, by the large path.
  int rows = box.w - box.y + 1, area = (box.z - box.x + 1) * rows;
  float thin_work = 0.5 * r.area + 2.0 * float(rows);  // the pixels the row-by-row walk tests, about
  if (area > int(pc.large_threshold) || float(area) > THIN_RATIO * thin_work) {
    bool thin = thin_work <= float(pc.large_threshold);
    defer(thin ? t : t << 1, thin);
    return;
  }
  // One loop over the box's pixels, not one per row: in SIMD a loop runs as long as its longest lane, and
  // nested loops as long as the tallest box times the widest one.
  for (ivec2 p = box.xy; p.y <= box.w; p = p.x < box.z ? ivec2(p.x + 1, p.y) : ivec2(box.x, p.y + 1)) {
    uint64_t key;
    if (cover(r, p, t, key)) atomicMin(visibility[uint(p.y) * pc.width + uint(p.x)], key);
  }
}
