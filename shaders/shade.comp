#version 450
// The compute raster's shade pass, one invocation per pixel: the visibility buffer's triangle, its
// perspective-correct barycentrics from the pixel's ray (ray_triangle.glsl), the interpolated normal,
// position and state colour (over the texture, or the triangle's face colour, where there are some), the headlight, and
// the wireframe from the distance in pixels to the triangle's edges. Only the tiles a triangle touched are shaded (tiles.comp); the rest of the image is
// filled with the background beforehand, which the pixels here that no triangle won keep. The result is
// packed in the target's byte order and copied into its image. (A full-screen fragment pass doing the same cost 4x more on lavapipe:
// docs/PERFORMANCE.md.)
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "shading.glsl"
#include "ray_triangle.glsl"

layout(binding = SHADE_BINDING_VISIBILITY) uniform usamplerBuffer visibility;  // rg32ui: triangle, depth
layout(binding = SHADE_BINDING_TRIANGLES) uniform usamplerBuffer triangles;    // rgb32ui
layout(binding = SHADE_BINDING_POSITIONS) uniform samplerBuffer positions;     // rgb32f
layout(binding = SHADE_BINDING_NORMALS) uniform samplerBuffer normals;         // rgba32f
layout(binding = SHADE_BINDING_FLAGS) uniform usamplerBuffer flags;            // r32ui
layout(binding = SHADE_BINDING_COLOUR, r32ui) uniform writeonly uimageBuffer colour_out;
layout(binding = SHADE_BINDING_TILE_LIST) uniform usamplerBuffer tile_list;    // r32ui
layout(std430, binding = SHADE_BINDING_DISPATCH) readonly buffer Dispatch { DispatchArgs args; };
layout(binding = SHADE_BINDING_FACE_COLOURS) uniform samplerBuffer face_colours;  // rgba8, by triangle
layout(binding = SHADE_BINDING_UVS) uniform samplerBuffer uvs;                    // rg32f, 3 a triangle
layout(binding = SHADE_BINDING_TEXTURE) uniform sampler2D surface_texture;
layout(local_size_x = SHADE_TILE, local_size_y = SHADE_TILE) in;
layout(push_constant) uniform Constants { ShadeConstants pc; };
// A pipeline each: llvmpipe runs a branch's code even where every lane skips it.
layout(constant_id = 0) const bool WIREFRAME = false;
layout(constant_id = 1) const bool FACE_COLOURS = false;
layout(constant_id = 2) const bool TEXTURE = false;

vec3 position(uint v) { return texelFetch(positions, int(v)).xyz; }
uint flag(uint v) { return texelFetch(flags, int(v)).x; }
vec3 normal_of(uint v) { return texelFetch(normals, int(v)).xyz; }

void write(uint i, vec3 rgb) {
  imageStore(colour_out, int(i), uvec4(packUnorm4x8(pc.bgra != 0u ? vec4(rgb.bgr, 1.0) : vec4(rgb, 1.0))));
}

void shade(uvec2 pixel) {
  uint i = pixel.y * pc.width + pixel.x;
  uvec2 key = texelFetch(visibility, int(i)).xy;
  if (key.y == VISIBILITY_EMPTY) return;  // the background, filled beforehand
  uvec3 corner = texelFetch(triangles, int(key.x)).xyz;
  uint i0 = corner.x, i1 = corner.y, i2 = corner.z;
  vec3 a = position(i0), b = position(i1), c = position(i2);
  vec2 centre = vec2(pixel) + 0.5;
  vec3 direction = pc.d0.xyz + centre.x * pc.dx.xyz + centre.y * pc.dy.xyz;
  PlaneHit h = plane_hit(pc.eye.xyz, a, b, c);
  vec3 u = plane_u(h, direction);
  float s = u.x + u.y + u.z;
  vec3 w = u / s;
  vec3 base = FACE_COLOURS ? texelFetch(face_colours, int(key.x)).rgb : pc.base_colour.rgb;
  // Each barycentric is a ratio of functions affine in the pixel, u_i / sum: its gradient in pixels gives the
  // texture's footprint (its mip level) and, for the wireframe, the distance in pixels to an edge.
  vec3 gx = vec3(0.0), gy = vec3(0.0);
  if (WIREFRAME || TEXTURE) {
    vec3 ux = plane_u(h, pc.dx.xyz), uy = plane_u(h, pc.dy.xyz);
    float sx = ux.x + ux.y + ux.z, sy = uy.x + uy.y + uy.z;
    gx = (ux * s - u * sx) / (s * s);
    gy = (uy * s - u * sy) / (s * s);
  }
  if (TEXTURE) {
    int t = 3 * int(key.x);
    vec2 t0 = texelFetch(uvs, t).xy, t1 = texelFetch(uvs, t + 1).xy, t2 = texelFetch(uvs, t + 2).xy;
    if (!isnan(t0.x)) {
      vec2 uv = w.x * t0 + w.y * t1 + w.z * t2;
      vec2 du = gx.x * t0 + gx.y * t1 + gx.z * t2, dv = gy.x * t0 + gy.y * t1 + gy.z * t2;
      base = textureGrad(surface_texture, image_uv(uv), vec2(du.x, -du.y), vec2(dv.x, -dv.y)).rgb;
    }
  }
  vec3 colour = w.x * state_colour(flag(i0), base) + w.y * state_colour(flag(i1), base) + w.z * state_colour(flag(i2), base);
  vec3 normal = w.x * normal_of(i0) + w.y * normal_of(i1) + w.z * normal_of(i2);
  colour = headlight(colour, normal, w.x * a + w.y * b + w.z * c, pc.eye.xyz, pc.key_light.xyz);
  if (WIREFRAME) {
    vec3 distance = abs(w) / max(sqrt(gx * gx + gy * gy), 1e-20);
    if (min(min(distance.x, distance.y), distance.z) < 0.5) colour = pc.wire_colour.rgb;
  }
  write(i, colour);
}

void main() {
  uint tiles_x = (pc.width + SHADE_TILE - 1) / SHADE_TILE;
  for (uint e = gl_WorkGroupID.x; e < args.count; e += gl_NumWorkGroups.x) {
    uint tile = texelFetch(tile_list, int(e)).x;
    uvec2 pixel = uvec2(tile % tiles_x, tile / tiles_x) * SHADE_TILE + gl_LocalInvocationID.xy;
    if (pixel.x < pc.width && pixel.y < pc.height) shade(pixel);
  }
}
