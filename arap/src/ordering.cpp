#include "ordering.h"

#include <Eigen/OrderingMethods>
#include <algorithm>
#include <iostream>  // Eigen's MetisSupport uses std::cerr without including it
#include <Eigen/MetisSupport>

namespace arap {

std::vector<int> fill_reducing_order(const Eigen::SparseMatrix<double>& pattern) {
  // Eigen's orderings give P^-1 (new position -> old row), which is `order`.
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> inverse;
  if (pattern.rows() >= metis_threshold) Eigen::MetisOrdering<int>()(pattern, inverse);  // both symmetrise
  else Eigen::AMDOrdering<int>()(pattern, inverse);
  return {inverse.indices().data(), inverse.indices().data() + inverse.indices().size()};
}

std::vector<int> fill_reducing_order(const Mesh& mesh) {
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(mesh.triangle_count()) * 3 + static_cast<std::size_t>(mesh.vertex_count()));
  for (int v = 0; v < mesh.vertex_count(); ++v) t.emplace_back(v, v, 1.0);
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles(f, k), b = mesh.triangles(f, (k + 1) % 3);
      t.emplace_back(std::max(a, b), std::min(a, b), 1.0);
    }
  Eigen::SparseMatrix<double> lower(mesh.vertex_count(), mesh.vertex_count());
  lower.setFromTriplets(t.begin(), t.end());
  return fill_reducing_order(lower);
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
