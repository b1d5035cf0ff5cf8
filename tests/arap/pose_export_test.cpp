// A pose written into a copy of its source file (save_pose): only the vertices move. Every pose here is a
// rigid motion of each component, whose fitted rotation is that motion's, so each normal's expected value
// is a closed form.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <algorithm>
#include <bit>
#include <cstring>
#include <sstream>

#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/rotation.h"
#include "test_support.h"

namespace arap {
namespace {

using test::read_file;
using test::write_file;

const Eigen::Matrix3d turn_a = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
const Eigen::Matrix3d turn_b = Eigen::AngleAxisd(-1.1, Eigen::Vector3d(-2, 1, 0.5).normalized()).toRotationMatrix();

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::vector<std::string> tokens_of(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

Eigen::Vector3d vector_of(const std::vector<std::string>& t, std::size_t first) {
  return {std::stod(t[first]), std::stod(t[first + 1]), std::stod(t[first + 2])};
}

// A unit cube of quads (vertices 1-8, its faces' normals 1-6) with texture coordinates, groups and
// materials, and a triangle apart (vertices 9-11) whose corner shares the cube's first normal; normal 7
// is used by no face. Vertex 2 has a w, vertex 3 a colour; vertex 12 is used by no face.
std::string textured_obj() {
  return R"(# a cube and a triangle
mtllib two.mtl
o cube
v 0 0 0
v 1 0 0 1.0
v 1 1 0 0.25 0.5 0.75
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 1 0 0
vn 0 1 0
vn -1 0 0
vn 0.5 0.5 0.5
vp 0.5
g cube
usemtl red
s 1
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 2/1/4 3/2/4 7/3/4 6/4/4
usemtl blue
f 3/1/5 4/2/5 8/3/5 7/4/5
f -8/1/6 -4/2/6 -1/3/6 -5/4/6
l 1 7
o apart
v 3 0 0
v 4 0 0
v 3 1 0
v 9 9 9
g apart
f 9//-7 10//2 11//2
)";
}

// What the file holds beyond positions and faces, counted by what it is (the written file lacks it).
std::vector<std::pair<std::string, std::size_t>> extras_of(const LoadedMesh& m) {
  std::vector<std::pair<std::string, std::size_t>> out;
  for (const FileExtra& e : m.report.extras) out.emplace_back(e.what, e.count);
  EXPECT_TRUE(m.source == nullptr || m.source->extras.size() == out.size()) << "the source keeps them for the export's message";
  return out;
}

// The cube turned by turn_a and moved, the triangle only moved, the unused vertex turned by turn_b.
Positions rigid_pose(const Mesh& m) {
  Positions p(m.vertex_count(), 3);
  for (int v = 0; v < m.vertex_count(); ++v) {
    const Eigen::Vector3d x = m.positions.row(v).transpose();
    const Eigen::Vector3d y = v < 8 ? Eigen::Vector3d(turn_a * x + Eigen::Vector3d(0.1, -2, 5))
                              : v < 11 ? Eigen::Vector3d(x + Eigen::Vector3d(1.0 / 3, 0, 0))
                                       : Eigen::Vector3d(turn_b * x);
    p.row(v) = y.transpose();
  }
  return p;
}

TEST(PoseExport, ObjKeepsEverythingButTheVerticesAndTurnsTheNormals) {
  const std::string source = textured_obj();
  const LoadedMesh loaded = parse_mesh(source, MeshFormat::obj, (test::scratch_dir() / "two.obj").string());
  ASSERT_NE(loaded.source, nullptr);
  ASSERT_EQ(loaded.mesh.vertex_count(), 12);
  const Positions pose = rigid_pose(loaded.mesh);
  const auto path = test::scratch_dir() / "posed-two.obj";
  EXPECT_EQ(save_pose(path, loaded.mesh, pose, loaded.source.get()), PoseWritten::into_source);

  const std::vector<std::string> before = lines_of(source), after = lines_of(read_file(path));
  ASSERT_EQ(after.size(), before.size());
  int v = 0, n = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    const std::vector<std::string> was = tokens_of(before[i]), is = tokens_of(after[i]);
    if (was.empty() || (was[0] != "v" && was[0] != "vn")) {
      EXPECT_EQ(after[i], before[i]) << "line " << i + 1 << " is kept byte for byte";
      continue;
    }
    ASSERT_EQ(is.size(), was.size()) << "line " << i + 1;
    for (std::size_t k = 4; k < was.size(); ++k) EXPECT_EQ(is[k], was[k]) << "line " << i + 1 << ": w and colours kept";
    const Eigen::Vector3d value = vector_of(is, 1);
    if (was[0] == "v") {
      EXPECT_EQ(value, pose.row(v).transpose()) << "vertex " << v + 1 << " exactly";
      ++v;
      continue;
    }
    const Eigen::Vector3d rest = vector_of(was, 1);
    Eigen::Vector3d expected = turn_a * rest;  // normals 2-6: only the cube's corners use them
    if (n == 0) expected = (4 * turn_a * rest + rest).normalized();  // 4 cube corners and the triangle's
    if (n == 1) expected = (4 * turn_a * rest + 2 * rest).normalized();
    if (n == 6) expected = rest;  // no face uses it
    EXPECT_LT((value - expected).norm(), 1e-12) << "normal " << n + 1 << ": " << value.transpose();
    ++n;
  }
  EXPECT_EQ(v, 12);
  EXPECT_EQ(n, 7);
  const LoadedMesh back = load_mesh(path);
  EXPECT_TRUE((back.mesh.positions.array() == pose.array()).all());
  EXPECT_TRUE((back.mesh.triangles.array() == loaded.mesh.triangles.array()).all());
}

// Geomview's order on a vertex line: x y z, the normal (N), the colour (C), the texture coordinates (ST).
TEST(PoseExport, OffKeepsColoursTextureAndCommentsAndTurnsTheNormals) {
  const Mesh ico = make_icosphere(1);
  std::string source = "STCNOFF # the icosphere\n" + std::to_string(ico.vertex_count()) + " " +
                       std::to_string(ico.triangle_count()) + " 0\n";
  for (int v = 0; v < ico.vertex_count(); ++v)
    source += fmt::format("{} {} {}   {} {} {} 0.1 0.2 0.3 1 {} 0.5 # vertex {}\n", ico.positions(v, 0), ico.positions(v, 1),
                          ico.positions(v, 2), ico.positions(v, 0), ico.positions(v, 1), ico.positions(v, 2), v * 0.01, v);
  for (int f = 0; f < ico.triangle_count(); ++f)
    source += fmt::format("3 {} {} {} 255 0 0\n", ico.triangles(f, 0), ico.triangles(f, 1), ico.triangles(f, 2));
  const LoadedMesh loaded = parse_mesh(source, MeshFormat::off, "ico.off");
  const auto nv = static_cast<std::size_t>(ico.vertex_count()), nf = static_cast<std::size_t>(ico.triangle_count());
  EXPECT_EQ(extras_of(loaded), (std::vector<std::pair<std::string, std::size_t>>{{"normals", nv}, {"texture coordinates", nv}}));
  ASSERT_EQ(loaded.face_colours.rows(), static_cast<Eigen::Index>(nf));  // read, so not listed
  EXPECT_EQ(loaded.face_colours.row(9), Eigen::RowVector3f(1, 0, 0));
  // The colour is read from between the normal and the texture coordinates.
  ASSERT_EQ(loaded.colours.rows(), ico.vertex_count());
  EXPECT_EQ(loaded.colours.row(7), Eigen::RowVector3f(0.1f, 0.2f, 0.3f));
  EXPECT_TRUE(extras_of(parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off, "bare.off")).empty());
  Positions pose = ico.positions * turn_b.transpose();
  pose.col(1).array() += 7.0;
  const auto path = test::scratch_dir() / "posed-ico.off";
  EXPECT_EQ(save_pose(path, loaded.mesh, pose, loaded.source.get()), PoseWritten::into_source);

