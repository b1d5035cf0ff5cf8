#version 450
// Each triangle's normal scaled by twice its area, once per triangle, for normals.comp to sum: a third
// of the position loads of a gather of every incident triangle's corners per vertex. (Writing it to the
// corners' slots of the vertices' lists instead, to save normals.comp an indirection, was slower: a
// scattered store costs more than a gather on lavapipe.)
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = NORMALS_GROUP) in;
layout(binding = NORMALS_BINDING_POSITIONS) uniform samplerBuffer positions;  // rgb32f
layout(binding = NORMALS_BINDING_TRIANGLES) uniform usamplerBuffer triangles;  // rgb32ui
layout(binding = NORMALS_BINDING_FACES, rgba32f) uniform writeonly imageBuffer faces;
layout(push_constant) uniform Constants { NormalsConstants pc; };

void main() {
  uint t = gl_GlobalInvocationID.x;
  if (t >= pc.count) return;
  uvec3 i = texelFetch(triangles, int(t)).xyz;
  vec3 a = texelFetch(positions, int(i.x)).xyz, b = texelFetch(positions, int(i.y)).xyz, c = texelFetch(positions, int(i.z)).xyz;
  imageStore(faces, int(t), vec4(cross(b - a, c - a), 0.0));
}
