// The pixel test both raster passes share, so that a triangle drawn by either covers exactly the same
// pixels. Vertices are in pixel coordinates (origin top-left, centres at +0.5) with NDC depth in z.
//
// Watertight by construction: edge(a, b, p) is evaluated relative to the pixel centre, so edge(b, a, p)
// is exactly its negation in floating point (the products only swap places), and `precise` forbids the
// fused multiply-adds that would break that. Each triangle is turned clockwise on the screen, so a shared
// edge runs in opposite directions in its two triangles and the top-left rule gives a pixel centre on it
// to exactly one of them. The vertices come from one projection per vertex (project.comp), the same bits
// in every triangle.

float edge(vec2 a, vec2 b, vec2 p) {
  precise float e = (a.x - p.x) * (b.y - p.y) - (a.y - p.y) * (b.x - p.x);
  return e;
}

// An edge a -> b of a clockwise (y down) triangle owns the pixel centres on it when it is a top edge
// (horizontal, running right) or a left edge (running up).
bool top_left(vec2 a, vec2 b) {
  vec2 d = b - a;
  return d.y < 0.0 || (d.y == 0.0 && d.x > 0.0);
}

bool owns(float e, bool tl) { return e > 0.0 || (e == 0.0 && tl); }

struct RasterTriangle {
  vec3 a, b, c;          // clockwise on the screen
  bool tl_bc, tl_ca, tl_ab;
  float inv_area;        // 1 / edge(b, c, a)
};

// False for a triangle of zero area (it covers no pixel) or a vertex that is not finite.
bool setup_triangle(vec3 a, vec3 b, vec3 c, out RasterTriangle r) {
  r.a = a;
  r.b = b;
  r.c = c;
  r.tl_bc = r.tl_ca = r.tl_ab = false;
  r.inv_area = 0.0;
  if (any(isnan(a)) || any(isnan(b)) || any(isnan(c)) || any(isinf(a)) || any(isinf(b)) || any(isinf(c))) return false;
  float area = edge(b.xy, c.xy, a.xy);
  if (area == 0.0) return false;
  if (area < 0.0) {
    r.b = c;
    r.c = b;
    area = -area;
  }
  r.tl_bc = top_left(r.b.xy, r.c.xy);
  r.tl_ca = top_left(r.c.xy, r.a.xy);
  r.tl_ab = top_left(r.a.xy, r.b.xy);
  r.inv_area = 1.0 / area;
  return true;
}

// The pixels whose centres the triangle's bounding box holds, clipped to the image: x0..x1, y0..y1
// (empty when x0 > x1 or y0 > y1). Clamped as floats first, so that a far-off vertex cannot overflow.
ivec4 pixel_box(RasterTriangle r, uint width, uint height) {
  vec2 lo = min(min(r.a.xy, r.b.xy), r.c.xy) - 0.5, hi = max(max(r.a.xy, r.b.xy), r.c.xy) - 0.5;
  vec2 size = vec2(width, height);
  lo = clamp(lo, vec2(-1.0), size);
  hi = clamp(hi, vec2(-1.0), size);
  ivec2 p0 = max(ivec2(ceil(lo)), ivec2(0)), p1 = min(ivec2(floor(hi)), ivec2(width, height) - 1);
  return ivec4(p0, p1);
}

// The visibility key of pixel (x, y) if the triangle owns its centre and it lies before the far plane:
// depth bits << 32 | triangle (non-negative floats order as their bits, so atomicMin keeps the nearest).
bool cover(RasterTriangle r, ivec2 pixel, uint triangle, out uint64_t key) {
  vec2 p = vec2(pixel) + 0.5;
  float w0 = edge(r.b.xy, r.c.xy, p), w1 = edge(r.c.xy, r.a.xy, p), w2 = edge(r.a.xy, r.b.xy, p);
  key = 0ul;
  if (!owns(w0, r.tl_bc) || !owns(w1, r.tl_ca) || !owns(w2, r.tl_ab)) return false;
  float depth = (w0 * r.a.z + w1 * r.b.z + w2 * r.c.z) * r.inv_area;
  if (depth > 1.0) return false;
  key = (uint64_t(floatBitsToUint(max(depth, 0.0))) << 32) | uint64_t(triangle);
  return true;
}
