#version 450
// The compute raster's vertex stage: each vertex projected once, so that every triangle sharing it sees
// the same bits (raster.glsl's watertightness needs that). screen = (pixel x, pixel y, NDC depth, clip z):
// clip z < 0 marks a vertex before the near plane; clip keeps the clip coordinates for clipping.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = PROJECT_GROUP) in;
layout(binding = PROJECT_BINDING_POSITIONS) uniform samplerBuffer positions;  // rgb32f
layout(binding = PROJECT_BINDING_SCREEN, rgba32f) uniform writeonly imageBuffer screen;
layout(binding = PROJECT_BINDING_CLIP, rgba32f) uniform writeonly imageBuffer clip;
layout(push_constant) uniform Constants { RasterConstants pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.count) return;
  vec4 c = pc.view_projection * vec4(texelFetch(positions, int(v)).xyz, 1.0);
  imageStore(clip, int(v), c);
  // Vulkan's viewport transform: NDC -1 is the image's left (top) edge.
  vec3 ndc = c.xyz / c.w;
  imageStore(screen, int(v), vec4((ndc.x * 0.5 + 0.5) * float(pc.width), (ndc.y * 0.5 + 0.5) * float(pc.height), ndc.z, c.z));
}
