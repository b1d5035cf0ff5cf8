#include "ordering.h"

#include <metis.h>

#include <Eigen/OrderingMethods>
#include <algorithm>

namespace arap {

namespace {

// A symmetric graph without self-loops, adjacency lists in compressed form (METIS's input).
struct Graph {
  std::vector<idx_t> start, adjacent;
  int size() const { return static_cast<int>(start.size()) - 1; }
};

// Builds the graph from (a, b) pairs given as both (a, b) and (b, a) or either, duplicates allowed:
// counting sort by a, then each short list sorted and deduplicated.
Graph graph_from_pairs(int n, const std::vector<std::pair<int, int>>& pairs) {
  Graph g;
  g.start.assign(static_cast<std::size_t>(n) + 1, 0);
  for (const auto& [a, b] : pairs) ++g.start[static_cast<std::size_t>(a) + 1], ++g.start[static_cast<std::size_t>(b) + 1];
  for (int v = 0; v < n; ++v) g.start[static_cast<std::size_t>(v) + 1] += g.start[static_cast<std::size_t>(v)];
  std::vector<idx_t> fill(g.start.begin(), g.start.end() - 1);
  g.adjacent.resize(static_cast<std::size_t>(g.start.back()));
  for (const auto& [a, b] : pairs) {
    g.adjacent[static_cast<std::size_t>(fill[static_cast<std::size_t>(a)]++)] = b;
    g.adjacent[static_cast<std::size_t>(fill[static_cast<std::size_t>(b)]++)] = a;
  }
  idx_t out = 0;
  for (int v = 0; v < n; ++v) {
    const auto begin = g.adjacent.begin() + g.start[static_cast<std::size_t>(v)];
    const auto end = g.adjacent.begin() + g.start[static_cast<std::size_t>(v) + 1];
    std::sort(begin, end);
    const idx_t first = out;
    for (auto it = begin; it != end; ++it)
      if (*it != v && (out == first || g.adjacent[static_cast<std::size_t>(out) - 1] != *it))
        g.adjacent[static_cast<std::size_t>(out++)] = *it;
    g.start[static_cast<std::size_t>(v)] = first;
  }
  g.start[static_cast<std::size_t>(n)] = out;
  g.adjacent.resize(static_cast<std::size_t>(out));
  return g;
}

std::vector<int> order_graph(Graph& g) {
  const int n = g.size();
  if (n >= metis_threshold) {
    // METIS: "row i of the permuted matrix is row perm[i] of the original", which is `order`.
    idx_t count = n;
    std::vector<idx_t> perm(static_cast<std::size_t>(n)), iperm(static_cast<std::size_t>(n));
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    if (METIS_NodeND(&count, g.start.data(), g.adjacent.data(), nullptr, options, perm.data(), iperm.data()) == METIS_OK)
      return {perm.begin(), perm.end()};
    // Out of memory inside METIS: AMD below does without.
  }
  // Eigen's AMD gives P^-1 (new position -> old row), which is `order`. It wants the diagonal in the
  // pattern (without it, it returns the identity).
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(g.adjacent.size() + static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    t.emplace_back(v, v, 1.0);
    for (idx_t q = g.start[static_cast<std::size_t>(v)]; q < g.start[static_cast<std::size_t>(v) + 1]; ++q)
      t.emplace_back(static_cast<int>(g.adjacent[static_cast<std::size_t>(q)]), v, 1.0);
  }
  Eigen::SparseMatrix<double> pattern(n, n);
  pattern.setFromTriplets(t.begin(), t.end());
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> inverse;
  Eigen::AMDOrdering<int>()(pattern, inverse);
  return {inverse.indices().data(), inverse.indices().data() + inverse.indices().size()};
}

}  // namespace

std::vector<int> fill_reducing_order(const Eigen::SparseMatrix<double>& pattern) {
  std::vector<std::pair<int, int>> pairs;
  for (int col = 0; col < pattern.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(pattern, col); it; ++it)
      pairs.emplace_back(static_cast<int>(it.row()), col);
  Graph g = graph_from_pairs(static_cast<int>(pattern.rows()), pairs);
  return order_graph(g);
}

std::vector<int> fill_reducing_order(const Mesh& mesh) {
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(static_cast<std::size_t>(mesh.triangle_count()) * 3);
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(mesh.triangles(f, k), mesh.triangles(f, (k + 1) % 3));
  Graph g = graph_from_pairs(mesh.vertex_count(), pairs);
  return order_graph(g);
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
