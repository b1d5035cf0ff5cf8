#include "engine/editor/mirror.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace engine {

MirrorMap::MirrorMap(const arap::Positions& rest, const Eigen::Vector3d& axis, double offset, double reach)
    : axis_(axis.normalized()), offset_(offset) {
  const auto n = static_cast<std::size_t>(rest.rows());
  partner_.assign(n, -1);
  // A hash grid of cells `reach` wide: a reflection's nearest vertex within reach is in its cell's 27.
  const double cell = reach > 0 && std::isfinite(reach) ? reach : 1.0;
  const auto key_of = [&](const Eigen::Vector3d& p, int dx, int dy, int dz) {
    const auto c = [&](double x, int d) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / cell)) + d) & 0x1fffff; };
    return c(p.x(), dx) << 42 | c(p.y(), dy) << 21 | c(p.z(), dz);
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  grid.reserve(n);
  for (std::size_t v = 0; v < n; ++v) grid[key_of(rest.row(static_cast<Eigen::Index>(v)).transpose(), 0, 0, 0)].push_back(static_cast<int>(v));
  std::size_t found = 0;
  std::vector<int> count(n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d image = reflect(rest.row(static_cast<Eigen::Index>(v)).transpose());
    double best = reach * reach;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(key_of(image, dx, dy, dz));
          if (it == grid.end()) continue;
          for (int w : it->second) {
            const double d = (rest.row(w).transpose() - image).squaredNorm();
            if (d <= best) best = d, partner_[v] = w;
          }
        }
    if (partner_[v] >= 0) ++found, ++count[static_cast<std::size_t>(partner_[v])];
  }
  matched_ = n > 0 ? static_cast<double>(found) / static_cast<double>(n) : 0.0;
  starts_.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) starts_[v + 1] = starts_[v] + count[v];
  reverse_.resize(static_cast<std::size_t>(starts_[n]));
  std::vector<int> next(starts_.begin(), starts_.end() - 1);
  for (std::size_t v = 0; v < n; ++v)
    if (partner_[v] >= 0) reverse_[static_cast<std::size_t>(next[static_cast<std::size_t>(partner_[v])]++)] = static_cast<int>(v);
}

}  // namespace engine
