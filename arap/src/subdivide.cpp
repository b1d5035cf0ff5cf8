#include "arap/subdivide.h"

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace arap {

Mesh subdivide_midpoint(const Mesh& mesh, Colours* colours, Colours* face_colours) {
  const int n = mesh.vertex_count();
  std::unordered_map<std::uint64_t, int> midpoint;
  midpoint.reserve(static_cast<std::size_t>(mesh.triangle_count()) * 2);
  std::vector<std::pair<int, int>> ends;  // of each midpoint's edge
  auto mid = [&](int a, int b) {
    const auto key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
    const auto [it, inserted] = midpoint.try_emplace(key, n + static_cast<int>(ends.size()));
    if (inserted) ends.emplace_back(a, b);
    return it->second;
  };
  Mesh out;
  out.triangles.resize(4 * mesh.triangle_count(), 3);
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    const int a = mesh.triangles(f, 0), b = mesh.triangles(f, 1), c = mesh.triangles(f, 2);
    const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    out.triangles.row(4 * f) << a, ab, ca;
    out.triangles.row(4 * f + 1) << ab, b, bc;
    out.triangles.row(4 * f + 2) << ca, bc, c;
    out.triangles.row(4 * f + 3) << ab, bc, ca;
  }
  const auto m = static_cast<Eigen::Index>(ends.size());
  out.positions.resize(n + m, 3);
  out.positions.topRows(n) = mesh.positions;
  for (Eigen::Index e = 0; e < m; ++e)
    out.positions.row(n + e) = 0.5 * (mesh.positions.row(ends[e].first) + mesh.positions.row(ends[e].second));
  if (colours != nullptr && colours->rows() == n) {
    Colours c(n + m, 3);
    c.topRows(n) = *colours;
    for (Eigen::Index e = 0; e < m; ++e) c.row(n + e) = 0.5f * (colours->row(ends[e].first) + colours->row(ends[e].second));
    *colours = std::move(c);
  }
  if (face_colours != nullptr && face_colours->rows() == mesh.triangle_count()) {
    Colours c(4 * mesh.triangle_count(), 3);
    for (int f = 0; f < 4 * mesh.triangle_count(); ++f) c.row(f) = face_colours->row(f / 4);  // the four take their parent's
    *face_colours = std::move(c);
  }
  return out;
}

}  // namespace arap
