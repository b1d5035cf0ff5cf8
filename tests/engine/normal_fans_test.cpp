// The normals' fans (normal_fans.h) against the triangle list itself: each vertex's consecutive pairs are
// exactly its corners in the mesh's orientation, each once; a closed manifold vertex is one closed run and
// a boundary vertex one open run; non-manifold and inconsistently oriented corners still all appear.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <utility>

#include "arap/generate.h"
#include "engine/render/normal_fans.h"

namespace engine {
namespace {

using Pairs = std::multiset<std::pair<std::uint32_t, std::uint32_t>>;

// Vertex v's (next, previous) corners from the triangle list, and the pairs its fans close.
Pairs corners_of(const arap::Mesh& m, int v) {
  Pairs p;
  for (int f = 0; f < m.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.triangles(f, k) == v)
        p.insert({static_cast<std::uint32_t>(m.triangles(f, (k + 1) % 3)), static_cast<std::uint32_t>(m.triangles(f, (k + 2) % 3))});
  return p;
}

Pairs pairs_of(const NormalFans& fans, int v) {
  Pairs p;
  const std::uint32_t begin = fans.offsets[static_cast<std::size_t>(v)], end = fans.offsets[static_cast<std::size_t>(v) + 1];
  for (std::uint32_t q = begin; q < end; ++q) {
    if (q == begin) {
      EXPECT_NE(fans.entries[q] & fan_start, 0u) << "vertex " << v << ": a list starts a run";
    }
    if (q + 1 < end && (fans.entries[q + 1] & fan_start) == 0) p.insert({fans.entries[q] & ~fan_start, fans.entries[q + 1]});
  }
  return p;
}

int runs_of(const NormalFans& fans, int v) {
  int runs = 0;
  for (std::uint32_t q = fans.offsets[static_cast<std::size_t>(v)]; q < fans.offsets[static_cast<std::size_t>(v) + 1]; ++q)
    runs += (fans.entries[q] & fan_start) != 0;
  return runs;
}

void expect_every_corner_once(const arap::Mesh& m, const NormalFans& fans) {
  ASSERT_EQ(fans.offsets.size(), static_cast<std::size_t>(m.vertex_count()) + 1);
  EXPECT_EQ(fans.offsets.back(), fans.entries.size());
  for (int v = 0; v < m.vertex_count(); ++v) EXPECT_EQ(pairs_of(fans, v), corners_of(m, v)) << "vertex " << v;
}

TEST(NormalFans, AClosedManifoldVertexIsOneClosedRun) {
  const arap::Mesh m = arap::make_icosphere(2);
  const NormalFans fans = normal_fans(m);
  expect_every_corner_once(m, fans);
  for (int v = 0; v < m.vertex_count(); ++v) {
    const std::uint32_t begin = fans.offsets[static_cast<std::size_t>(v)], end = fans.offsets[static_cast<std::size_t>(v) + 1];
    EXPECT_EQ(runs_of(fans, v), 1) << "vertex " << v;
    EXPECT_EQ(end - begin, corners_of(m, v).size() + 1) << "vertex " << v;
    EXPECT_EQ(fans.entries[begin] & ~fan_start, fans.entries[end - 1]) << "vertex " << v << ": the run closes";
  }
}

TEST(NormalFans, ABoundaryVertexIsOneOpenRun) {
  const arap::Mesh m = arap::make_grid(6);
  const NormalFans fans = normal_fans(m);
  expect_every_corner_once(m, fans);
  int open = 0;
  for (int v = 0; v < m.vertex_count(); ++v) {
    EXPECT_EQ(runs_of(fans, v), 1) << "vertex " << v;
    const std::uint32_t begin = fans.offsets[static_cast<std::size_t>(v)], end = fans.offsets[static_cast<std::size_t>(v) + 1];
    open += (fans.entries[begin] & ~fan_start) != fans.entries[end - 1];
  }
  EXPECT_EQ(open, 4 * 6) << "the grid's boundary vertices";
}

TEST(NormalFans, NonManifoldAndFlippedCornersAllAppear) {
  // About vertex 0: a bowtie (two fans that share only the vertex) and a triangle flipped against its
  // neighbour across edge 0-3; a fin of three triangles on edge 1-2; vertex 11 used by no triangle.
  arap::Mesh m;
  m.positions.setRandom(12, 3);
  m.triangles.resize(8, 3);
  m.triangles << 0, 1, 2,  //
      0, 2, 3,             //
      3, 0, 9,             // 3 -> 0, as in 0, 2, 3: flipped
      0, 4, 5,             // the bowtie's other side
      0, 6, 4,             //
      1, 7, 2,             // the fin
      2, 1, 8,             //
      4, 6, 10;
  const NormalFans fans = normal_fans(m);
  expect_every_corner_once(m, fans);
  EXPECT_EQ(fans.offsets[12], fans.offsets[11]) << "vertex 11 is used by no triangle";
  EXPECT_EQ(runs_of(fans, 0), 3) << "the bowtie's sides and the flipped triangle cannot chain";
}

TEST(NormalFans, AFinOfThousandsOfTrianglesOnOneEdge) {
  // Half of them each way round, so that every run at 0 and 1 ends after one step and the next one takes
  // the next of the equal corners (found from a cursor, not by a scan from the first).
  constexpr int k = 2000;
  arap::Mesh m;
  m.positions.setRandom(k + 2, 3);
  m.triangles.resize(k, 3);
  for (int f = 0; f < k; ++f) {
    if (f % 2 == 0) m.triangles.row(f) << 0, 1, f + 2;
    else m.triangles.row(f) << 1, 0, f + 2;
  }
  const NormalFans fans = normal_fans(m);
  expect_every_corner_once(m, fans);
}

}  // namespace
}  // namespace engine
