#version 450
// The compute raster's vertex stage: each vertex projected once, so that every triangle sharing it sees
// the same bits (raster.glsl's watertightness needs that). screen = (pixel x, pixel y, NDC depth, clip z):
// clip z < 0 marks a vertex before the near plane; clip keeps the clip coordinates for clipping.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = PROJECT_GROUP) in;
layout(std430, binding = PROJECT_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, binding = PROJECT_BINDING_SCREEN) writeonly buffer Screen { vec4 screen[]; };
layout(std430, binding = PROJECT_BINDING_CLIP) writeonly buffer Clip { vec4 clip[]; };
layout(push_constant) uniform Constants { RasterConstants pc; };

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.count) return;
  vec4 c = pc.view_projection * vec4(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2], 1.0);
  clip[v] = c;
  // Vulkan's viewport transform: NDC -1 is the image's left (top) edge.
  vec3 ndc = c.xyz / c.w;
  screen[v] = vec4((ndc.x * 0.5 + 0.5) * float(pc.width), (ndc.y * 0.5 + 0.5) * float(pc.height), ndc.z, c.z);
}
