// Face colours: OFF's after a face's indices, PLY's face red green blue and an OBJ's materials, each triangle
// of a polygon taking its colour; what the writers put back (an OBJ as a material per colour), and what a
// pose in another format and a conversion's subdivision do with them.
#include <gtest/gtest.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/subdivide.h"
#include "test_support.h"

namespace arap {
namespace {

using Rgb = Eigen::RowVector3f;

Rgb bytes(int r, int g, int b) { return test::colour_bytes(r, g, b); }

using test::extra_names;

// The triangle with these corners (in any rotation), or -1.
int triangle_with(const Mesh& mesh, int a, int b, int c) {
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles(f, k) == a && mesh.triangles(f, (k + 1) % 3) == b && mesh.triangles(f, (k + 2) % 3) == c) return f;
  return -1;
}

// A square of four vertices and a fifth on the line through two of them: a red quad (two triangles), a
// degenerate triangle (dropped) between the green and blue ones, and one face with no colour.
const char* const square_off =
    "OFF\n6 5 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n2 1 0\n"
    "4 0 1 2 3 255 0 0 # red, with a comment\n"
    "3 1 4 5 0 255 0 128\n"
    "3 0 1 4 9 9 9\n"
    "3 1 5 2 0 0 255\n"
    "3 2 4 5\n";

TEST(FaceColours, OffColoursFollowTheirPolygonsThroughTriangulationAndTheDroppedTriangles) {
  const LoadedMesh m = parse_mesh(square_off, MeshFormat::off, "square.off");
  ASSERT_EQ(m.mesh.triangle_count(), 5);  // the quad's two, and three of the four triangles
  EXPECT_EQ(m.report.degenerate_dropped, 1u);
  ASSERT_EQ(m.face_colours.rows(), 5);
  EXPECT_EQ(m.colours.rows(), 0) << "face colours are not vertex colours";
  EXPECT_EQ(m.face_colours.row(triangle_with(m.mesh, 0, 1, 2)), bytes(255, 0, 0));
  EXPECT_EQ(m.face_colours.row(triangle_with(m.mesh, 0, 2, 3)), bytes(255, 0, 0));
  EXPECT_EQ(m.face_colours.row(triangle_with(m.mesh, 1, 4, 5)), bytes(0, 255, 0)) << "the alpha dropped";
  EXPECT_EQ(m.face_colours.row(triangle_with(m.mesh, 1, 5, 2)), bytes(0, 0, 255)) << "after the dropped triangle";
  EXPECT_EQ(m.face_colours.row(triangle_with(m.mesh, 2, 4, 5)), Rgb(1, 1, 1)) << "a face without a colour is white";
  EXPECT_EQ(extra_names(m), std::vector<std::string>{"polygons of 4 or more corners"}) << "read, so not listed";
  EXPECT_EQ(m.source->face_colours, m.face_colours);

  // CGAL's mesh_with_colors.off: unit floats, on 0..1.
  const LoadedMesh unit = parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 0.9 0 0.25\n", MeshFormat::off, "unit.off");
  ASSERT_EQ(unit.face_colours.rows(), 1);
  EXPECT_EQ(unit.face_colours.row(0), Rgb(0.9f, 0, 0.25f));
  const LoadedMesh none = parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off, "none.off");
  EXPECT_EQ(none.face_colours.rows(), 0);
}

TEST(FaceColours, AnOffColourMapIndexIsNotAColourAndIsListedAsLeftOut) {
  const LoadedMesh m = parse_mesh("OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2 7\n3 1 3 2 1 2\n", MeshFormat::off, "map.off");
  EXPECT_EQ(m.face_colours.rows(), 0);
  ASSERT_EQ(m.report.extras.size(), 1u);
  EXPECT_EQ(m.report.extras[0].what, "face colour map indices");
  EXPECT_EQ(m.report.extras[0].count, 2u);
}