  const std::vector<std::string> before = lines_of(source), after = lines_of(read_file(path));
  ASSERT_EQ(after.size(), before.size());
  EXPECT_EQ(after[0], before[0]);
  EXPECT_EQ(after[1], before[1]);
  for (int v = 0; v < ico.vertex_count(); ++v) {
    const std::string& line = after[static_cast<std::size_t>(v) + 2];
    const std::vector<std::string> was = tokens_of(before[static_cast<std::size_t>(v) + 2]), is = tokens_of(line);
    ASSERT_EQ(is.size(), was.size());
    EXPECT_EQ(vector_of(is, 0), pose.row(v).transpose()) << "vertex " << v;
    EXPECT_LT((vector_of(is, 3) - turn_b * vector_of(was, 3)).norm(), 1e-12) << "vertex " << v << "'s normal";
    for (std::size_t k = 6; k < was.size(); ++k) EXPECT_EQ(is[k], was[k]) << "vertex " << v << ": colour, texture, comment";
  }
  for (std::size_t i = 2 + static_cast<std::size_t>(ico.vertex_count()); i < before.size(); ++i) EXPECT_EQ(after[i], before[i]);
}

// A PLY whose vertex element holds its normal before x y z, a double z, a colour and a list, after
// another element: each record is written in the file's own encoding and types.
constexpr std::size_t ply_vertex_bytes = 3 * 4 + 2 * 4 + 8 + 1 + 1 + 2 * 4, ply_material_bytes = 5;

