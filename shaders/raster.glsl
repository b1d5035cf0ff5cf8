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
  float area, inv_area;  // edge(b, c, a) (twice the area in pixels) and its inverse
};

// False for a triangle of zero area (it covers no pixel) or a vertex that is not finite.
bool setup_triangle(vec3 a, vec3 b, vec3 c, out RasterTriangle r) {
  r.a = a;
  r.b = b;
  r.c = c;
  r.tl_bc = r.tl_ca = r.tl_ab = false;
  r.area = r.inv_area = 0.0;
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
  r.area = area;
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

// The columns x0..x1 (empty when x0 > x1) of the box whose pixel centres the triangle may own in the rows
// whose centres lie in y0..y1: its x extent within that strip, both widened by a slack past float rounding
// (16 ulps of the largest coordinate, in the intersections here and in cover()'s edge functions). cover()
// still decides each pixel; this only spares a thin triangle the empty part of its box. Beyond 2^16 pixels
// from the origin the slack outgrows the saving: the box's columns.
ivec2 strip_columns(RasterTriangle r, float y0, float y1, ivec4 box) {
  vec2 v[3] = vec2[3](r.a.xy, r.b.xy, r.c.xy);
  vec2 extent = max(max(abs(v[0]), abs(v[1])), abs(v[2]));
  float largest = max(extent.x, extent.y);
  if (largest > 65536.0) return box.xz;
  float slack = 1.0 / 32.0 + largest * (1.0 / 524288.0);
  vec2 strip = vec2(y0 - slack, y1 + slack);
  float lo = float(box.z) + 1.0, hi = float(box.x) - 1.0;
  // A convex polygon's extent within a strip is its boundary's: each edge's part within the strip.
  for (int i = 0; i < 3; ++i) {
    vec2 p = v[i], q = v[(i + 1) % 3];
    if (max(p.y, q.y) < strip.x || min(p.y, q.y) > strip.y) continue;
    float dy = q.y - p.y;
    vec2 t = dy == 0.0 ? vec2(0.0, 1.0) : clamp((strip - p.y) / dy, 0.0, 1.0);
    vec2 x = p.x + t * (q.x - p.x);
    lo = min(lo, min(x.x, x.y));
    hi = max(hi, max(x.x, x.y));
  }
  // Centres x + 0.5 within lo - slack .. hi + slack, clamped as floats before the conversion.
  lo = clamp(lo - slack - 0.5, float(box.x) - 1.0, float(box.z) + 1.0);
  hi = clamp(hi + slack - 0.5, float(box.x) - 1.0, float(box.z) + 1.0);
  return ivec2(max(int(ceil(lo)), box.x), min(int(floor(hi)), box.z));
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
