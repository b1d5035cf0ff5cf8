#include "arap/diagnostics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "arap/error.h"

#include "union_find.h"

namespace arap {

namespace {

struct HalfEdge {
  int lo, hi;  // the edge's vertices, lo < hi
  int face;
  bool forward;  // the face traverses it lo -> hi
  bool operator<(const HalfEdge& o) const { return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face; }
};

std::vector<HalfEdge> sorted_half_edges(const Mesh& mesh) {
  std::vector<HalfEdge> h;
  h.reserve(static_cast<std::size_t>(mesh.triangle_count()) * 3);
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles(f, k), b = mesh.triangles(f, (k + 1) % 3);
      h.push_back({std::min(a, b), std::max(a, b), f, a < b});
    }
  std::sort(h.begin(), h.end());
  return h;
}

}  // namespace

MeshStats compute_stats(const Mesh& mesh) {
  MeshStats s;
  const std::size_t nv = static_cast<std::size_t>(mesh.vertex_count());
  s.vertices = nv;
  s.triangles = static_cast<std::size_t>(mesh.triangle_count());
  if (nv > 0) {
    s.bbox_min = mesh.positions.colwise().minCoeff().transpose();
    s.bbox_max = mesh.positions.colwise().maxCoeff().transpose();
  }

  std::vector<char> used(nv, 0);
  UnionFind parts(nv);
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(mesh.triangles(f, k))] = 1;
    parts.unite(static_cast<std::size_t>(mesh.triangles(f, 0)), static_cast<std::size_t>(mesh.triangles(f, 1)));
    parts.unite(static_cast<std::size_t>(mesh.triangles(f, 0)), static_cast<std::size_t>(mesh.triangles(f, 2)));
  }

  // Fans: around each vertex, triangles that share a manifold edge through it are joined; a vertex whose
  // triangles form more than one group is non-manifold. Union-find over (triangle, corner) slots.
  const std::vector<HalfEdge> h = sorted_half_edges(mesh);
  UnionFind fans(s.triangles * 3);
  auto slot = [&](int face, int vertex) {
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles(face, k) == vertex) return static_cast<std::size_t>(face) * 3 + static_cast<std::size_t>(k);
    return std::size_t{0};
  };
  UnionFind loops(nv);
  std::vector<char> on_boundary(nv, 0);
  double length_sum = 0.0;
  for (std::size_t i = 0; i < h.size();) {
    std::size_t j = i;
    while (j < h.size() && h[j].lo == h[i].lo && h[j].hi == h[i].hi) ++j;
    const std::size_t count = j - i;
    ++s.edges;
    length_sum += (mesh.positions.row(h[i].lo) - mesh.positions.row(h[i].hi)).norm();
    if (count == 1) {
      ++s.boundary_edges;
      loops.unite(static_cast<std::size_t>(h[i].lo), static_cast<std::size_t>(h[i].hi));
      on_boundary[static_cast<std::size_t>(h[i].lo)] = on_boundary[static_cast<std::size_t>(h[i].hi)] = 1;
    } else if (count == 2) {
      if (h[i].forward == h[i + 1].forward) ++s.inconsistent_edges;
      for (int v : {h[i].lo, h[i].hi}) fans.unite(slot(h[i].face, v), slot(h[i + 1].face, v));
    } else {
      ++s.non_manifold_edges;
    }
    i = j;
  }
  s.mean_edge_length = s.edges > 0 ? length_sum / static_cast<double>(s.edges) : 0.0;

  // Count fan groups per vertex: the distinct roots among its corner slots.
  std::vector<std::size_t> first_root(nv, SIZE_MAX);
  std::vector<char> non_manifold(nv, 0);
  for (std::size_t c = 0; c < s.triangles * 3; ++c) {
    const auto v = static_cast<std::size_t>(mesh.triangles(static_cast<int>(c / 3), static_cast<int>(c % 3)));
    const std::size_t root = fans.find(c);
    if (first_root[v] == SIZE_MAX) first_root[v] = root;
    else if (first_root[v] != root) non_manifold[v] = 1;
  }

  std::size_t referenced = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    if (!used[v]) continue;
    ++referenced;
    if (parts.find(v) == v) ++s.components;
    if (on_boundary[v] && loops.find(v) == v) ++s.boundary_loops;
    s.non_manifold_vertices += static_cast<std::size_t>(non_manifold[v]);
  }
  s.unreferenced_vertices = nv - referenced;
  s.euler_characteristic =
      static_cast<long long>(referenced) - static_cast<long long>(s.edges) + static_cast<long long>(s.triangles);
  return s;
}

double signed_volume(const Mesh& mesh) {
  double six_v = 0.0;
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(f, 0));
    const Eigen::Vector3d b = mesh.positions.row(mesh.triangles(f, 1));
    const Eigen::Vector3d c = mesh.positions.row(mesh.triangles(f, 2));
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

BendStats bend_stats(const Mesh& rest, const Positions& pose, const std::vector<double>& degrees) {
  if (pose.rows() != rest.vertex_count() || pose.cols() != 3)
    throw Error(fmt::format("pose: has {} vertices but the mesh has {}", pose.rows(), rest.vertex_count()));
  if (!pose.allFinite()) throw Error("pose: a coordinate is not finite");
  BendStats s;
  for (double d : degrees) s.bent.push_back({d, 0, 0.0});
  // The angle between the faces' normals, signed about the edge lo -> hi, for faces f and g in that order.
  const auto dihedral = [&](const Positions& p, int f, int g, int lo, int hi, bool& degenerate) {
    const auto normal = [&](int t) -> Eigen::Vector3d {
      const Eigen::Vector3d a = p.row(rest.triangles(t, 0)), b = p.row(rest.triangles(t, 1)), c = p.row(rest.triangles(t, 2));
      return (b - a).cross(c - a);
    };
    const Eigen::Vector3d n = normal(f), m = normal(g), e = p.row(hi) - p.row(lo);
    if (n.squaredNorm() == 0.0 || m.squaredNorm() == 0.0 || e.squaredNorm() == 0.0) degenerate = true;
    return std::atan2(e.normalized().dot(n.normalized().cross(m.normalized())), n.normalized().dot(m.normalized()));
  };
  const std::vector<HalfEdge> h = sorted_half_edges(rest);
  for (std::size_t i = 0; i < h.size();) {
    std::size_t j = i;
    while (j < h.size() && h[j].lo == h[i].lo && h[j].hi == h[i].hi) ++j;
    if (j - i == 2) {
      bool degenerate = false;
      const double before = dihedral(rest.positions, h[i].face, h[i + 1].face, h[i].lo, h[i].hi, degenerate);
      const double after = dihedral(pose, h[i].face, h[i + 1].face, h[i].lo, h[i].hi, degenerate);
      if (degenerate) {
        ++s.degenerate_edges;
      } else {
        ++s.interior_edges;
        double change = std::abs(after - before);  // in [0, 2 pi): the shorter way round
        change = std::min(change, 2.0 * M_PI - change) * 180.0 / M_PI;
        const double length = (pose.row(h[i].lo) - pose.row(h[i].hi)).norm();
        for (BentEdges& b : s.bent)
          if (change > b.degrees) {
            ++b.edges;
            b.length += length;
          }
      }
    }
    i = j;
  }
  return s;
}

}  // namespace arap
