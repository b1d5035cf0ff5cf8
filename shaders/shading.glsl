// The surface colour both rasters share: per-vertex state colours (or a heat map's, packed in the flags)
// over the surface's colour (one colour, or the triangle's own),
// and a two-sided headlight (the normal is turned towards the eye, so any mesh reads well whatever its
// orientation).
bool has_state_colour(uint flags) {
  return (flags & (VERTEX_HOVERED | VERTEX_SELECTED | VERTEX_HANDLE | VERTEX_FIXED | VERTEX_COLOURED)) != 0u;
}

vec3 state_colour(uint flags, vec3 base) {
  if ((flags & VERTEX_HOVERED) != 0u) return vec3(1.0, 0.9, 0.2);
  if ((flags & VERTEX_SELECTED) != 0u) return vec3(0.3, 0.9, 0.4);
  if ((flags & VERTEX_HANDLE) != 0u) return vec3(0.95, 0.35, 0.15);
  if ((flags & VERTEX_FIXED) != 0u) return vec3(0.25, 0.45, 0.95);
  if ((flags & VERTEX_COLOURED) != 0u) return unpackUnorm4x8(flags).yzw;
  return base;
}

// `key`: the highlight's light comes from the eye's direction shifted by it (up and right on the screen).
vec3 headlight(vec3 colour, vec3 normal, vec3 position, vec3 eye, vec3 key) {
  vec3 to_eye = normalize(eye - position);
  vec3 n = normalize(normal);
  if (dot(n, to_eye) < 0.0) n = -n;
  float diffuse = max(dot(n, to_eye), 0.0);
  vec3 half_vector = normalize(to_eye + normalize(key + to_eye));
  float specular = max(dot(n, half_vector), 0.0);  // to the 32nd power, by squaring (pow is slow on lavapipe)
  specular *= specular;
  specular *= specular;
  specular *= specular;
  specular *= specular;
  specular *= specular;
  return colour * (0.22 + 0.78 * diffuse) + vec3(0.12) * specular;
}

// A texture coordinate as the renderer stores it (OBJ's v up) in Vulkan's image space (rows from the top).
vec2 image_uv(vec2 uv) { return vec2(uv.x, 1.0 - uv.y); }
