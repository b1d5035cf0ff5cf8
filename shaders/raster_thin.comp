#version 450
// The compute raster's thin-triangle path: one invocation per triangle raster.comp found thin (a box mostly
// empty, as a sliver's) walks its box row by row, each row only over the columns the triangle reaches.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_atomic_int64 : require
#extension GL_ARB_gpu_shader_int64 : require
#include "shared.h"
#include "raster.glsl"

layout(local_size_x = RASTER_GROUP) in;
layout(binding = RASTER_BINDING_SCREEN) uniform samplerBuffer screen;        // rgba32f
layout(binding = RASTER_BINDING_TRIANGLES) uniform usamplerBuffer triangles;  // rgb32ui
layout(std430, binding = RASTER_BINDING_VISIBILITY) buffer Visibility { uint64_t visibility[]; };
layout(std430, binding = RASTER_BINDING_LARGE) readonly buffer Large { uint large[]; };
layout(std430, binding = RASTER_BINDING_DISPATCH) readonly buffer Dispatch { RasterDispatch lists; };
layout(push_constant) uniform Constants { RasterConstants pc; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= lists.thin.count) return;
  uint t = large[2u * pc.count - 1u - i];
  uvec3 v = texelFetch(triangles, int(t)).xyz;
  RasterTriangle r;
  if (!setup_triangle(texelFetch(screen, int(v.x)).xyz, texelFetch(screen, int(v.y)).xyz, texelFetch(screen, int(v.z)).xyz, r))
    return;
  ivec4 box = pixel_box(r, pc.width, pc.height);
  // One loop, as in raster.comp: x runs over the current row's columns, and the step past a row's last
  // column moves to the next row's first, so that a row costs its columns (one when it has none).
  ivec2 span = strip_columns(r, float(box.y) + 0.5, float(box.y) + 0.5, box);
  for (ivec2 p = ivec2(span.x, box.y); p.y <= box.w;) {
    uint64_t key;
    if (p.x <= span.y && cover(r, p, t, key)) atomicMin(visibility[uint(p.y) * pc.width + uint(p.x)], key);
    if (++p.x > span.y) {
      ++p.y;
      span = strip_columns(r, float(p.y) + 0.5, float(p.y) + 0.5, box);
      p.x = span.x;
    }
  }
}
