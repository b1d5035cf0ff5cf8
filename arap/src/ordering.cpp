#include "ordering.h"

#include <algorithm>

namespace arap {

std::vector<int> cuthill_mckee_order(const Mesh& mesh) {
  const int n = mesh.vertex_count();
  std::vector<std::vector<int>> adj(static_cast<std::size_t>(n));
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles(f, k), b = mesh.triangles(f, (k + 1) % 3);
      adj[static_cast<std::size_t>(a)].push_back(b);
      adj[static_cast<std::size_t>(b)].push_back(a);
    }
  std::vector<int> degree(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    auto& a = adj[static_cast<std::size_t>(v)];
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
    degree[static_cast<std::size_t>(v)] = static_cast<int>(a.size());
  }
  for (auto& a : adj)
    std::stable_sort(a.begin(), a.end(), [&](int x, int y) { return degree[static_cast<std::size_t>(x)] < degree[static_cast<std::size_t>(y)]; });
  std::vector<int> by_degree(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) by_degree[static_cast<std::size_t>(v)] = v;
  std::stable_sort(by_degree.begin(), by_degree.end(),
                   [&](int x, int y) { return degree[static_cast<std::size_t>(x)] < degree[static_cast<std::size_t>(y)]; });
  std::vector<int> order;
  order.reserve(static_cast<std::size_t>(n));
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  for (int start : by_degree) {
    if (seen[static_cast<std::size_t>(start)]) continue;
    seen[static_cast<std::size_t>(start)] = 1;
    order.push_back(start);
    for (std::size_t head = order.size() - 1; head < order.size(); ++head)  // order is the queue
      for (int w : adj[static_cast<std::size_t>(order[head])])
        if (!seen[static_cast<std::size_t>(w)]) {
          seen[static_cast<std::size_t>(w)] = 1;
          order.push_back(w);
        }
  }
  return order;
}

Mesh permute_vertices(const Mesh& mesh, const std::vector<int>& order) {
  const int n = mesh.vertex_count();
  std::vector<int> rank(static_cast<std::size_t>(n));
  Mesh out;
  out.positions.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    rank[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])] = k;
    out.positions.row(k) = mesh.positions.row(order[static_cast<std::size_t>(k)]);
  }
  out.triangles = mesh.triangles.unaryExpr([&](int v) { return rank[static_cast<std::size_t>(v)]; });
  return out;
}

}  // namespace arap
