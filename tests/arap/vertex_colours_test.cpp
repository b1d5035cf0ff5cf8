// Vertex colours: what each reader takes from its format's conventions, what every writer puts back, and
// that a pose written in another format, a conversion and a subdivision keep them.
#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <random>
#include <sstream>

#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/subdivide.h"
#include "test_support.h"

namespace arap {
namespace {

using Rgb = Eigen::RowVector3f;

Rgb bytes(int r, int g, int b) { return test::colour_bytes(r, g, b); }

using test::extra_names;

const char* const triangle_faces = "f 1 2 3\n";

TEST(VertexColours, ObjReadsRgbAfterXyzOnZeroToOneOrOnBytesWhereAValueExceedsOne) {
  const LoadedMesh unit = parse_mesh("v 0 0 0 0.25 0.5 0.75\nv 1 0 0 1 0 0\nv 0 1 0 0 0 1\n" + std::string(triangle_faces),
                                     MeshFormat::obj, "unit.obj");
  ASSERT_EQ(unit.colours.rows(), 3);
  EXPECT_EQ(unit.colours.row(0), Rgb(0.25f, 0.5f, 0.75f));
  EXPECT_EQ(unit.colours.row(1), Rgb(1, 0, 0));
  EXPECT_EQ(unit.colours.row(2), Rgb(0, 0, 1));
  EXPECT_TRUE(unit.report.extras.empty()) << "colours that are read are not listed as left out";

  const LoadedMesh byte = parse_mesh("v 0 0 0 255 128 0\nv 1 0 0 0 0 1\nv 0 1 0 300 20 -5\n" + std::string(triangle_faces),
                                     MeshFormat::obj, "bytes.obj");
  ASSERT_EQ(byte.colours.rows(), 3);
  EXPECT_EQ(byte.colours.row(0), bytes(255, 128, 0));
  EXPECT_EQ(byte.colours.row(1), bytes(0, 0, 1)) << "one scale for the whole file";
  EXPECT_EQ(byte.colours.row(2), bytes(255, 20, 0)) << "held to the range";
}

TEST(VertexColours, AnObjVertexWithoutAColourIsWhiteAndAFileWithoutAnyHasNone) {
  // The first vertex has none, the second a w, the third a colour, the fourth none.
  const LoadedMesh some =
      parse_mesh("v 0 0 0\nv 1 0 0 0.5\nv 0 1 0 0.1 0.2 0.3\nv 1 1 0\nf 1 2 3\nf 2 4 3\n", MeshFormat::obj, "some.obj");
  ASSERT_EQ(some.colours.rows(), 4);
  EXPECT_EQ(some.colours.row(0), Rgb(1, 1, 1));
  EXPECT_EQ(some.colours.row(1), Rgb(1, 1, 1));
  EXPECT_EQ(some.colours.row(2), Rgb(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(some.colours.row(3), Rgb(1, 1, 1));
  const LoadedMesh none = parse_mesh("v 0 0 0\nv 1 0 0 1\nv 0 1 0\n" + std::string(triangle_faces), MeshFormat::obj, "none.obj");
  EXPECT_EQ(none.colours.rows(), 0);
  EXPECT_EQ(none.source->colours.rows(), 0);
  // Seven values: x y z and the colour, then an alpha.
  const LoadedMesh seven = parse_mesh("v 0 0 0 0.1 0.2 0.3 0.9\nv 1 0 0\nv 0 1 0\n" + std::string(triangle_faces),
                                      MeshFormat::obj, "seven.obj");
  ASSERT_EQ(seven.colours.rows(), 3);
  EXPECT_EQ(seven.colours.row(0), Rgb(0.1f, 0.2f, 0.3f));
}

TEST(VertexColours, OffReadsCoffBytesOrUnitValuesAndDropsTheAlpha) {
  const LoadedMesh coff = parse_mesh("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 128 0 255\n0 1 0 0 0 64 128\n3 0 1 2\n",
                                     MeshFormat::off, "bytes.off");
  ASSERT_EQ(coff.colours.rows(), 3);
  EXPECT_EQ(coff.colours.row(0), bytes(255, 0, 0));
  EXPECT_EQ(coff.colours.row(1), bytes(0, 128, 0));
  EXPECT_EQ(coff.colours.row(2), bytes(0, 0, 64));
  EXPECT_TRUE(coff.report.extras.empty());
  const LoadedMesh unit = parse_mesh("COFF\n3 1 0\n0 0 0 0.9 0 0\n1 0 0 0 0.9 0\n0 1 0 0 0 1\n3 0 1 2\n", MeshFormat::off, "unit.off");
  ASSERT_EQ(unit.colours.rows(), 3);
  EXPECT_EQ(unit.colours.row(0), Rgb(0.9f, 0, 0));
  EXPECT_EQ(unit.colours.row(2), Rgb(0, 0, 1));
  // CNOFF: the normal comes first, the colour after it.
  const LoadedMesh normals = parse_mesh("CNOFF\n3 1 0\n0 0 0 0 0 1 0.1 0.2 0.3\n1 0 0 0 0 1 0.4 0.5 0.6\n0 1 0 0 0 1 0.7 0.8 0.9\n3 0 1 2\n",
                                        MeshFormat::off, "normals.off");
  ASSERT_EQ(normals.colours.rows(), 3);
  EXPECT_EQ(normals.colours.row(1), Rgb(0.4f, 0.5f, 0.6f));
  EXPECT_EQ(extra_names(normals), std::vector<std::string>{"normals"});
  EXPECT_EQ(parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off, "plain.off").colours.rows(), 0);
}

TEST(VertexColours, AnOffColourMapIndexIsNotAColourAndIsListedAsLeftOut) {
  const LoadedMesh indexed = parse_mesh("COFF\n3 1 0\n0 0 0 7\n1 0 0 0.5 0.5 0.5\n0 1 0\n3 0 1 2\n", MeshFormat::off, "map.off");
  ASSERT_EQ(indexed.colours.rows(), 3);
  EXPECT_EQ(indexed.colours.row(0), Rgb(1, 1, 1));
  EXPECT_EQ(indexed.colours.row(1), Rgb(0.5f, 0.5f, 0.5f));
  EXPECT_EQ(indexed.colours.row(2), Rgb(1, 1, 1));
  ASSERT_EQ(indexed.report.extras.size(), 1u);
  EXPECT_EQ(indexed.report.extras[0].what, "vertex colour map indices");
  EXPECT_EQ(indexed.report.extras[0].count, 1u);
}

std::string ply_with(const std::string& encoding, const std::string& colour_properties, const std::string& body) {
  return "ply\nformat " + encoding + " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" +
         colour_properties + "element face 1\nproperty list uchar int vertex_indices\nend_header\n" + body;
}

TEST(VertexColours, PlyReadsRedGreenBlueOnTheRangeOfTheirType) {
  const LoadedMesh uchar = parse_mesh(
      ply_with("ascii", "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n",
               "0 0 0 255 0 0 255\n1 0 0 0 1 0 255\n0 1 0 0 0 128 255\n3 0 1 2\n"),
      MeshFormat::ply, "uchar.ply");
  ASSERT_EQ(uchar.colours.rows(), 3);
  EXPECT_EQ(uchar.colours.row(0), bytes(255, 0, 0));
  EXPECT_EQ(uchar.colours.row(1), bytes(0, 1, 0)) << "a uchar is on 0..255 even where no value exceeds 1";
  EXPECT_EQ(uchar.colours.row(2), bytes(0, 0, 128));
  EXPECT_TRUE(uchar.report.extras.empty()) << "the alpha goes with the colour that is read";

  const LoadedMesh ushort = parse_mesh(
      ply_with("ascii", "property ushort diffuse_red\nproperty ushort diffuse_green\nproperty ushort diffuse_blue\n",
               "0 0 0 65535 0 0\n1 0 0 0 65535 0\n0 1 0 0 0 32768\n3 0 1 2\n"),
      MeshFormat::ply, "ushort.ply");
  ASSERT_EQ(ushort.colours.rows(), 3);
  EXPECT_EQ(ushort.colours.row(0), Rgb(1, 0, 0));
  EXPECT_EQ(ushort.colours.row(2), Rgb(0, 0, 32768.0f / 65535.0f));

  // Binary floats, on 0..1.
  std::string body;
  const auto put = [&](auto v) { body.append(reinterpret_cast<const char*>(&v), sizeof v); };
  const float values[3][6] = {{0, 0, 0, 0.25f, 0.5f, 1}, {1, 0, 0, 1, 0, 0}, {0, 1, 0, 0, 1, 0}};
  for (const auto& v : values)
    for (float x : v) put(x);
  put(static_cast<unsigned char>(3));
  for (int i : {0, 1, 2}) put(i);
  const LoadedMesh floats = parse_mesh(ply_with("binary_little_endian", "property float r\nproperty float g\nproperty float b\n", body),
                                       MeshFormat::ply, "float.ply");
  ASSERT_EQ(floats.colours.rows(), 3);
  EXPECT_EQ(floats.colours.row(0), Rgb(0.25f, 0.5f, 1));
  EXPECT_EQ(floats.colours.row(2), Rgb(0, 1, 0));
}

TEST(VertexColours, APlyWithoutAllThreeChannelsHasNoneAndListsWhatItHas) {
  const LoadedMesh two = parse_mesh(ply_with("ascii", "property uchar red\nproperty uchar green\n", "0 0 0 1 2\n1 0 0 3 4\n0 1 0 5 6\n3 0 1 2\n"),
                                    MeshFormat::ply, "two.ply");
  EXPECT_EQ(two.colours.rows(), 0);
  EXPECT_EQ(extra_names(two), std::vector<std::string>{"vertex colours"});
}

// Every writer puts the colours back, each in its format's convention; a mesh without colours is written without.
class ColourRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(ColourRoundTrip, EveryWriterKeepsTheColours) {
  const Mesh mesh = make_icosphere(1);
  Colours colours(mesh.vertex_count(), 3);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  for (Eigen::Index i = 0; i < colours.size(); ++i) colours.data()[i] = static_cast<float>(byte(rng)) / 255.0f;
  colours.row(0) = Rgb(0, 0, 0);  // a black vertex is still a colour, on any scale
  const auto path = test::scratch_dir() / (std::string("coloured.") + GetParam());
  save_mesh(path, mesh, colours);
  const LoadedMesh back = load_mesh(path);
  ASSERT_EQ(back.colours.rows(), mesh.vertex_count());
  for (int v = 0; v < mesh.vertex_count(); ++v)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back.colours(v, k), colours(v, k), 1e-6f) << "vertex " << v;
  EXPECT_TRUE((back.mesh.positions.array() == mesh.positions.array()).all());
  EXPECT_TRUE(back.report.extras.empty());
  if (std::string(GetParam()) == "off") {
    // OFF's colours are bytes, as CGAL and MeshLab write and read them: "x y z r g b a" with integers.
    std::istringstream text(test::read_file(path));
    std::string line;
    for (int k = 0; k < 4; ++k) std::getline(text, line);  // COFF, the counts, vertex 0, vertex 1
    std::istringstream tokens(line);
    std::vector<std::string> t(std::istream_iterator<std::string>{tokens}, {});
    ASSERT_EQ(t.size(), 7u) << line;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(t[3 + k], std::to_string(std::lround(colours(1, k) * 255.0f))) << line;
    EXPECT_EQ(t[6], "255") << line;
  }

  const auto plain = test::scratch_dir() / (std::string("plain.") + GetParam());
  save_mesh(plain, mesh);
  EXPECT_EQ(load_mesh(plain).colours.rows(), 0);
  EXPECT_EQ(test::read_file(plain).find("COFF"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Formats, ColourRoundTrip, ::testing::Values("obj", "off", "ply"));

TEST(VertexColours, AColourCountOtherThanTheVertexCountIsRefusedNamingTheFile) {
  const Mesh mesh = make_icosphere(0);
  const auto path = test::scratch_dir() / "short.ply";
  try {
    save_mesh(path, mesh, Colours::Zero(3, 3));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.ply: 3 vertex colours for 12 vertices"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(VertexColours, APoseWrittenInAnotherFormatKeepsTheSourceColours) {
  const Mesh ico = make_icosphere(1);
  std::string off = fmt::format("COFF\n{} {} 0\n", ico.vertex_count(), ico.triangle_count());
  for (int v = 0; v < ico.vertex_count(); ++v)
    off += fmt::format("{} {} {} {} {} {} 255\n", ico.positions(v, 0), ico.positions(v, 1), ico.positions(v, 2), v, 2 * v, 255 - v);
  for (int f = 0; f < ico.triangle_count(); ++f) off += fmt::format("3 {} {} {}\n", ico.triangles(f, 0), ico.triangles(f, 1), ico.triangles(f, 2));
  const LoadedMesh loaded = parse_mesh(off, MeshFormat::off, "ico.off");
  const Positions pose = loaded.mesh.positions * 2.0;
  for (const char* ext : {"obj", "ply"}) {
    const auto path = test::scratch_dir() / (std::string("ico-pose.") + ext);
    EXPECT_EQ(save_pose(path, loaded.mesh, pose, loaded.source.get()), PoseWritten::positions_and_triangles);
    const LoadedMesh back = load_mesh(path);
    ASSERT_EQ(back.colours.rows(), ico.vertex_count()) << ext;
    for (int v = 0; v < ico.vertex_count(); ++v) EXPECT_EQ(back.colours.row(v), bytes(v, 2 * v, 255 - v)) << ext << " vertex " << v;
  }
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, loaded.source.get(), "ico-pose.obj"), " (positions, triangles and vertex colours)");
}

// A midpoint's colour is the mean of its edge's ends, found here by the midpoint's position.
TEST(VertexColours, SubdivisionGivesAMidpointTheMeanOfItsEndsColours) {
  const Mesh mesh = make_icosphere(0);
  Colours colours(mesh.vertex_count(), 3);
  for (int v = 0; v < mesh.vertex_count(); ++v) colours.row(v) = Rgb(static_cast<float>(v) / 11.0f, 1.0f - static_cast<float>(v) / 11.0f, 0.5f);
  Colours subdivided = colours;
  const Mesh fine = subdivide_midpoint(mesh, &subdivided);
  ASSERT_EQ(subdivided.rows(), fine.vertex_count());
  EXPECT_TRUE(subdivided.topRows(mesh.vertex_count()) == colours);
  int checked = 0;
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles(f, k), b = mesh.triangles(f, (k + 1) % 3);
      const Eigen::RowVector3d mid = 0.5 * (mesh.positions.row(a) + mesh.positions.row(b));
      for (int v = mesh.vertex_count(); v < fine.vertex_count(); ++v)
        if (fine.positions.row(v) == mid) {
          EXPECT_TRUE(subdivided.row(v).isApprox(0.5f * (colours.row(a) + colours.row(b)))) << "midpoint " << v;
          ++checked;
        }
    }
  EXPECT_EQ(checked, 2 * (fine.vertex_count() - mesh.vertex_count())) << "each edge seen from both of its triangles";
  Colours wrong(2, 3);
  subdivide_midpoint(mesh, &wrong);
  EXPECT_EQ(wrong.rows(), 2) << "colours of another mesh are left as they are";
}

}  // namespace
}  // namespace arap