std::string layout_ply(const std::string& encoding, const Mesh& m, const Positions& xyz, const Positions& normals) {
  std::string out = "ply\nformat " + encoding + " 1.0\ncomment for the test\nelement material 2\nproperty uchar shade\n"
                    "property float shine\nelement vertex " + std::to_string(m.vertex_count()) +
                    "\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float x\nproperty float y\n"
                    "property double z\nproperty uchar red\nproperty list uchar int ids\nelement face " +
                    std::to_string(m.triangle_count()) + "\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
                    "end_header\n";
  const bool ascii = encoding == "ascii", swap = encoding == "binary_big_endian";
  const auto put = [&](auto x) {
    if (ascii) {
      out += fmt::format("{} ", x);
      return;
    }
    char b[sizeof x];
    std::memcpy(b, &x, sizeof x);
    if (swap) std::reverse(b, b + sizeof x);
    out.append(b, sizeof x);
  };
  const auto end = [&] {
    if (ascii) out.back() = '\n';
  };
  const auto put_uchar = [&](int x) {
    if (ascii) put(x);
    else put(static_cast<std::uint8_t>(x));
  };
  for (int i = 0; i < 2; ++i) put_uchar(i), put(0.25f * static_cast<float>(i)), end();
  for (int v = 0; v < m.vertex_count(); ++v) {
    const auto put_float = [&](double x) {  // a text number keeps the double (encode_value)
      if (ascii) put(x);
      else put(static_cast<float>(x));
    };
    for (int k = 0; k < 3; ++k) put_float(normals(v, k));
    put_float(xyz(v, 0)), put_float(xyz(v, 1)), put(xyz(v, 2));
    put_uchar(v % 200), put_uchar(2), put(static_cast<std::int32_t>(v)), put(static_cast<std::int32_t>(-v));
    end();
  }
  for (int f = 0; f < m.triangle_count(); ++f) {
    put_uchar(3);
    for (int k = 0; k < 3; ++k) put(static_cast<std::int32_t>(m.triangles(f, k)));
    put_uchar(f % 7);
    end();
  }
  return out;
}

