// Topology counts on meshes whose answers are known by construction.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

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

// The grid of 4 x 4 unit cells over [-2, 2]^2, its half x > 0 turned by `degrees` about the y axis: a fold
// along the four edges at x = 0, each side flat.
Positions folded_grid(const Mesh& grid, double degrees) {
  const double a = degrees * M_PI / 180.0;
  Positions p = grid.positions;
  for (Eigen::Index v = 0; v < p.rows(); ++v)
    if (p(v, 0) > 0) p.row(v) = Eigen::RowVector3d(p(v, 0) * std::cos(a), p(v, 1), p(v, 0) * std::sin(a));
  return p;
}

TEST(Diagnostics, AFoldBendsExactlyTheEdgesOnItsLine) {
  const Mesh grid = make_grid(4, 4.0);
  const BendStats b = bend_stats(grid, folded_grid(grid, 30.0));
  EXPECT_EQ(b.interior_edges, 56u - 16u);
  EXPECT_EQ(b.degenerate_edges, 0u);
  ASSERT_EQ(b.bent.size(), 4u);
  for (const BentEdges& e : b.bent) {
    const std::size_t expected = e.degrees < 30.0 ? 4 : 0;  // thresholds 5, 10, 20 and 40 degrees
    EXPECT_EQ(e.edges, expected) << e.degrees;
    EXPECT_NEAR(e.length, static_cast<double>(expected), 1e-12) << e.degrees;
  }
}

TEST(Diagnostics, ABendIsMeasuredFromTheRestAnglesWithItsSign) {
  // Folded 15 degrees one way at rest and 15 the other in the pose: 30 degrees, though the faces meet at
  // the same unsigned angle in both.
  Mesh rest = make_grid(4, 4.0);
  rest.positions = folded_grid(rest, 15.0);
  const BendStats b = bend_stats(rest, folded_grid(make_grid(4, 4.0), -15.0), {29.0, 31.0});
  EXPECT_EQ(b.bent[0].edges, 4u);
  EXPECT_EQ(b.bent[1].edges, 0u);
  // From 170 degrees one way to 170 the other is 20 degrees the short way round, through the folded-flat pose.
  rest.positions = folded_grid(make_grid(4, 4.0), 170.0);
  const BendStats flat = bend_stats(rest, folded_grid(make_grid(4, 4.0), -170.0), {19.0, 21.0});
  EXPECT_EQ(flat.bent[0].edges, 4u);
  EXPECT_EQ(flat.bent[1].edges, 0u);
}

TEST(Diagnostics, ARigidMotionBendsNothing) {
  const Mesh sphere = make_icosphere(2);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Positions moved = (sphere.positions * r.transpose()).rowwise() + Eigen::RowVector3d(5, -7, 11);
  const BendStats b = bend_stats(sphere, moved, {1e-6});
  EXPECT_EQ(b.interior_edges, 480u);
  EXPECT_EQ(b.bent[0].edges, 0u);
}

TEST(Diagnostics, ABendNeedsAPoseOfTheSameMesh) {
  const Mesh grid = make_grid(4, 4.0);
  EXPECT_THROW(bend_stats(grid, make_grid(3, 4.0).positions), Error);
  Positions bad = grid.positions;
  bad(3, 1) = std::nan("");
  EXPECT_THROW(bend_stats(grid, bad), Error);
}

}  // namespace
}  // namespace arap
