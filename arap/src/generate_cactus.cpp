// The cactus: a signed distance field (smooth union of capsules), meshed by marching tetrahedra on a
// Kuhn-subdivided grid (consistent across cubes, so the surface is closed and manifold by construction),
// then relaxed along the surface and projected back onto it, which evens out the slivers marching
// tetrahedra leaves.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <Eigen/Geometry>

#include <fmt/format.h>

#include "arap/error.h"
#include "arap/generate.h"

namespace arap {

namespace {

using Vec = Eigen::Vector3d;

struct Capsule {
  Vec a, b;
  double radius;
};

double capsule_distance(const Vec& p, const Capsule& c) {
  const Vec pa = p - c.a, ba = c.b - c.a;
  const double h = std::clamp(pa.dot(ba) / ba.squaredNorm(), 0.0, 1.0);
  return (pa - ba * h).norm() - c.radius;
}

double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

// Trunk along +y from the origin, a left arm low and a right arm high, each bending upwards.
const std::array<Capsule, 5>& cactus_parts() {
  static const std::array<Capsule, 5> parts = {{
      {{0.0, 0.0, 0.0}, {0.0, 2.3, 0.0}, 0.34},
      {{0.0, 0.85, 0.0}, {-0.72, 0.85, 0.0}, 0.2},
      {{-0.72, 0.85, 0.0}, {-0.72, 1.6, 0.0}, 0.2},
      {{0.0, 1.25, 0.0}, {0.68, 1.25, 0.0}, 0.19},
      {{0.68, 1.25, 0.0}, {0.68, 1.95, 0.0}, 0.19},
  }};
  return parts;
}

double cactus_field(const Vec& p) {
  double d = 1e30;
  for (const Capsule& c : cactus_parts()) d = smooth_min(d, capsule_distance(p, c), 0.12);
  return d;
}

Vec field_gradient(const Vec& p) {
  const double e = 1e-6;
  Vec g;
  for (int k = 0; k < 3; ++k) {
    Vec d = Vec::Zero();
    d[k] = e;
    g[k] = (cactus_field(p + d) - cactus_field(p - d)) / (2 * e);
  }
  return g;
}

// Newton steps along the gradient onto the zero level set.
Vec project(Vec p) {
  for (int it = 0; it < 4; ++it) {
    const Vec g = field_gradient(p);
    const double g2 = g.squaredNorm();
    if (g2 < 1e-20) break;
    p -= cactus_field(p) / g2 * g;
  }
  return p;
}

}  // namespace

Mesh make_cactus(double spacing) {
  if (!(spacing >= 0.01 && spacing <= 1.0)) throw Error(fmt::format("cactus spacing must be in [0.01, 1] (got {})", spacing));
  Vec lo = Vec::Constant(1e30), hi = Vec::Constant(-1e30);
  for (const Capsule& c : cactus_parts()) {
    lo = lo.cwiseMin(c.a.cwiseMin(c.b) - Vec::Constant(c.radius));
    hi = hi.cwiseMax(c.a.cwiseMax(c.b) + Vec::Constant(c.radius));
  }
  lo -= Vec::Constant(2 * spacing);
  hi += Vec::Constant(2 * spacing);
  const Eigen::Vector3i n = ((hi - lo) / spacing).array().ceil().cast<int>();
  const std::int64_t sx = n.x() + 1, sy = n.y() + 1, sz = n.z() + 1;
  auto grid_index = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return (k * sy + j) * sx + i; };
  auto grid_point = [&](std::int64_t g) {
    return Vec(lo.x() + spacing * static_cast<double>(g % sx), lo.y() + spacing * static_cast<double>((g / sx) % sy),
               lo.z() + spacing * static_cast<double>(g / (sx * sy)));
  };
  std::vector<double> value(static_cast<std::size_t>(sx * sy * sz));
  for (std::int64_t g = 0; g < sx * sy * sz; ++g) {
    const double f = cactus_field(grid_point(g));
    value[static_cast<std::size_t>(g)] = std::abs(f) < 1e-9 ? 1e-9 : f;  // no grid point exactly on the surface
  }

