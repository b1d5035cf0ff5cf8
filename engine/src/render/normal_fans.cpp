#include "engine/render/normal_fans.h"

#include <algorithm>
#include <stdexcept>

namespace engine {

NormalFans normal_fans(const arap::Mesh& mesh) {
  const auto n = static_cast<std::size_t>(mesh.vertex_count()), m = static_cast<std::size_t>(mesh.triangle_count());
  // Indices below the flag bit, and at most two entries a corner in 32-bit offsets.
  if (n >= fan_start || 6 * m > 0xffffffffu) throw std::length_error("the mesh is too large for the normals' fans");
  // Each vertex's corners as (next, previous) pairs, in CSR by vertex.
  struct Corner {
    std::uint32_t b, c;
  };
  std::vector<std::uint32_t> start(n + 1, 0);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) ++start[static_cast<std::size_t>(mesh.triangles(static_cast<Eigen::Index>(f), k)) + 1];
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<Corner> corners(3 * m);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < m; ++f) {
      const auto t = [&](int k) { return static_cast<std::uint32_t>(mesh.triangles(static_cast<Eigen::Index>(f), k % 3)); };
      for (int k = 0; k < 3; ++k) corners[fill[t(k)]++] = {t(k + 1), t(k + 2)};
    }
  }
  NormalFans fans;
  fans.offsets.assign(n + 1, 0);
  fans.entries.reserve(4 * m);
  std::vector<char> used;
  std::vector<std::uint32_t> ends;    // the corners' c, sorted: whether a b continues another corner
  std::vector<std::uint32_t> cursor;  // per group of equal b, at its start: where its unused ones may begin
  for (std::size_t v = 0; v < n; ++v) {
    const auto first = corners.begin() + start[v], last = corners.begin() + start[v + 1];
    // By b, so that the corner that continues a run (its b the run's last entry) is found by bisection
    // (a vertex may have thousands of triangles: a cone's apex).
    std::sort(first, last, [](const Corner& x, const Corner& y) { return x.b < y.b || (x.b == y.b && x.c < y.c); });
    const std::size_t k = static_cast<std::size_t>(last - first);
    used.assign(k, 0);
    cursor.resize(k);
    for (std::size_t i = 0; i < k; ++i) cursor[i] = static_cast<std::uint32_t>(i);
    ends.clear();
    for (auto it = first; it != last; ++it) ends.push_back(it->c);
    std::sort(ends.begin(), ends.end());
    // The group's cursor only moves forward past used corners, so that many triangles on one edge (a fin
    // of thousands) cost linear time, not quadratic.
    const auto next_unused = [&](std::uint32_t b) -> std::ptrdiff_t {
      const auto group = static_cast<std::size_t>(
          std::lower_bound(first, last, b, [](const Corner& x, std::uint32_t key) { return x.b < key; }) - first);
      if (group == k || first[static_cast<std::ptrdiff_t>(group)].b != b) return -1;
      std::size_t i = cursor[group];
      while (i < k && first[static_cast<std::ptrdiff_t>(i)].b == b && used[i]) ++i;
      cursor[group] = static_cast<std::uint32_t>(i);
      return i < k && first[static_cast<std::ptrdiff_t>(i)].b == b ? static_cast<std::ptrdiff_t>(i) : -1;
    };
    const auto run_from = [&](std::size_t i) {
      used[i] = 1;
      fans.entries.push_back(first[static_cast<std::ptrdiff_t>(i)].b | fan_start);
      std::uint32_t tail = first[static_cast<std::ptrdiff_t>(i)].c;
      fans.entries.push_back(tail);
      for (std::ptrdiff_t j; (j = next_unused(tail)) >= 0;) {
        used[static_cast<std::size_t>(j)] = 1;
        tail = first[j].c;
        fans.entries.push_back(tail);
      }
    };
    // Open runs first (a b that no corner ends on: a boundary edge), so that a boundary vertex is one run;
    // then what is left is cycles.
    for (std::size_t i = 0; i < k; ++i)
      if (!used[i] && !std::binary_search(ends.begin(), ends.end(), first[static_cast<std::ptrdiff_t>(i)].b)) run_from(i);
    for (std::size_t i = 0; i < k; ++i)
      if (!used[i]) run_from(i);
    fans.offsets[v + 1] = static_cast<std::uint32_t>(fans.entries.size());
  }
  return fans;
}

}  // namespace engine
