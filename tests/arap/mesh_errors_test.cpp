// Every malformed input gets a clear error that names the file, the place and the problem.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <random>

#include "arap/mesh_io.h"
#include "test_support.h"

namespace arap {
namespace {

// Parses and returns the error message; fails the test if parsing succeeds.
std::string error_of(const std::string& bytes, MeshFormat format, const std::string& name) {
  try {
    parse_mesh(bytes, format, name);
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << name << " parsed without an error";
  return {};
}

#define EXPECT_ERROR(bytes, format, name, expected)                                           \
  do {                                                                                        \
    const std::string message = error_of(bytes, format, name);                                \
    EXPECT_NE(message.find(expected), std::string::npos) << "message: " << message;           \
    EXPECT_EQ(message.rfind(name, 0), 0u) << "message must start with the file: " << message; \
  } while (0)

const std::string quad_off_body = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";

TEST(MeshErrors, MissingFileDirectoryAndUnknownExtension) {
  try {
    load_mesh(test::scratch_dir() / "does-not-exist.off");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does-not-exist.off: cannot open: No such file or directory"), std::string::npos)
        << e.what();
  }
  std::filesystem::create_directories(test::scratch_dir() / "dir.obj");
  try {
    load_mesh(test::scratch_dir() / "dir.obj");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  try {
    load_mesh("mesh.xyz");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.xyz: unknown mesh format '.xyz'"), std::string::npos) << e.what();
  }
}

TEST(MeshErrors, EmptyFiles) {
  EXPECT_ERROR("", MeshFormat::obj, "e.obj", "e.obj: the file is empty");
  EXPECT_ERROR("", MeshFormat::off, "e.off", "e.off: the file is empty");
  EXPECT_ERROR("", MeshFormat::ply, "e.ply", "e.ply: the file is empty");
  EXPECT_ERROR("", MeshFormat::stl, "e.stl", "e.stl: the file is empty");
  EXPECT_ERROR("# only a comment\n\n", MeshFormat::obj, "c.obj", "c.obj: the file has no vertices");
  EXPECT_ERROR("\n\n", MeshFormat::off, "blank.off", "blank.off: the file is empty");
}

TEST(MeshErrors, BinaryGarbage) {
  std::mt19937 rng(3);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng());
  EXPECT_ERROR(garbage, MeshFormat::obj, "g.obj", "binary data");
  EXPECT_ERROR(garbage, MeshFormat::off, "g.off", "binary data");
  EXPECT_ERROR(garbage, MeshFormat::ply, "g.ply", "expected the magic 'ply'");
  EXPECT_ERROR(garbage, MeshFormat::stl, "g.stl", "binary STL announces");
  EXPECT_ERROR("ply\nformat ascii 1.0\n\x01\x02\nend_header\n", MeshFormat::ply, "h.ply", "binary data");
}

TEST(MeshErrors, Truncated) {
  EXPECT_ERROR("OFF\n4 2 0\n0 0 0\n1 0 0\n", MeshFormat::off, "t.off",
               "line 2: the header announces 4 vertices (at least 24 bytes) but only 12 bytes follow: the file is "
               "truncated or the count is wrong");
  const std::string padded = "0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n";
  EXPECT_ERROR("OFF\n4 2 0\n" + padded, MeshFormat::off, "t1.off",
               "line 4: unexpected end of file: the header announces 4 vertices, found 2");
  EXPECT_ERROR("OFF\n4 2 0\n" + padded + padded + "3 0 1 2\n", MeshFormat::off, "t2.off",
               "line 7: unexpected end of file: the header announces 2 faces, found 1");
  EXPECT_ERROR("OFF\n4 2 0\n" + padded + "1 0\n" + padded, MeshFormat::off, "t3.off",
               "line 5: expected coordinate z of vertex 2, found the end of the line");
  EXPECT_ERROR("ply\nformat ascii 1.0\nelement vertex 3\n", MeshFormat::ply, "t.ply", "no 'end_header'");
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  ply.append(3 * 12, '\0');
  ply += '\3';
  ply.append(8, '\0');  // two of the three indices
  EXPECT_ERROR(ply, MeshFormat::ply, "t4.ply", "unexpected end of file while reading item 2 of list 'vertex_indices' of face 0");
  std::string stl(84, '\0');
  stl[80] = 2;  // two triangles announced, none present
  EXPECT_ERROR(stl + std::string(50, '\0'), MeshFormat::stl, "t.stl",
               "binary STL announces 2 triangles (184 bytes) but the file has 134 bytes");
  EXPECT_ERROR("solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n", MeshFormat::stl, "t2.stl",
               "unexpected end of file: expected 'vertex'");
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1\n", MeshFormat::obj, "t.obj", "line 3: vertex 3 has 2 values");
}

TEST(MeshErrors, NonNumericFields) {
  EXPECT_ERROR("v 0 0 0\nv 1 abc 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj, "n.obj",
               "line 2: value 2 of vertex 2 'abc' is not a number");
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 3\n", MeshFormat::obj, "n2.obj",
               "line 4: vertex index of corner 2 'x' is not an integer");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1.5.2 0\n3 0 1 2\n", MeshFormat::off, "n.off",
               "line 5: coordinate y of vertex 2 '1.5.2' is not a number");
  EXPECT_ERROR("OFF\nthree 1 0\n", MeshFormat::off, "n2.off", "line 2: the vertex count 'three' is not an integer");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2.5\n", MeshFormat::off, "n3.off",
               "vertex index 2 of face 0 '2.5' is not an integer");
  EXPECT_ERROR(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 z\n",
      MeshFormat::ply, "n.ply", "line 8: property 'z' of vertex 0 'z' is not a number");
  EXPECT_ERROR("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 q\n", MeshFormat::stl, "n.stl",
               "line 4: coordinate z of a vertex 'q' is not a number");
  EXPECT_ERROR("hello world\n", MeshFormat::obj, "k.obj", "line 1: unknown statement 'hello'");
  EXPECT_ERROR("PFF\n", MeshFormat::off, "h.off", "line 1: expected the header 'OFF', found 'PFF'");
}

