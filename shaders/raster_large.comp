#version 450
// The compute raster's large-triangle path: each triangle raster.comp deferred is LARGE_SPLITS work
// items, each walking every LARGE_SPLITS-th row of 8x8 pixel blocks of its box (those blocks of the row the
// triangle reaches), one invocation per pixel;
// the workgroups stride over the work items. Triangles the near plane cuts are clipped here.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_ARB_gpu_shader_int64 : require
#include "shared.h"
#include "raster.glsl"

layout(local_size_x = LARGE_BLOCK, local_size_y = LARGE_BLOCK) in;
layout(binding = RASTER_BINDING_SCREEN) uniform samplerBuffer screen;        // rgba32f
layout(binding = RASTER_BINDING_CLIP) uniform samplerBuffer clip;            // rgba32f
layout(binding = RASTER_BINDING_TRIANGLES) uniform usamplerBuffer triangles;  // rgb32ui
layout(std430, binding = RASTER_BINDING_VISIBILITY) buffer Visibility { uint64_t visibility[]; };
layout(std430, binding = RASTER_BINDING_LARGE) readonly buffer Large { uint large[]; };
layout(std430, binding = RASTER_BINDING_DISPATCH) readonly buffer Dispatch { RasterDispatch lists; };
layout(push_constant) uniform Constants { RasterConstants pc; };

// Where the near plane (clip z = 0) cuts the edge between vertices i and j, both ways round the same
// bits (the lower index first), so that two triangles sharing a clipped edge share its clipped end.
vec3 near_point(uint i, uint j) {
  if (i > j) {
    uint k = i;
    i = j;
    j = k;
  }
  vec4 p = texelFetch(clip, int(i)), q = texelFetch(clip, int(j));
  vec4 m = mix(p, q, p.z / (p.z - q.z));
  vec2 ndc = m.xy / m.w;
  return vec3((ndc.x * 0.5 + 0.5) * float(pc.width), (ndc.y * 0.5 + 0.5) * float(pc.height), 0.0);
}

// The screen triangle of an entry: the triangle itself, or one half of what the near plane leaves.
void entry_triangle(uint entry, out vec3 p0, out vec3 p1, out vec3 p2) {
  uint t = entry >> 1;
  uvec3 i = texelFetch(triangles, int(t)).xyz;
  uint v[3] = uint[3](i.x, i.y, i.z);
  vec4 s[3] = vec4[3](texelFetch(screen, int(v[0])), texelFetch(screen, int(v[1])), texelFetch(screen, int(v[2])));
  p0 = s[0].xyz;
  p1 = s[1].xyz;
  p2 = s[2].xyz;
  int before = int(s[0].w < 0.0) + int(s[1].w < 0.0) + int(s[2].w < 0.0);
  if (before == 0) return;
  // Rotate so that the odd one out is first: the one vertex in front (before == 2) or behind (1).
  int k = 0;
  for (int i = 0; i < 3; ++i)
    if ((s[i].w < 0.0) == (before == 1)) k = i;
  uint i0 = v[k], i1 = v[(k + 1) % 3], i2 = v[(k + 2) % 3];
  if (before == 2) {  // i0 in front: one triangle
    p0 = s[k].xyz;
    p1 = near_point(i0, i1);
    p2 = near_point(i0, i2);
  } else if ((entry & 1u) == 0u) {  // i0 behind: the quad near(i0,i1), i1, i2, near(i0,i2)
    p0 = near_point(i0, i1);
    p1 = s[(k + 1) % 3].xyz;
    p2 = s[(k + 2) % 3].xyz;
  } else {
    p0 = near_point(i0, i1);
    p1 = s[(k + 2) % 3].xyz;
    p2 = near_point(i0, i2);
  }
}

void main() {
  uint items = lists.large.count * LARGE_SPLITS;
  for (uint item = gl_WorkGroupID.x; item < items; item += gl_NumWorkGroups.x) {
    uint entry = large[item / LARGE_SPLITS];
    int split = int(item % LARGE_SPLITS);
    vec3 p0, p1, p2;
    entry_triangle(entry, p0, p1, p2);
    RasterTriangle r;
    if (!setup_triangle(p0, p1, p2, r)) continue;
    ivec4 box = pixel_box(r, pc.width, pc.height);
    if (box.x > box.z || box.y > box.w) continue;
    int blocks_y = (box.w - box.y) / LARGE_BLOCK + 1;
    for (int by = split; by < blocks_y; by += int(LARGE_SPLITS)) {
      // Only the blocks of this row that the triangle reaches (the grid stays aligned to the box).
      int y0 = box.y + by * LARGE_BLOCK;
      ivec2 columns = strip_columns(r, float(y0) + 0.5, float(min(y0 + LARGE_BLOCK - 1, box.w)) + 0.5, box);
      for (int bx = (columns.x - box.x) / LARGE_BLOCK; bx <= (columns.y - box.x) / LARGE_BLOCK && columns.x <= columns.y; ++bx) {
        ivec2 pixel = box.xy + ivec2(bx, by) * LARGE_BLOCK + ivec2(gl_LocalInvocationID.xy);
        if (pixel.x > box.z || pixel.y > box.w) continue;
        uint64_t key;
        if (cover(r, pixel, entry >> 1, key)) atomicMin(visibility[uint(pixel.y) * pc.width + uint(pixel.x)], key);
      }
    }
  }
}