  std::vector<Vec> points;
  std::vector<std::array<int, 3>> tris;
  std::unordered_map<std::int64_t, int> edge_vertex;
  auto crossing = [&](std::int64_t a, std::int64_t b) {
    const std::int64_t key = std::min(a, b) * sx * sy * sz + std::max(a, b);
    const auto [it, inserted] = edge_vertex.try_emplace(key, static_cast<int>(points.size()));
    if (inserted) {
      const double fa = value[static_cast<std::size_t>(a)], fb = value[static_cast<std::size_t>(b)];
      points.push_back(grid_point(a) + fa / (fa - fb) * (grid_point(b) - grid_point(a)));
    }
    return it->second;
  };
  auto emit = [&](int p, int q, int r, const Vec& towards_outside) {
    if ((points[q] - points[p]).cross(points[r] - points[p]).dot(towards_outside) < 0) std::swap(q, r);
    tris.push_back({p, q, r});
  };

  // Kuhn subdivision: six tetrahedra around the cube diagonal 0 -> 7 (corner bits: x = 1, y = 2, z = 4).
  static constexpr int kuhn[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};
  for (std::int64_t k = 0; k < n.z(); ++k)
    for (std::int64_t j = 0; j < n.y(); ++j)
      for (std::int64_t i = 0; i < n.x(); ++i) {
        std::int64_t corner[8];
        for (int c = 0; c < 8; ++c) corner[c] = grid_index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
        for (const auto& tet : kuhn) {
          std::int64_t in[4], out[4];
          int ni = 0, no = 0;
          for (int c : tet) {
            const std::int64_t g = corner[c];
            if (value[static_cast<std::size_t>(g)] < 0) in[ni++] = g;
            else out[no++] = g;
          }
          if (ni == 0 || no == 0) continue;
          Vec outward = Vec::Zero();
          for (int o = 0; o < no; ++o) outward += grid_point(out[o]) / no;
          for (int o = 0; o < ni; ++o) outward -= grid_point(in[o]) / ni;
          if (ni == 1) emit(crossing(in[0], out[0]), crossing(in[0], out[1]), crossing(in[0], out[2]), outward);
          else if (no == 1) emit(crossing(out[0], in[0]), crossing(out[0], in[1]), crossing(out[0], in[2]), outward);
          else {
            const int ac = crossing(in[0], out[0]), ad = crossing(in[0], out[1]);
            const int bd = crossing(in[1], out[1]), bc = crossing(in[1], out[0]);
            emit(ac, ad, bd, outward);
            emit(ac, bd, bc, outward);
          }
        }
      }

  // Neighbours of each vertex (unique), for the relaxation.
  std::vector<std::vector<int>> ring(points.size());
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) {
      ring[static_cast<std::size_t>(t[e])].push_back(t[(e + 1) % 3]);
      ring[static_cast<std::size_t>(t[(e + 1) % 3])].push_back(t[e]);
    }
  for (auto& r : ring) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  for (int iteration = 0; iteration < 20; ++iteration) {
    std::vector<Vec> next(points.size());
    for (std::size_t v = 0; v < points.size(); ++v) {
      Vec centroid = Vec::Zero();
      for (int w : ring[v]) centroid += points[static_cast<std::size_t>(w)];
      centroid /= static_cast<double>(ring[v].size());
      const Vec normal = field_gradient(points[v]).normalized();
      Vec step = centroid - points[v];
      step -= step.dot(normal) * normal;
      next[v] = project(points[v] + 0.5 * step);
    }
    points.swap(next);
  }

  Mesh mesh;
  mesh.positions.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t v = 0; v < points.size(); ++v) mesh.positions.row(static_cast<Eigen::Index>(v)) = points[v];
  mesh.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) mesh.triangles(static_cast<Eigen::Index>(f), k) = tris[f][static_cast<std::size_t>(k)];
  return mesh;
}

}  // namespace arap
