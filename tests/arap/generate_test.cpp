// The generated meshes: manifold, closed where designed, well shaped, reproducible, and what assets/ holds.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "arap/diagnostics.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "test_support.h"

namespace arap {
namespace {

double smallest_angle_degrees(const Mesh& m) {
  double smallest = 180.0;
  for (int f = 0; f < m.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = m.positions.row(m.triangles(f, k));
      const Eigen::Vector3d b = m.positions.row(m.triangles(f, (k + 1) % 3));
      const Eigen::Vector3d c = m.positions.row(m.triangles(f, (k + 2) % 3));
      const double angle = std::acos(std::clamp((b - a).normalized().dot((c - a).normalized()), -1.0, 1.0));
      smallest = std::min(smallest, angle * 180.0 / M_PI);
    }
  return smallest;
}

struct Expect {
  const char* name;
  bool closed;
  int min_vertices, max_vertices;
  double min_angle;
  friend std::ostream& operator<<(std::ostream& os, const Expect& e) { return os << e.name; }
};

class Generated : public ::testing::TestWithParam<Expect> {};

TEST_P(Generated, ManifoldOrientedAndWellShaped) {
  const Expect e = GetParam();
  const Mesh m = generate_by_name(e.name);
  const MeshStats s = compute_stats(m);
  EXPECT_TRUE(s.manifold());
  EXPECT_EQ(s.inconsistent_edges, 0u);
  EXPECT_EQ(s.components, 1u);
  EXPECT_EQ(s.unreferenced_vertices, 0u);
  EXPECT_EQ(s.closed(), e.closed);
  EXPECT_EQ(s.euler_characteristic, e.closed ? 2 : 1);  // a sphere, or a disc
  if (e.closed) EXPECT_GT(signed_volume(m), 0.0) << "triangles must face outwards";
  else EXPECT_EQ(s.boundary_loops, 1u);
  EXPECT_GE(m.vertex_count(), e.min_vertices);
  EXPECT_LE(m.vertex_count(), e.max_vertices);
  EXPECT_GT(smallest_angle_degrees(m), e.min_angle);
}

TEST_P(Generated, ReproducibleAndMatchesTheBundledAsset) {
  const Expect e = GetParam();
  const Mesh a = generate_by_name(e.name), b = generate_by_name(e.name);
  EXPECT_TRUE((a.positions.array() == b.positions.array()).all());
  EXPECT_TRUE((a.triangles.array() == b.triangles.array()).all());
  const LoadedMesh asset = load_mesh(test::source_dir() / "assets" / (std::string(e.name) + ".obj"));
  ASSERT_EQ(asset.mesh.vertex_count(), a.vertex_count()) << "regenerate with tools/generate-assets";
  ASSERT_EQ(asset.mesh.triangle_count(), a.triangle_count());
  EXPECT_TRUE((asset.mesh.triangles.array() == a.triangles.array()).all());
  EXPECT_LT((asset.mesh.positions - a.positions).cwiseAbs().maxCoeff(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Kinds, Generated,
                         ::testing::Values(Expect{"bar", true, 650, 650, 44.9}, Expect{"cactus", true, 600, 2000, 15.0},
                                           Expect{"icosphere", true, 642, 642, 50.0}, Expect{"grid", false, 441, 441, 44.9}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Generate, BarDimensionsAndSymmetry) {
  const Mesh bar = make_bar();
  const MeshStats s = compute_stats(bar);
  EXPECT_EQ(s.bbox_min, Eigen::Vector3d(-0.5, 0.0, -0.5));
  EXPECT_EQ(s.bbox_max, Eigen::Vector3d(0.5, 4.0, 0.5));
  // Mirror z -> -z maps the vertex set and the set of edges onto themselves (the bending test needs it).
  std::set<std::array<double, 6>> edges;
  auto key = [](Eigen::RowVector3d p, Eigen::RowVector3d q) {
    if (std::lexicographical_compare(q.data(), q.data() + 3, p.data(), p.data() + 3)) std::swap(p, q);
    return std::array<double, 6>{p.x(), p.y(), p.z(), q.x(), q.y(), q.z()};
  };
  for (int f = 0; f < bar.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k)
      edges.insert(key(bar.positions.row(bar.triangles(f, k)), bar.positions.row(bar.triangles(f, (k + 1) % 3))));
  for (const auto& e : edges) {
    const Eigen::RowVector3d p(e[0], e[1], -e[2] + 0.0), q(e[3], e[4], -e[5] + 0.0);
    EXPECT_TRUE(edges.count(key(p, q))) << "edge without a mirror image";
  }
}

TEST(Generate, IcosphereVerticesAreOnTheUnitSphere) {
  const Mesh m = make_icosphere(3);
  EXPECT_LT((m.positions.rowwise().norm().array() - 1.0).abs().maxCoeff(), 1e-12);
}

TEST(Generate, BadArgumentsAreErrors) {
  EXPECT_THROW(make_bar(0), Error);
  EXPECT_THROW(make_grid(-1), Error);
  EXPECT_THROW(make_cactus(0.0), Error);
  EXPECT_THROW(generate_by_name("teapot"), Error);
}

}  // namespace
}  // namespace arap

#include "arap/subdivide.h"

namespace arap {
namespace {

TEST(Subdivide, MidpointSubdivisionCounts) {
  const Mesh m = make_icosphere(1);
  const MeshStats before = compute_stats(m);
  const Mesh s = subdivide_midpoint(m);
  EXPECT_EQ(static_cast<std::size_t>(s.vertex_count()), before.vertices + before.edges);
  EXPECT_EQ(s.triangle_count(), 4 * m.triangle_count());
  EXPECT_TRUE((s.positions.topRows(m.vertex_count()).array() == m.positions.array()).all());
  const MeshStats after = compute_stats(s);
  EXPECT_TRUE(after.closed());
  EXPECT_TRUE(after.manifold());
  EXPECT_EQ(after.inconsistent_edges, 0u);
  EXPECT_NEAR(signed_volume(s), signed_volume(m), 1e-12);  // midpoints lie on the flat triangles
}

}  // namespace
}  // namespace arap