TEST(MeshErrors, NanAndInf) {
  EXPECT_ERROR("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", MeshFormat::obj, "nan.obj",
               "line 2: value 1 of vertex 2 is 'nan' (values must be finite)");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", MeshFormat::off, "inf.off",
               "line 4: coordinate z of vertex 1 is 'inf'");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 1e999\n0 1 0\n3 0 1 2\n", MeshFormat::off, "big.off", "'1e999' is out of range");
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float "
      "z\nend_header\n";
  const float v[3] = {0.0f, std::numeric_limits<float>::quiet_NaN(), 0.0f};
  ply.append(reinterpret_cast<const char*>(v), 12);
  EXPECT_ERROR(ply, MeshFormat::ply, "nan.ply", "byte 119: property 'y' of vertex 0 is nan");
  std::string stl(84, '\0');
  stl[80] = 1;
  float tri[12] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 0, std::numeric_limits<float>::infinity(), 0};
  stl.append(reinterpret_cast<const char*>(tri), 48);
  stl.append(2, '\0');
  EXPECT_ERROR(stl, MeshFormat::stl, "inf.stl", "coordinate y of corner 2 of triangle 0 is inf");
}

TEST(MeshErrors, IndexOutOfRange) {
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MeshFormat::obj, "r.obj",
               "line 4: vertex index 4 is out of range (the file has 3 vertices)");
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", MeshFormat::obj, "r2.obj",
               "relative vertex index -4 reaches before the first vertex");
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", MeshFormat::obj, "r3.obj", "vertex index 0 (OBJ indices start at 1");
  EXPECT_ERROR("OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 4\n", MeshFormat::off, "r.off",
               "line 8: face 1: vertex index 4 is out of range (the file has 4 vertices)");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", MeshFormat::off, "r2.off", "vertex index -1 is out of range");
  EXPECT_ERROR(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n",
      MeshFormat::ply, "r.ply", "line 13: face 0: vertex index 7 is out of range (the file has 3 vertices)");
}

