// Watertight ray/triangle intersection (Woop, Benthin and Wald 2013): the ray is sheared so that it runs
// along +z, and the hit test becomes three 2D edge functions. An edge shared by two triangles yields the
// same function in both (with opposite signs), so a ray through a vertex or along an edge never slips
// between them, as it can with Moller-Trumbore in float. Two-sided.
struct RayShear {
  int kx, ky, kz;
  vec3 s;  // (Sx, Sy, Sz)
};

RayShear make_shear(vec3 dir) {
  vec3 a = abs(dir);
  int kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
  int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
  if (dir[kz] < 0.0) {
    int t = kx;
    kx = ky;
    ky = t;
  }
  RayShear r;
  r.kx = kx;
  r.ky = ky;
  r.kz = kz;
  r.s = vec3(dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]);
  return r;
}

// True on a hit with t > 0; `weights` are the barycentric weights of a, b, c.
bool intersect(vec3 origin, RayShear r, vec3 a, vec3 b, vec3 c, out float t, out vec3 weights) {
  vec3 A = a - origin, B = b - origin, C = c - origin;
  float ax = A[r.kx] - r.s.x * A[r.kz], ay = A[r.ky] - r.s.y * A[r.kz];
  float bx = B[r.kx] - r.s.x * B[r.kz], by = B[r.ky] - r.s.y * B[r.kz];
  float cx = C[r.kx] - r.s.x * C[r.kz], cy = C[r.ky] - r.s.y * C[r.kz];
  float u = cx * by - cy * bx, v = ax * cy - ay * cx, w = bx * ay - by * ax;
  if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
  float det = u + v + w;
  if (det == 0.0) return false;
  float tz = u * (r.s.z * A[r.kz]) + v * (r.s.z * B[r.kz]) + w * (r.s.z * C[r.kz]);
  t = tz / det;
  weights = vec3(u, v, w) / det;
  return t > 0.0;
}

// The plane of triangle (a, b, c) seen from `origin`, for rays that need no inside test (the
// visibility buffer already chose the triangle). The ray origin + t d meets the plane at barycentrics
// u(d) / sum(d), u(d) = (d.na, d.nb, d.nc): affine in d, so in the pixel, which is what perspective-
// correct interpolation means; t = volume / sum(d). Moller-Trumbore's terms, from the edges and the
// origin relative to a, so that no two long vectors nearly cancel.
struct PlaneHit {
  vec3 na, nb, nc;
  float volume;
};

PlaneHit plane_hit(vec3 origin, vec3 a, vec3 b, vec3 c) {
  vec3 e1 = b - a, e2 = c - a, o = origin - a;
  PlaneHit h;
  vec3 nd = cross(e2, e1);
  h.nb = cross(e2, o);
  h.nc = cross(o, e1);
  h.na = nd - h.nb - h.nc;
  h.volume = dot(e2, h.nc);
  return h;
}

vec3 plane_u(PlaneHit h, vec3 d) { return vec3(dot(d, h.na), dot(d, h.nb), dot(d, h.nc)); }