// An OBJ's faces take the diffuse colour (Kd) of their material (usemtl) from its libraries (mtllib), when it
// is read from a file; a face without a material, or whose material has no Kd, is white.
TEST(FaceColours, ObjFacesTakeTheirMaterialsDiffuseColourFromTheLibraries) {
  const auto dir = test::scratch_dir() / "materials";
  std::filesystem::create_directories(dir / "lib");
  test::write_file("materials/lib/one.mtl", "newmtl red\nKd 1 0 0\nnewmtl plain\nNs 10\n");
  test::write_file("materials/two.mtl", "# two\nnewmtl blue paint\n  Ka 0 0 0\n  Kd 0.1 0.2 0.9\nnewmtl odd\nKd spectral x.rfl\n");
  const std::string obj =
      "mtllib lib/one.mtl two.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\n"
      "f 1 2 3\nusemtl red\nf 1 3 4 2\nusemtl blue paint\nf 2 5 3\nusemtl plain\nf 1 2 4\nusemtl odd\nf 2 3 5\n"
      "usemtl red\nf 3 4 5\n";
  const auto path = test::write_file("materials/model.obj", obj);
  const LoadedMesh m = load_mesh(path);
  EXPECT_TRUE(m.report.warnings.empty()) << m.report.warnings.front();
  ASSERT_EQ(m.mesh.triangle_count(), 7);
  ASSERT_EQ(m.face_colours.rows(), 7);
  const Rgb white(1, 1, 1), red(1, 0, 0), blue(0.1f, 0.2f, 0.9f);
  const std::vector<Rgb> expected = {white, red, red, blue, white, white, red};  // the quad's two triangles red
  for (int f = 0; f < 7; ++f) EXPECT_EQ(m.face_colours.row(f), expected[static_cast<std::size_t>(f)]) << "triangle " << f;
  EXPECT_EQ(m.source->face_colours, m.face_colours);
  // The materials stay listed: a PLY written from it keeps the colours, not the libraries.
  const std::vector<std::string> extras = extra_names(m);
  EXPECT_NE(std::find(extras.begin(), extras.end(), "material libraries"), extras.end());
  const auto ply = dir / "model.ply";
  EXPECT_EQ(save_pose(ply, m.mesh, m.mesh.positions, m.source.get()), PoseWritten::positions_and_triangles);
  const Colours kept = load_mesh(ply).face_colours;
  ASSERT_EQ(kept.rows(), 7);
  EXPECT_LE((kept - m.face_colours).cwiseAbs().maxCoeff(), 0.51f / 255) << "as bytes";
  // From bytes alone there is no folder to find the libraries in.
  EXPECT_EQ(parse_mesh(obj, MeshFormat::obj, path.string()).face_colours.rows(), 0);
  // A library that is not there is a warning, and the mesh loads without the colours.
  const auto lost = test::write_file("materials/lost.obj", "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n");
  const LoadedMesh l = load_mesh(lost);
  EXPECT_EQ(l.face_colours.rows(), 0);
  ASSERT_EQ(l.report.warnings.size(), 1u);
  EXPECT_EQ(l.report.warnings[0],
            lost.string() + ": material library nowhere.mtl cannot be read (missing): the faces have no material colours");
}

TEST(FaceColours, PlyReadsTheFaceElementsRedGreenBlueOnTheRangeOfTheirType) {
  // colored_tetra.ply's layout (libcgal-demo): uchar colours between the indices and a label.
  const std::string tetra =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 4\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nproperty int label\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
      "3 0 2 1 255 0 0 1\n3 0 1 3 0 255 0 2\n3 0 3 2 0 0 255 3\n3 1 2 3 10 20 30 4\n";
  const LoadedMesh m = parse_mesh(tetra, MeshFormat::ply, "tetra.ply");
  ASSERT_EQ(m.face_colours.rows(), 4);
  EXPECT_EQ(m.face_colours.row(0), bytes(255, 0, 0));
  EXPECT_EQ(m.face_colours.row(3), bytes(10, 20, 30));
  EXPECT_EQ(extra_names(m), std::vector<std::string>{"face property 'label'"});

  // ushort channels on 0..65535, and a face with the alpha too.
  const std::string wide =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nproperty ushort red\nproperty ushort green\n"
      "property ushort blue\nproperty ushort alpha\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 65535 0 13107 65535\n";
  const LoadedMesh w = parse_mesh(wide, MeshFormat::ply, "wide.ply");
  ASSERT_EQ(w.face_colours.rows(), 1);
  EXPECT_EQ(w.face_colours.row(0), Rgb(1, 0, 0.2f));
  EXPECT_TRUE(w.report.extras.empty()) << "the alpha goes with the colours";

  // Two channels are not a colour: listed, not read.
  const std::string partial =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 1 2\n";
  const LoadedMesh p = parse_mesh(partial, MeshFormat::ply, "partial.ply");
  EXPECT_EQ(p.face_colours.rows(), 0);
  EXPECT_EQ(extra_names(p), std::vector<std::string>{"face colours"});
}