class PlyPoseExport : public ::testing::TestWithParam<const char*> {};

TEST_P(PlyPoseExport, WritesEachRecordInTheFileOwnTypes) {
  const std::string encoding = GetParam();
  Mesh ico = make_icosphere(2);
  const Positions normals = ico.positions;  // unit, radial
  ico.positions *= 3.0;
  const std::string source = layout_ply(encoding, ico, ico.positions, normals);
  const LoadedMesh loaded = parse_mesh(source, MeshFormat::ply, "ico.ply");
  const auto nv = static_cast<std::size_t>(ico.vertex_count()), nf = static_cast<std::size_t>(ico.triangle_count());
  EXPECT_EQ(extras_of(loaded), (std::vector<std::pair<std::string, std::size_t>>{{"element 'material'", 2},
                                                                                 {"normals", nv},
                                                                                 {"vertex colours", nv},
                                                                                 {"vertex property 'ids'", nv},
                                                                                 {"face property 'flags'", nf}}));
  Positions pose = loaded.mesh.positions * turn_a.transpose();
  pose.col(0).array() -= 2.5;
  const auto path = test::scratch_dir() / ("posed-" + encoding + ".ply");
  EXPECT_EQ(save_pose(path, loaded.mesh, pose, loaded.source.get()), PoseWritten::into_source);
  const std::string written = read_file(path);

  // x and y are floats in this file, z a double; an ASCII number keeps the double.
  const bool ascii = encoding == "ascii";
  const LoadedMesh back = parse_mesh(written, MeshFormat::ply, "back.ply");
  for (int v = 0; v < pose.rows(); ++v) {
    for (int k = 0; k < 2; ++k)
      EXPECT_EQ(back.mesh.positions(v, k), ascii ? pose(v, k) : static_cast<double>(static_cast<float>(pose(v, k)))) << v;
    EXPECT_EQ(back.mesh.positions(v, 2), pose(v, 2)) << v;
  }
  // The whole file: the same layout with the pose and the turned normals, which may differ from the
  // closed form in their last bits.
  const Positions turned = normals * turn_a.transpose();
  const std::string expected = layout_ply(encoding, ico, pose, turned);
  const std::size_t body = expected.find("end_header\n") + 11;
  ASSERT_EQ(written.substr(0, body), source.substr(0, body)) << "the header as it was";
  if (encoding != "ascii") {
    ASSERT_EQ(written.size(), expected.size());
    const bool swap = encoding == "binary_big_endian";
    const std::size_t vertices = body + 2 * ply_material_bytes;
    for (std::size_t i = body; i < written.size(); ++i) {
      const bool normal = i >= vertices && i < vertices + ply_vertex_bytes * static_cast<std::size_t>(pose.rows()) &&
                          (i - vertices) % ply_vertex_bytes < 12;
      if (!normal) {
        ASSERT_EQ(written[i], expected[i]) << "byte " << i;
        continue;
      }
      if ((i - vertices) % ply_vertex_bytes % 4 != 0) continue;
      char b[4];
      std::memcpy(b, written.data() + i, 4);
      if (swap) std::reverse(b, b + 4);
      const std::size_t v = (i - vertices) / ply_vertex_bytes, k = (i - vertices) % ply_vertex_bytes / 4;
      EXPECT_NEAR(std::bit_cast<float>(b), turned(static_cast<int>(v), static_cast<int>(k)), 1e-6) << "vertex " << v;
    }
  } else {
    const std::vector<std::string> is = lines_of(written), want = lines_of(expected);
    ASSERT_EQ(is.size(), want.size());
    const std::size_t first_vertex = lines_of(expected.substr(0, body)).size() + 2;
    for (std::size_t i = 0; i < is.size(); ++i) {
      const std::vector<std::string> a = tokens_of(is[i]), b = tokens_of(want[i]);
      ASSERT_EQ(a.size(), b.size()) << "line " << i + 1;
      const bool vertex_line = i >= first_vertex && i < first_vertex + static_cast<std::size_t>(pose.rows());
      for (std::size_t k = 0; k < a.size(); ++k) {
        if (vertex_line && k < 3) EXPECT_NEAR(std::stod(a[k]), std::stod(b[k]), 1e-6) << "line " << i + 1;
        else EXPECT_EQ(a[k], b[k]) << "line " << i + 1 << " token " << k;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlyPoseExport, ::testing::Values("ascii", "binary_little_endian", "binary_big_endian"));

// Written to another folder, the copy still finds its materials: a relative library path is rewritten to
// reach the same file from there; an absolute one, and the copy in the source's own folder, keep theirs.
TEST(PoseExport, AnObjWrittenElsewhereStillFindsItsMaterialLibrary) {
  const std::filesystem::path models = test::scratch_dir() / "models";
  std::filesystem::create_directories(models / "textures");
  const std::string source = "mtllib two.mtl textures/more.mtl /opt/shared.mtl\n" + textured_obj();
  const auto path = write_file("models/two.obj", source);
  const LoadedMesh loaded = load_mesh(path);
  const Positions pose = rigid_pose(loaded.mesh);
  const auto first_line = [](const std::filesystem::path& p) { return lines_of(read_file(p)).front(); };
  const auto deeper = test::scratch_dir() / "out/deeper";
  std::filesystem::create_directories(deeper);
  save_pose(deeper / "posed.obj", loaded.mesh, pose, loaded.source.get());
  EXPECT_EQ(first_line(deeper / "posed.obj"), "mtllib ../../models/two.mtl ../../models/textures/more.mtl /opt/shared.mtl");
  save_pose(models / "posed.obj", loaded.mesh, pose, loaded.source.get());
  EXPECT_EQ(first_line(models / "posed.obj"), "mtllib two.mtl textures/more.mtl /opt/shared.mtl");
  save_pose(models / "textures/posed.obj", loaded.mesh, pose, loaded.source.get());
  EXPECT_EQ(first_line(models / "textures/posed.obj"), "mtllib ../two.mtl more.mtl /opt/shared.mtl");
}

TEST(PoseExport, AnotherFormatOrNoSourceWritesPositionsAndTriangles) {
  const LoadedMesh loaded = parse_mesh(textured_obj(), MeshFormat::obj, "two.obj");
  const std::vector<std::pair<std::string, std::size_t>> extras = {
      {"material libraries", 1}, {"objects", 2},     {"texture coordinates", 4},
      {"normals", 7},            {"parameter-space vertices", 1}, {"groups", 2}, {"material assignments", 2},
      {"smoothing groups", 1},   {"lines", 1},       {"polygons of 4 or more corners", 6}};
  EXPECT_EQ(extras_of(loaded), extras);
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, loaded.source.get(), "x.ply"),
            " (positions, triangles and vertex colours: two.obj's material libraries, objects, texture coordinates, normals, "
            "parameter-space vertices, groups, material assignments, smoothing groups, lines and polygons of 4 or more "
            "corners are not in it; export as .obj to keep them)");
  EXPECT_EQ(pose_written_note(PoseWritten::into_source, loaded.source.get(), "x.obj"), ": two.obj with the vertices moved");
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, nullptr, "x.ply"), " (positions and triangles)");
  const LoadedMesh plain = parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj, "plain.obj");
  EXPECT_TRUE(plain.report.extras.empty());
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, plain.source.get(), "x.off"), " (positions and triangles)");
  // One thing lost is named in the singular, one kind of thing in the plural.
  constexpr std::string_view ply_header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                 "{}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 {}\n1 0 0 {}\n"
                                 "0 1 0 {}\n3 0 1 2\n";
  const LoadedMesh one = parse_mesh(fmt::format(ply_header, "property float quality\n", 1, 2, 3), MeshFormat::ply, "one.ply");
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, one.source.get(), "x.off"),
            " (positions and triangles: one.ply's vertex property 'quality' is not in it; export as .ply to keep them)");
  const LoadedMesh kind = parse_mesh(fmt::format(ply_header, "property float nx\nproperty float ny\nproperty float nz\n",
                                                 "0 0 1", "0 0 1", "0 0 1"), MeshFormat::ply, "kind.ply");
  EXPECT_EQ(pose_written_note(PoseWritten::positions_and_triangles, kind.source.get(), "x.off"),
            " (positions and triangles: kind.ply's normals are not in it; export as .ply to keep them)");
  const Positions pose = rigid_pose(loaded.mesh);
  for (const char* ext : {".ply", ".off"}) {
    const auto path = test::scratch_dir() / (std::string("other") + ext);
    EXPECT_EQ(save_pose(path, loaded.mesh, pose, loaded.source.get()), PoseWritten::positions_and_triangles) << ext;
    const LoadedMesh back = load_mesh(path);
    EXPECT_TRUE((back.mesh.positions.array() == pose.array()).all()) << ext;
  }
  const auto path = test::scratch_dir() / "none.obj";
  EXPECT_EQ(save_pose(path, loaded.mesh, pose, nullptr), PoseWritten::positions_and_triangles);
  EXPECT_EQ(read_file(path).find("vt"), std::string::npos);
}