TEST(MeshErrors, CountsThatDisagreeWithTheData) {
  EXPECT_ERROR("OFF\n4 1 0\n" + quad_off_body, MeshFormat::off, "c.off", "line 8: unexpected data after the last face");
  EXPECT_ERROR("OFF\n4 2 0\n0 0 0 7\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n", MeshFormat::off, "c2.off",
               "line 3: vertex 0 has 1 values after x y z; 'OFF' expects 0");
  EXPECT_ERROR("OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2\n3 0 2 3\n", MeshFormat::off, "c3.off",
               "line 7: expected vertex index 3 of face 0");
  EXPECT_ERROR(
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n5 5 5\n",
      MeshFormat::ply, "c.ply", "line 11: unexpected data after the last element");
  EXPECT_ERROR(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
      "0 0 0 0\n",
      MeshFormat::ply, "c2.ply", "line 8: vertex 0 has more values than its properties");
}

TEST(MeshErrors, AbsurdCountsFailFast) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_ERROR("OFF\n1000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off, "huge.off",
               "line 2: the header announces 1000000000 vertices (at least 6000000000 bytes) but only");
  EXPECT_ERROR("OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", MeshFormat::off, "huge2.off", "announces 1000000000 faces");
  EXPECT_ERROR("OFF\n99999999999 1 0\n", MeshFormat::off, "huge3.off", "vertices count 99999999999 is larger than arap supports");
  EXPECT_ERROR(
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0000",
      MeshFormat::ply, "huge.ply",
      "element 'vertex': the header announces 1000000000 'vertex' elements (at least 12000000000 bytes) but only 4 bytes follow");
  std::string stl(84, '\0');
  stl[83] = 0x3f;  // about 10^9 triangles
  stl += std::string(16, '\0');
  EXPECT_ERROR(stl, MeshFormat::stl, "huge.stl", "binary STL announces 1056964608 triangles");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 5.0) << "absurd counts must be rejected before reading or allocating";
}

TEST(MeshErrors, NoTriangles) {
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1 0\n", MeshFormat::obj, "nf.obj", "nf.obj: the file has no faces");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n", MeshFormat::off, "deg.off",
               "no triangles left: all 1 faces are degenerate");
  EXPECT_ERROR("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1 \n", MeshFormat::off, "two.off",
               "face 0 has 2 corners (a face needs at least 3)");
  EXPECT_ERROR("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", MeshFormat::obj, "two.obj", "face with 2 corners");
}

TEST(MeshErrors, DegenerateFacesAreDroppedAndCounted) {
  const LoadedMesh m =
      parse_mesh("OFF\n5 4 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n3 0 1 2\n3 0 2 3\n3 0 0 1\n3 0 1 4\n", MeshFormat::off, "d.off");
  EXPECT_EQ(m.mesh.triangle_count(), 2);
  EXPECT_EQ(m.report.degenerate_dropped, 2u);
  EXPECT_EQ(m.report.unreferenced_vertices, 1u);
  ASSERT_EQ(m.report.warnings.size(), 2u);
  EXPECT_EQ(m.report.warnings[0], "d.off: dropped 2 degenerate triangles (repeated index or zero area)");
  EXPECT_EQ(m.report.warnings[1], "d.off: 1 vertex is used by no triangle (kept)");
}

TEST(MeshErrors, UnsupportedVariantsAreNamed) {
  EXPECT_ERROR("OFF BINARY\n", MeshFormat::off, "b.off", "binary OFF is not supported");
  EXPECT_ERROR("4OFF\n", MeshFormat::off, "h.off", "'4OFF' (homogeneous or n-dimensional OFF) is not supported");
  EXPECT_ERROR("ply\nformat binary_middle_endian 1.0\nend_header\n", MeshFormat::ply, "f.ply",
               "unknown format 'binary_middle_endian'");
  EXPECT_ERROR("ply\nformat ascii 1.0\nelement face 0\nend_header\n", MeshFormat::ply, "nv.ply", "declares no 'vertex' element");
  EXPECT_ERROR("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n0 0\n", MeshFormat::ply,
               "nz.ply", "the vertex element has no 'z' property");
  EXPECT_ERROR("ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n", MeshFormat::ply, "q.ply",
               "line 4: unknown property type 'quaternion'");
}

}  // namespace
}  // namespace arap