// The icosphere with a colour a triangle, written and read back by every writer.
TEST(FaceColours, EveryWriterKeepsThemAsBytesAndObjAsMaterials) {
  Mesh ico = make_icosphere(1);
  Colours faces(ico.triangle_count(), 3);
  for (int f = 0; f < ico.triangle_count(); ++f) faces.row(f) = bytes(3 * f, 255 - f, f % 7 * 30);
  for (const char* ext : {"off", "ply", "obj"}) {
    const auto path = test::scratch_dir() / (std::string("faces.") + ext);
    save_mesh(path, ico, {}, faces);
    const LoadedMesh back = load_mesh(path);
    EXPECT_TRUE((back.mesh.triangles.array() == ico.triangles.array()).all()) << ext;
    EXPECT_TRUE((back.mesh.positions.array() == ico.positions.array()).all()) << ext;
    EXPECT_EQ(back.colours.rows(), 0) << ext;
    EXPECT_TRUE(back.report.warnings.empty()) << ext;
    ASSERT_EQ(back.face_colours.rows(), ico.triangle_count()) << ext;
    EXPECT_EQ(back.face_colours, faces) << ext;
  }
  // OFF's are bytes (then the alpha), not unit values, which would read the same.
  std::istringstream off(test::read_file(test::scratch_dir() / "faces.off"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(off, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 2 + static_cast<std::size_t>(ico.vertex_count() + ico.triangle_count()));
  EXPECT_EQ(lines[2 + static_cast<std::size_t>(ico.vertex_count()) + 2],
            fmt::format("3 {} {} {} 6 253 60 255", ico.triangles(2, 0), ico.triangles(2, 1), ico.triangles(2, 2)));
  // The OBJ's materials are one per distinct colour, named by its bytes, assigned where the colour changes.
  const std::string obj = test::read_file(test::scratch_dir() / "faces.obj");
  EXPECT_TRUE(obj.starts_with("# written by arap\nmtllib faces.mtl\nv ")) << obj.substr(0, 80);
  EXPECT_NE(obj.find(fmt::format("usemtl colour_06fd3c\nf {} {} {}\n", ico.triangles(2, 0) + 1, ico.triangles(2, 1) + 1,
                                 ico.triangles(2, 2) + 1)),
            std::string::npos);
  const std::string mtl = test::read_file(test::scratch_dir() / "faces.mtl");
  EXPECT_NE(mtl.find("\nnewmtl colour_06fd3c\nKd 0.023529411764705882 0.9921568627450981 0.23529411764705882\n"),
            std::string::npos) << mtl;
  // Two triangles of one colour share a material, and a run of them one usemtl.
  Colours two_tone(ico.triangle_count(), 3);
  for (int f = 0; f < ico.triangle_count(); ++f) two_tone.row(f) = f < 30 ? bytes(255, 0, 0) : bytes(0, 0, 255);
  const auto tones = test::scratch_dir() / "two tones.obj";
  save_mesh(tones, ico, {}, two_tone);
  EXPECT_EQ(material_library_for(tones), test::scratch_dir() / "two_tones.mtl");
  EXPECT_EQ(test::read_file(test::scratch_dir() / "two_tones.mtl"),
            "# written by arap: the face colours of the mesh beside it\nnewmtl colour_ff0000\nKd 1 0 0\n"
            "newmtl colour_0000ff\nKd 0 0 1\n");
  const std::string toned = test::read_file(tones);
  EXPECT_NE(toned.find("mtllib two_tones.mtl\n"), std::string::npos);
  std::size_t uses = 0;
  for (std::size_t at = toned.find("usemtl"); at != std::string::npos; at = toned.find("usemtl", at + 1)) ++uses;
  EXPECT_EQ(uses, 2u);
  EXPECT_EQ(load_mesh(tones).face_colours, two_tone);
  // Without face colours an OBJ names no library, and none is written.
  const auto plain = test::scratch_dir() / "plain-faces.obj";
  save_mesh(plain, ico);
  EXPECT_EQ(test::read_file(plain).find("mtllib"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(material_library_for(plain)));
  // With vertex colours as well, both are kept.
  Colours vertex(ico.vertex_count(), 3);
  vertex.setConstant(0.2f);
  const auto both = test::scratch_dir() / "both.ply";
  save_mesh(both, ico, vertex, faces);
  const LoadedMesh back = load_mesh(both);
  EXPECT_EQ(back.colours.rows(), ico.vertex_count());
  EXPECT_EQ(back.face_colours, faces);
}

TEST(FaceColours, AColourCountOtherThanTheTriangleCountIsRefusedNamingTheFile) {
  const Mesh ico = make_icosphere(0);
  const Colours three = Colours::Zero(3, 3);
  const auto path = test::scratch_dir() / "wrong-faces.ply";
  try {
    save_mesh(path, ico, {}, three);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), fmt::format("{}: 3 face colours for {} triangles", path.string(), ico.triangle_count()));
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(FaceColours, APoseInAnotherFormatKeepsThemWhereItCanAndSaysWhereItCannot) {
  const LoadedMesh loaded = parse_mesh(square_off, MeshFormat::off, "square.off");
  const Positions pose = loaded.mesh.positions * 3.0;
  const auto ply = test::scratch_dir() / "square-pose.ply";
  EXPECT_EQ(save_pose(ply, loaded.mesh, pose, loaded.source.get()), PoseWritten::positions_and_triangles);
  EXPECT_EQ(load_mesh(ply).face_colours, loaded.face_colours);
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, loaded.source.get(), ply),
            " (positions, triangles and face colours: square.off's polygons of 4 or more corners are not in it; export as "
            ".off to keep them)");
  const auto obj = test::scratch_dir() / "square-pose.obj";
  EXPECT_EQ(save_pose(obj, loaded.mesh, pose, loaded.source.get()), PoseWritten::positions_and_triangles);
  const LoadedMesh back = load_mesh(obj);
  EXPECT_EQ(back.mesh.triangle_count(), 5);
  EXPECT_EQ(back.face_colours, loaded.face_colours);
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, loaded.source.get(), obj),
            " (positions, triangles and face colours as materials in square-pose.mtl: square.off's polygons of 4 or more "
            "corners are not in it; export as .off to keep them)");
}

