// The real meshes from Debian's libcgal-demo (tools/fetch-meshes) load with their known counts.
#include <gtest/gtest.h>

#include "arap/diagnostics.h"
#include "arap/mesh_io.h"
#include "test_support.h"

namespace arap {
namespace {

struct Known {
  const char* file;
  int vertices, triangles;
  friend std::ostream& operator<<(std::ostream& os, const Known& k) { return os << k.file; }
};

class RealMesh : public ::testing::TestWithParam<Known> {};

TEST_P(RealMesh, LoadsWithItsKnownCounts) {
  const Known k = GetParam();
  ARAP_REQUIRE_EXTERNAL(path, k.file);
  const LoadedMesh m = load_mesh(path);
  EXPECT_EQ(m.mesh.vertex_count(), k.vertices);
  EXPECT_EQ(m.mesh.triangle_count(), k.triangles);
  EXPECT_EQ(m.report.degenerate_dropped, 0u);
  const MeshStats s = compute_stats(m.mesh);
  EXPECT_GE(s.components, 1u);
  EXPECT_GT(s.mean_edge_length, 0.0);
}

INSTANTIATE_TEST_SUITE_P(Cgal, RealMesh,
                         ::testing::Values(Known{"cow.off", 2904, 5804}, Known{"armadillo.off", 26002, 52000},
                                           Known{"bunny00.off", 37706, 75408}, Known{"camel.off", 9770, 19536},
                                           Known{"hand.off", 1197, 2390}, Known{"elephant.off", 2775, 5558},
                                           Known{"homer.off", 4930, 9856}, Known{"dino.off", 3916, 7828},
                                           Known{"man.off", 17495, 34986}, Known{"refined_elephant.off", 44460, 88928},
                                           Known{"ChineseDragon-10kv.off", 10000, 19994}),
                         [](const auto& info) {
                           std::string name = info.param.file;
                           name = name.substr(0, name.find('.'));
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

TEST(RealMeshes, CowIsClosedAndManifold) {
  ARAP_REQUIRE_EXTERNAL(path, "cow.off");
  const MeshStats s = compute_stats(load_mesh(path).mesh);
  EXPECT_TRUE(s.manifold());
  EXPECT_EQ(s.components, 1u);
}

}  // namespace
}  // namespace arap