// The editor's one path field may still hold the open mesh's name: a pose written over its own source
// would replace the rest shape, so it is refused and the file stays.
TEST(PoseExport, APoseIsNotWrittenOverItsOwnSource) {
  const auto path = write_file("own.obj", textured_obj());
  const LoadedMesh loaded = load_mesh(path);
  for (const std::filesystem::path& same : {path, path.parent_path() / "." / "own.obj"}) {
    try {
      save_pose(same, loaded.mesh, rigid_pose(loaded.mesh), loaded.source.get());
      FAIL() << same;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("is the mesh being posed"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(read_file(path), textured_obj());
}

TEST(PoseExport, StlKeepsNoSource) {
  const std::string stl = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
  EXPECT_EQ(parse_mesh(stl, MeshFormat::stl, "t.stl").source, nullptr) << "its corners were welded: no vertex order to keep";
}

TEST(PoseExport, APoseOfAnotherMeshIsRefusedByName) {
  const LoadedMesh loaded = parse_mesh(textured_obj(), MeshFormat::obj, "two.obj");
  const LoadedMesh other = parse_mesh(read_file(test::source_dir() / "assets/bar.obj"), MeshFormat::obj, "bar.obj");
  const auto path = test::scratch_dir() / "wrong.obj";
  try {
    save_pose(path, loaded.mesh, other.mesh.positions, loaded.source.get());
    FAIL() << "a pose with another vertex count";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the pose has " + std::to_string(other.mesh.vertex_count()) + " vertices, the mesh 12"),
              std::string::npos)
        << e.what();
  }
  try {
    save_pose(path, other.mesh, other.mesh.positions, loaded.source.get());
    FAIL() << "a source that is not the mesh's file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("two.obj: the file holds 12 vertices"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path)) << "nothing written";
}

TEST(VertexRotations, ARigidMotionGivesItsRotationAndAnUnusedVertexTheIdentity) {
  const LoadedMesh loaded = parse_mesh(textured_obj(), MeshFormat::obj, "two.obj");
  const std::vector<Eigen::Matrix3d> r = vertex_rotations(loaded.mesh, rigid_pose(loaded.mesh));
  ASSERT_EQ(r.size(), 12u);
  for (int v = 0; v < 8; ++v) EXPECT_LT((r[v] - turn_a).norm(), 1e-12) << v;
  for (int v = 8; v < 12; ++v) EXPECT_LT((r[v] - Eigen::Matrix3d::Identity()).norm(), 1e-12) << v;
}

}  // namespace
}  // namespace arap