TEST(FaceColours, SubdivisionGivesEachTriangleItsParentsColour) {
  const Mesh ico = make_icosphere(1);
  Colours faces(ico.triangle_count(), 3);
  for (int f = 0; f < ico.triangle_count(); ++f) faces.row(f) = bytes(f, 2 * f, 100);
  Colours fine_faces = faces;
  const Mesh fine = subdivide_midpoint(ico, nullptr, &fine_faces);
  ASSERT_EQ(fine_faces.rows(), fine.triangle_count());
  // A child holds one of its parent's corners, or (the middle one) none: each child's colour is the parent's
  // whose corners and edge midpoints it is made of, found by the child's centroid lying inside the parent.
  for (int c = 0; c < fine.triangle_count(); ++c) {
    const Eigen::RowVector3d centroid =
        (fine.positions.row(fine.triangles(c, 0)) + fine.positions.row(fine.triangles(c, 1)) + fine.positions.row(fine.triangles(c, 2))) / 3.0;
    int parent = -1;
    double best = 1e300;
    for (int f = 0; f < ico.triangle_count(); ++f) {
      const Eigen::RowVector3d mid =
          (ico.positions.row(ico.triangles(f, 0)) + ico.positions.row(ico.triangles(f, 1)) + ico.positions.row(ico.triangles(f, 2))) / 3.0;
      if ((mid - centroid).norm() < best) best = (mid - centroid).norm(), parent = f;
    }
    EXPECT_EQ(fine_faces.row(c), faces.row(parent)) << "child " << c;
  }
  Colours wrong = Colours::Zero(2, 3);
  subdivide_midpoint(ico, nullptr, &wrong);
  EXPECT_EQ(wrong.rows(), 2) << "colours of another mesh are left alone";
}

}  // namespace
}  // namespace arap
