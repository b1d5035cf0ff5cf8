#version 450
// Each triangle's normal scaled by twice its area, once per triangle, for normals.comp to sum: a third
// of the position loads of a gather of every incident triangle's corners per vertex. (Writing it to the
// corners' slots of the vertices' lists instead, to save normals.comp an indirection, was slower: a
// scattered store costs more than a gather on lavapipe.)
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = NORMALS_GROUP) in;
layout(std430, binding = NORMALS_BINDING_POSITIONS) readonly buffer Positions { float positions[]; };
layout(std430, binding = NORMALS_BINDING_TRIANGLES) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = NORMALS_BINDING_FACES) writeonly buffer Faces { vec4 faces[]; };
layout(push_constant) uniform Constants { NormalsConstants pc; };

vec3 position(uint v) { return vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]); }

void main() {
  uint t = gl_GlobalInvocationID.x;
  if (t >= pc.count) return;
  vec3 a = position(triangles[3 * t]), b = position(triangles[3 * t + 1]), c = position(triangles[3 * t + 2]);
  faces[t] = vec4(cross(b - a, c - a), 0.0);
}
