#include "arap/subdivide.h"

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace arap {

Mesh subdivide_midpoint(const Mesh& mesh) {
  const int n = mesh.vertex_count();
  std::unordered_map<std::uint64_t, int> midpoint;
  midpoint.reserve(static_cast<std::size_t>(mesh.triangle_count()) * 2);
  std::vector<double> extra;
  auto mid = [&](int a, int b) {
    const auto key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
    const auto [it, inserted] = midpoint.try_emplace(key, n + static_cast<int>(extra.size() / 3));
    if (inserted)
      for (int k = 0; k < 3; ++k) extra.push_back(0.5 * (mesh.positions(a, k) + mesh.positions(b, k)));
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
  out.positions.resize(n + static_cast<Eigen::Index>(extra.size() / 3), 3);
  out.positions.topRows(n) = mesh.positions;
  out.positions.bottomRows(static_cast<Eigen::Index>(extra.size() / 3)) =
      Eigen::Map<const Positions>(extra.data(), static_cast<Eigen::Index>(extra.size() / 3), 3);
  return out;
}

}  // namespace arap
