// The simple generated meshes: bar, icosphere, grid; and the name table for `arap generate`.
#include "arap/generate.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <map>

#include "arap/error.h"

namespace arap {

namespace {

struct Builder {
  std::vector<double> xyz;
  std::vector<int> tris;
  int add_vertex(double x, double y, double z) {
    xyz.insert(xyz.end(), {x, y, z});
    return static_cast<int>(xyz.size() / 3) - 1;
  }
  void add_triangle(int a, int b, int c) { tris.insert(tris.end(), {a, b, c}); }
  // Two triangles of the quad a b c d (counter-clockwise seen from the side it faces); `flip` picks the
  // other diagonal, so that a checkerboard of flips keeps the mesh's mirror symmetries.
  void add_quad(int a, int b, int c, int d, bool flip) {
    if (flip) {
      add_triangle(a, b, d);
      add_triangle(b, c, d);
    } else {
      add_triangle(a, b, c);
      add_triangle(a, c, d);
    }
  }
  Mesh build() const {
    Mesh m;
    m.positions = Eigen::Map<const Positions>(xyz.data(), static_cast<Eigen::Index>(xyz.size() / 3), 3);
    m.triangles = Eigen::Map<const Triangles>(tris.data(), static_cast<Eigen::Index>(tris.size() / 3), 3);
    return m;
  }
};

// size * (i / n - 1/2), written so that i and n - i give exact negatives (mirror-symmetric meshes).
double centred(double size, int i, int n) { return size * (2 * i - n) / (2.0 * n); }

void require_positive(int value, const char* what, int max) {
  if (value < 1 || value > max) throw Error(fmt::format("{} must be between 1 and {} (got {})", what, max, value));
}

}  // namespace

Mesh make_bar(int cells_x, int cells_y, int cells_z, double width, double height, double depth) {
  const int n[3] = {cells_x, cells_y, cells_z};
  for (int a = 0; a < 3; ++a) require_positive(n[a], "bar cells", 512);
  if (!(width > 0 && height > 0 && depth > 0)) throw Error("bar dimensions must be positive");
  const int sx = n[0] + 1, sy = n[1] + 1, sz = n[2] + 1;
  std::vector<int> index(static_cast<std::size_t>(sx) * sy * sz, -1);
  auto at = [&](const int c[3]) -> int& { return index[(static_cast<std::size_t>(c[2]) * sy + c[1]) * sx + c[0]]; };
  Builder b;
  // Lattice points on the box surface become vertices, in z, y, x order.
  for (int k = 0; k <= n[2]; ++k)
    for (int j = 0; j <= n[1]; ++j)
      for (int i = 0; i <= n[0]; ++i) {
        const int c[3] = {i, j, k};
        const bool surface = i == 0 || i == n[0] || j == 0 || j == n[1] || k == 0 || k == n[2];
        if (surface) at(c) = b.add_vertex(centred(width, i, n[0]), height * j / n[1], centred(depth, k, n[2]));
      }
  // Each side: axis a fixed at 0 or n[a]; (u, v) = (a+1, a+2) cyclically, so e_u x e_v = +e_a.
  for (int a = 0; a < 3; ++a) {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    for (int side = 0; side < 2; ++side)
      for (int iu = 0; iu < n[u]; ++iu)
        for (int iv = 0; iv < n[v]; ++iv) {
          int c00[3], c10[3], c11[3], c01[3];
          for (int* c : {c00, c10, c11, c01}) c[a] = side * n[a];
          c00[u] = iu, c00[v] = iv;
          c10[u] = iu + 1, c10[v] = iv;
          c11[u] = iu + 1, c11[v] = iv + 1;
          c01[u] = iu, c01[v] = iv + 1;
          const bool flip = (iu + iv) % 2 == 1;
          if (side == 1) b.add_quad(at(c00), at(c10), at(c11), at(c01), flip);
          else b.add_quad(at(c00), at(c01), at(c11), at(c10), flip);
        }
  }
  return b.build();
}

Mesh make_icosphere(int level) {
  require_positive(level + 1, "icosphere level + 1", 9);
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Builder b;
  for (auto [x, y, z] : std::initializer_list<std::array<double, 3>>{{-1, t, 0},
                                                                     {1, t, 0},
                                                                     {-1, -t, 0},
                                                                     {1, -t, 0},
                                                                     {0, -1, t},
                                                                     {0, 1, t},
                                                                     {0, -1, -t},
                                                                     {0, 1, -t},
                                                                     {t, 0, -1},
                                                                     {t, 0, 1},
                                                                     {-t, 0, -1},
                                                                     {-t, 0, 1}}) {
    const double s = 1.0 / std::sqrt(x * x + y * y + z * z);
    b.add_vertex(x * s, y * s, z * s);
  }
  b.tris = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,  11, 10, 2,  10, 7, 6, 7, 1, 8,
            3, 9,  4, 3, 4, 2, 3, 2, 6, 3, 6, 8,  3, 8,  9,  4, 9, 5, 2, 4,  11, 6,  2,  10, 8,  6, 7, 9, 8, 1};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int i, int j) {
      const auto key = std::minmax(i, j);
      if (auto it = midpoint.find(key); it != midpoint.end()) return it->second;
      double p[3], len = 0.0;
      for (int k = 0; k < 3; ++k) {
        p[k] = (b.xyz[3 * i + k] + b.xyz[3 * j + k]) / 2;
        len += p[k] * p[k];
      }
      len = std::sqrt(len);
      return midpoint[key] = b.add_vertex(p[0] / len, p[1] / len, p[2] / len);
    };
    std::vector<int> old;
    old.swap(b.tris);
    for (std::size_t f = 0; f < old.size(); f += 3) {
      const int v0 = old[f], v1 = old[f + 1], v2 = old[f + 2];
      const int a = mid(v0, v1), c = mid(v1, v2), d = mid(v2, v0);
      b.add_triangle(v0, a, d);
      b.add_triangle(v1, c, a);
      b.add_triangle(v2, d, c);
      b.add_triangle(a, c, d);
    }
  }
  return b.build();
}

Mesh make_grid(int cells, double size) {
  require_positive(cells, "grid cells", 4096);
  if (!(size > 0)) throw Error("grid size must be positive");
  Builder b;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) b.add_vertex(centred(size, i, cells), centred(size, j, cells), 0.0);
  auto id = [&](int i, int j) { return j * (cells + 1) + i; };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) b.add_quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1), (i + j) % 2 == 1);
  return b.build();
}

const std::vector<std::string>& generator_names() {
  static const std::vector<std::string> names = {"bar", "cactus", "icosphere", "grid"};
  return names;
}

Mesh generate_by_name(const std::string& name) {
  if (name == "bar") return make_bar();
  if (name == "cactus") return make_cactus();
  if (name == "icosphere") return make_icosphere();
  if (name == "grid") return make_grid();
  throw Error(fmt::format("unknown mesh kind '{}' (known: bar, cactus, icosphere, grid)", name));
}

}  // namespace arap
