// Topology counts on meshes whose answers are known by construction.
#include <gtest/gtest.h>

#include "arap/diagnostics.h"
#include "arap/generate.h"

namespace arap {
namespace {

Mesh from_lists(std::vector<double> xyz, std::vector<int> tris) {
  Mesh m;
  m.positions = Eigen::Map<Positions>(xyz.data(), static_cast<Eigen::Index>(xyz.size() / 3), 3);
  m.triangles = Eigen::Map<Triangles>(tris.data(), static_cast<Eigen::Index>(tris.size() / 3), 3);
  return m;
}

TEST(Diagnostics, ClosedSphere) {
  const MeshStats s = compute_stats(make_icosphere(2));
  EXPECT_EQ(s.vertices, 162u);
  EXPECT_EQ(s.triangles, 320u);
  EXPECT_EQ(s.edges, 480u);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.boundary_loops, 0u);
  EXPECT_TRUE(s.closed());
  EXPECT_TRUE(s.manifold());
  EXPECT_EQ(s.inconsistent_edges, 0u);
  EXPECT_EQ(s.euler_characteristic, 2);
  EXPECT_NEAR(s.bbox_max.x(), 1.0, 1e-12);
  EXPECT_NEAR(signed_volume(make_icosphere(4)), 4.0 / 3.0 * M_PI, 0.02);
}

TEST(Diagnostics, GridHasOneBoundaryLoop) {
  const MeshStats s = compute_stats(make_grid(4, 4.0));
  EXPECT_EQ(s.boundary_loops, 1u);
  EXPECT_EQ(s.boundary_edges, 16u);
  EXPECT_EQ(s.euler_characteristic, 1);
  // 4 x 4 cells of side 1: 40 unit edges and 16 diagonals of sqrt(2).
  EXPECT_NEAR(s.mean_edge_length, (40.0 + 16.0 * std::sqrt(2.0)) / 56.0, 1e-12);
}

TEST(Diagnostics, TwoComponentsAndUnreferencedVertices) {
  Mesh a = make_icosphere(0), b = make_grid(1);
  Mesh m;
  m.positions.resize(a.vertex_count() + b.vertex_count() + 1, 3);
  m.positions << a.positions, b.positions, Eigen::RowVector3d(5, 5, 5);
  m.triangles.resize(a.triangle_count() + b.triangle_count(), 3);
  m.triangles << a.triangles, (b.triangles.array() + a.vertex_count()).matrix();
  const MeshStats s = compute_stats(m);
  EXPECT_EQ(s.components, 2u);
  EXPECT_EQ(s.boundary_loops, 1u);
  EXPECT_EQ(s.unreferenced_vertices, 1u);
  EXPECT_EQ(s.bbox_max, Eigen::Vector3d(5, 5, 5));
}

TEST(Diagnostics, NonManifoldEdge) {
  // Three triangles on the edge 0-1.
  const MeshStats s = compute_stats(from_lists({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1}, {0, 1, 2, 1, 0, 3, 0, 1, 4}));
  EXPECT_EQ(s.non_manifold_edges, 1u);
  EXPECT_FALSE(s.manifold());
}

TEST(Diagnostics, BowtieVertex) {
  // Two triangles that share only vertex 0.
  const MeshStats s = compute_stats(from_lists({0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0}, {0, 1, 2, 0, 3, 4}));
  EXPECT_EQ(s.non_manifold_vertices, 1u);
  EXPECT_EQ(s.non_manifold_edges, 0u);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.boundary_loops, 1u);  // the two boundary triangles meet at the bowtie vertex
}

TEST(Diagnostics, InconsistentOrientation) {
  const MeshStats s = compute_stats(from_lists({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 3, 2}));
  EXPECT_EQ(s.inconsistent_edges, 1u);
  const MeshStats ok = compute_stats(from_lists({0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(ok.inconsistent_edges, 0u);
}

}  // namespace
}  // namespace arap
