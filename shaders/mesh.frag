#version 450
// Two-sided headlight shading: the normal is turned towards the eye, so any mesh reads well whatever its
// orientation; the wireframe pass draws flat colour.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_colour;
layout(push_constant) uniform Constants { DrawConstants pc; };
layout(location = 0) out vec4 out_colour;

void main() {
  if (pc.base_colour.a < 0.5) {
    out_colour = vec4(in_colour, 1.0);
    return;
  }
  vec3 to_eye = normalize(pc.eye.xyz - in_position);
  vec3 n = normalize(in_normal);
  if (dot(n, to_eye) < 0.0) n = -n;
  float diffuse = max(dot(n, to_eye), 0.0);
  vec3 half_vector = normalize(to_eye + normalize(vec3(0.3, 0.6, 0.0) + to_eye));
  float specular = pow(max(dot(n, half_vector), 0.0), 32.0);
  vec3 colour = in_colour * (0.22 + 0.78 * diffuse) + vec3(0.12) * specular;
  out_colour = vec4(colour, 1.0);
}
