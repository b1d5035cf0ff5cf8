// Textures: an OBJ's texture coordinates (vt, and each corner's v/vt) and its materials' map_Kd, read by
// load_mesh into a row of corner coordinates a triangle and the decoded image; what happens when either is
// missing or malformed (the mesh loads, drawn without the texture, and a warning says why).
#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "arap/mesh_io.h"
#include "test_support.h"

namespace arap {
namespace {

namespace fs = std::filesystem;

// The 2x2 PNG of the quirks folder: red, blue / lime, red (rows from the top).
fs::path quirks_texture() { return test::source_dir() / "tests/data/quirks/texture.png"; }

// A folder of the scratch space holding `files` (name, bytes) and a copy of the quirks texture as each of `images`.
fs::path folder_with(const std::string& folder, std::initializer_list<std::pair<std::string, std::string>> files,
                     std::initializer_list<std::string> images = {}) {
  const fs::path dir = test::scratch_dir() / folder;
  fs::remove_all(dir);
  for (const auto& [name, bytes] : files) {
    fs::create_directories((dir / name).parent_path());
    test::write_file(fs::relative(dir / name, test::scratch_dir()).string(), bytes);
  }
  for (const std::string& image : images) {
    fs::create_directories((dir / image).parent_path());
    fs::copy_file(quirks_texture(), dir / image, fs::copy_options::overwrite_existing);
  }
  return dir;
}

bool row_is_nan(const CornerUvs& uvs, Eigen::Index t) { return uvs.row(t).array().isNaN().all(); }

TEST(Texture, TheQuirksObjReadsItsCornersCoordinatesAndItsMaterialsImage) {
  const LoadedMesh m = load_mesh(test::source_dir() / "tests/data/quirks/uv-normals-groups-materials.obj");
  EXPECT_TRUE(m.report.warnings.empty()) << m.report.warnings.front();
  ASSERT_NE(m.texture, nullptr);
  EXPECT_EQ(m.texture->path, "texture.png");
  ASSERT_EQ(m.texture->width, 2);
  ASSERT_EQ(m.texture->height, 2);
  const std::vector<std::uint8_t> rgba = {255, 0, 0, 255, 0, 0, 255, 255, 0, 255, 0, 255, 255, 0, 0, 255};
  EXPECT_EQ(m.texture->rgba, rgba);
  ASSERT_EQ(m.corner_uvs.rows(), m.mesh.triangle_count());
  ASSERT_EQ(m.mesh.triangle_count(), 3);
  // f 1/1/1 2/2/1 3/3/1, then f 1//2 3//2 4//2 (none), then f -4/1 -2/2 -1/3 (relative: 1/1 3/2 4/3).
  Eigen::Matrix<float, 1, 6> first, third;
  first << 0, 0, 1, 0, 0, 1;
  third << 0, 0, 1, 0, 0, 1;
  EXPECT_EQ(m.corner_uvs.row(0), first);
  EXPECT_TRUE(row_is_nan(m.corner_uvs, 1));
  EXPECT_EQ(m.corner_uvs.row(2), third);
  EXPECT_EQ(m.mesh.triangles.row(2), Eigen::RowVector3i(0, 2, 3));
  // The byte parser reads no other file: no texture.
  const LoadedMesh bytes = parse_mesh(test::read_file(test::source_dir() / "tests/data/quirks/uv-normals-groups-materials.obj"),
                                      MeshFormat::obj, "quirk.obj");
  EXPECT_EQ(bytes.texture, nullptr);
  EXPECT_EQ(bytes.corner_uvs.rows(), 0);
}

// A quad and a pentagon fan into triangles whose corners keep their own coordinates; a degenerate triangle
// of the pentagon is dropped with its coordinates; a face before them names none, and one after them names
// them at only two corners (neither is textured); map_Kd's options are skipped, a name with blanks and a
// Windows path are read, from the library's folder; relative vt indices count back.
TEST(Texture, PolygonsFanWithTheirCornersAndMapKdOptionsAreSkipped) {
  const fs::path dir = folder_with(
      "texture-fan",
      {{"fan.obj",
        "mtllib lib/fan.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 3 1 0\n"
        "vt 0 0\nvt 0.5 0\nvt 0.5 0.5\nvt 0 0.5\nvt 0.25 0.75 0\n"
        "usemtl skin\nf 1 2 4\nf 1/1 2/2 3/3 4/4\nf 2/-4 5/-3 6/-2 7/-1\nf 1/1 3 4/4\n"},
       {"lib/fan.mtl", "newmtl skin\r\nKd 0.8 0.8 0.8\r\nmap_Kd -s 1 1 1 -o 0.5 0.5 -clamp on -mm 0 1 maps\\my skin.png\r\n"}},
      {"lib/maps/my skin.png"});
  const LoadedMesh m = load_mesh(dir / "fan.obj");
  ASSERT_EQ(m.report.warnings.size(), 2u) << ::testing::PrintToString(m.report.warnings);  // and vertex 5 unused
  EXPECT_NE(m.report.warnings[0].find("dropped 1 degenerate triangle"), std::string::npos);
  ASSERT_NE(m.texture, nullptr);
  EXPECT_EQ(m.texture->path, "lib/maps/my skin.png");
  EXPECT_EQ(m.texture->width, 2);
  // The first face, the quad's two, the pentagon's (2 5 6) dropped for (2 6 7), and the last face.
  ASSERT_EQ(m.mesh.triangle_count(), 5);
  ASSERT_EQ(m.corner_uvs.rows(), 5);
  Eigen::Matrix<float, 1, 6> a, b, c;
  a << 0, 0, 0.5f, 0, 0.5f, 0.5f;
  b << 0, 0, 0.5f, 0.5f, 0, 0.5f;
  c << 0.5f, 0, 0, 0.5f, 0.25f, 0.75f;  // corners 2/2 6/4 7/5
  EXPECT_TRUE(row_is_nan(m.corner_uvs, 0));
  EXPECT_EQ(m.corner_uvs.row(1), a);
  EXPECT_EQ(m.corner_uvs.row(2), b);
  EXPECT_EQ(m.mesh.triangles.row(3), Eigen::RowVector3i(1, 5, 6));
  EXPECT_EQ(m.corner_uvs.row(3), c);
  EXPECT_TRUE(row_is_nan(m.corner_uvs, 4));
  // The material's Kd stays its faces' colour, for a raster without the texture.
  ASSERT_EQ(m.face_colours.rows(), 5);
  EXPECT_FLOAT_EQ(m.face_colours(3, 0), 0.8f);
}

TEST(Texture, OfTwoTexturesTheMostFacesOneIsDrawnAndTheOthersFacesKeepTheirColours) {
  const fs::path dir = folder_with(
      "texture-two",
      {{"two.obj",
        "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
        "usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 3/2 4/3\nf 1/1 2/2 4/3\nusemtl plain\nf 2/1 3/2 4/3\n"},
       {"two.mtl", "newmtl a\nKd 1 0 0\nmap_Kd a.png\nnewmtl b\nKd 0 0 1\nmap_Kd b.png\nnewmtl plain\nKd 0 1 0\n"}},
      {"a.png", "b.png"});
  const LoadedMesh m = load_mesh(dir / "two.obj");
  ASSERT_NE(m.texture, nullptr);
  EXPECT_EQ(m.texture->path, "b.png");
  ASSERT_EQ(m.report.warnings.size(), 1u);
  EXPECT_EQ(m.report.warnings[0], fmt::format("{}: its materials use 2 textures; arap draws one, b.png (the most faces'), and "
                                              "the other faces in their material colours", (dir / "two.obj").string()));
  ASSERT_EQ(m.corner_uvs.rows(), 4);
  EXPECT_TRUE(row_is_nan(m.corner_uvs, 0));
  EXPECT_FALSE(row_is_nan(m.corner_uvs, 1));
  EXPECT_FALSE(row_is_nan(m.corner_uvs, 2));
  EXPECT_TRUE(row_is_nan(m.corner_uvs, 3));
  EXPECT_EQ(m.face_colours.row(0), Eigen::RowVector3f(1, 0, 0));
  EXPECT_EQ(m.face_colours.row(3), Eigen::RowVector3f(0, 1, 0));
}

// Each problem leaves the mesh whole, without its texture, and a warning that names the file and the problem.
TEST(Texture, AMissingImageOrBadCoordinatesLoadTheMeshWithoutItAndSayWhy) {
  const std::string obj_head = "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::string mtl = "newmtl t\nKd 0.5 0.5 0.5\nmap_Kd t.png\n";
  struct Case {
    const char* name;
    std::string obj;
    bool image;
    std::string warning;
  };
  const Case cases[] = {
      {"missing", obj_head + "vt 0 0\nvt 1 0\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3\n", false,
       "texture t.png cannot be read (missing): the faces are drawn in their material colours"},
      {"bad-vt", obj_head + "vt 0 0\nvt 1 zero\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3\n", true,
       "line 6: texture coordinate 2 is not 1 to 3 numbers: the mesh is drawn without its texture"},
      {"no-values", obj_head + "vt\nvt 1 0\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3\n", true,
       "line 5: texture coordinate 1 is not 1 to 3 numbers: the mesh is drawn without its texture"},
      {"four-values", obj_head + "vt 0 0 0 0\nvt 1 0\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3\n", true,
       "line 5: texture coordinate 1 is not 1 to 3 numbers: the mesh is drawn without its texture"},
      {"back-too-far", obj_head + "vt 0 0\nusemtl t\nf 1/1 2/-2 3/1\n", true,
       "line 7: corner 2 names no texture coordinate the file has: the mesh is drawn without its texture"},
      {"beyond", obj_head + "vt 0 0\nusemtl t\nf 1/1 2/9 3/1\n", true,
       "a face corner names a texture coordinate beyond the file's last: the mesh is drawn without its texture"},
      {"huge", obj_head + "vt 0 0\nusemtl t\nf 1/1 2/99999999999 3/1\n", true,
       "line 7: corner 2 names no texture coordinate the file has: the mesh is drawn without its texture"},
  };
  for (const Case& c : cases) {
    const fs::path dir = folder_with(std::string("texture-") + c.name, {{"t.obj", c.obj}, {"t.mtl", mtl}});
    if (c.image) fs::copy_file(quirks_texture(), dir / "t.png");
    const LoadedMesh m = load_mesh(dir / "t.obj");
    EXPECT_EQ(m.mesh.triangle_count(), 1) << c.name;
    EXPECT_EQ(m.texture, nullptr) << c.name;
    EXPECT_EQ(m.corner_uvs.rows(), 0) << c.name;
    EXPECT_EQ(m.face_colours.rows(), 1) << c.name << ": the material's colour stays";
    ASSERT_EQ(m.report.warnings.size(), 1u) << c.name;
    EXPECT_EQ(m.report.warnings[0], fmt::format("{}: {}", (dir / "t.obj").string(), c.warning)) << c.name;
  }
  // Not an image, and an image too large to draw (only its header is read).
  const fs::path dir = folder_with("texture-not-image", {{"t.obj", obj_head + "vt 0 0\nusemtl t\nf 1/1 2/1 3/1\n"},
                                                         {"t.mtl", mtl}, {"t.png", "not a PNG"}});
  const LoadedMesh m = load_mesh(dir / "t.obj");
  EXPECT_EQ(m.texture, nullptr);
  ASSERT_EQ(m.report.warnings.size(), 1u);
  EXPECT_NE(m.report.warnings[0].find("texture t.png cannot be read (not an image stb_image reads: "), std::string::npos)
      << m.report.warnings[0];
  std::string huge = test::read_file(quirks_texture());
  huge.replace(16, 8, std::string("\x00\x00\x50\x00\x00\x00\x00\x02", 8));  // IHDR: 20480 x 2
  test::write_file("texture-not-image/t.png", huge);
  const LoadedMesh wide = load_mesh(dir / "t.obj");
  EXPECT_EQ(wide.texture, nullptr);
  ASSERT_EQ(wide.report.warnings.size(), 1u);
  EXPECT_NE(wide.report.warnings[0].find("(20480x2 pixels, over the 16384 a side arap draws)"), std::string::npos)
      << wide.report.warnings[0];
  // Without a map_Kd, coordinates that are wrong are no concern of the mesh: no warning.
  const fs::path plain = folder_with("texture-plain", {{"p.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 x\nf 1/1 2/1 3/1\n"}});
  EXPECT_TRUE(load_mesh(plain / "p.obj").report.warnings.empty());
}

}  // namespace
}  // namespace arap
