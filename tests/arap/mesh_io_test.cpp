// Round trips for every format and the features each reader must accept.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <random>

#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "test_support.h"

namespace arap {
namespace {

using test::write_file;

// An icosphere with coordinates that need all 17 significant digits, plus tiny and huge magnitudes.
Mesh awkward_mesh() {
  Mesh m = make_icosphere(2);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-1e-3, 1e-3);
  for (int v = 0; v < m.vertex_count(); ++v)
    for (int k = 0; k < 3; ++k) m.positions(v, k) += jitter(rng);
  m.positions(0, 0) = 1e-300;
  m.positions(1, 1) = -123456789.123456789;
  m.positions(2, 2) = 0.1 + 0.2;
  return m;
}

void expect_same(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.vertex_count(), b.vertex_count());
  ASSERT_EQ(a.triangle_count(), b.triangle_count());
  for (int v = 0; v < a.vertex_count(); ++v)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(a.positions(v, k)), std::bit_cast<std::uint64_t>(b.positions(v, k)))
          << "vertex " << v;
  EXPECT_TRUE((a.triangles.array() == b.triangles.array()).all());
}

class RoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(RoundTrip, CoordinatesAndTrianglesAreExact) {
  const Mesh mesh = awkward_mesh();
  const auto path = test::scratch_dir() / (std::string("round.") + GetParam());
  save_mesh(path, mesh);
  const LoadedMesh back = load_mesh(path);
  expect_same(mesh, back.mesh);
  EXPECT_EQ(back.report.degenerate_dropped, 0u);
  EXPECT_TRUE(back.report.warnings.empty());
  // The write is atomic: no temporary file is left beside the target.
  for (const auto& entry : std::filesystem::directory_iterator(test::scratch_dir()))
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip, ::testing::Values("obj", "off", "ply", "OBJ"));

TEST(MeshIo, SaveReplacesAnExistingFile) {
  const auto path = write_file("replace.off", "old contents");
  save_mesh(path, make_grid(2));
  EXPECT_EQ(load_mesh(path).mesh.vertex_count(), 9);
}

TEST(MeshIo, WritingStlIsRefusedClearly) {
  try {
    save_mesh(test::scratch_dir() / "x.stl", make_grid(2));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("writing STL is not supported"), std::string::npos) << e.what();
  }
}

TEST(MeshIo, ObjPolygonsNegativeIndicesColoursAndCorners) {
  const LoadedMesh m = parse_mesh(
      "# a quad and a triangle\n"
      "mtllib x.mtl\no thing\n"
      "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 1\nv 0 1 0 1 1 1\n"
      "vt 0 0\nvn 0 0 1\n"
      "g quad\nusemtl red\ns off\n"
      "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
      "v 0.5 0.5 1\n"
      "g tri\nf -5//1 -4//1 -1//1\n",
      MeshFormat::obj, "features.obj");
  ASSERT_EQ(m.mesh.vertex_count(), 5);
  ASSERT_EQ(m.mesh.triangle_count(), 3);
  EXPECT_EQ(m.report.faces_read, 2u);
  // Fan triangulation of 0 1 2 3, then the negative indices -5 -4 -1 -> 0 1 4.
  EXPECT_EQ(m.mesh.triangles.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(m.mesh.triangles.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_EQ(m.mesh.triangles.row(2), Eigen::RowVector3i(0, 1, 4));
  EXPECT_EQ(m.mesh.positions(4, 2), 1.0);
}

TEST(MeshIo, ObjKeepsFileVertexOrderAndUnreferencedVertices) {
  const LoadedMesh m = parse_mesh("v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 2 3 4\n", MeshFormat::obj, "order.obj");
  EXPECT_EQ(m.mesh.positions(0, 0), 9.0);
  EXPECT_EQ(m.mesh.triangles.row(0), Eigen::RowVector3i(1, 2, 3));
  EXPECT_EQ(m.report.unreferenced_vertices, 1u);
  ASSERT_EQ(m.report.warnings.size(), 1u);
  EXPECT_NE(m.report.warnings[0].find("order.obj: 1 vertex is used by no triangle"), std::string::npos) << m.report.warnings[0];
}

TEST(MeshIo, OffVariantsCommentsAndCountPlacement) {
  const std::string body = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  const LoadedMesh a = parse_mesh("OFF\n# comment\n\n4 1 0\n" + body, MeshFormat::off, "a.off");
  const LoadedMesh b = parse_mesh("OFF 4 1 0\n" + body, MeshFormat::off, "b.off");
  EXPECT_EQ(a.mesh.triangle_count(), 2);
  EXPECT_EQ(b.mesh.triangle_count(), 2);
  const LoadedMesh c =
      parse_mesh("COFF\n4 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n3 0 1 2 1 0 0\n",
                 MeshFormat::off, "c.off");
  EXPECT_EQ(c.mesh.triangle_count(), 1);
  EXPECT_EQ(c.report.unreferenced_vertices, 1u);
  const LoadedMesh n =
      parse_mesh("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2 # trailing\n", MeshFormat::off, "n.off");
  EXPECT_EQ(n.mesh.triangle_count(), 1);
  EXPECT_EQ(n.mesh.positions(1, 0), 1.0);
}

// A PLY writer of the test's own, so the reader is checked against files it did not write.
std::string ply_file(const std::string& format, const std::string& coord, const std::string& count_type,
                     const std::string& index_type, bool extras) {
  const Mesh m = make_icosphere(1);
  std::string h = "ply\nformat " + format + " 1.0\ncomment test\nelement vertex " + std::to_string(m.vertex_count()) +
                  "\nproperty " + coord + " x\nproperty " + coord + " y\n" + (extras ? "property uchar red\n" : "") +
                  "property " + coord + " z\nelement face " + std::to_string(m.triangle_count()) + "\nproperty list " +
                  count_type + " " + index_type + " vertex_indices\n" + (extras ? "property float quality\n" : "") +
                  (extras ? "element edge 1\nproperty int vertex1\nproperty int vertex2\n" : "") + "end_header\n";
  const bool big = format == "binary_big_endian";
  auto put = [&](auto value) {
    char b[sizeof value];
    std::memcpy(b, &value, sizeof value);
    if (big) std::reverse(b, b + sizeof value);
    h.append(b, sizeof value);
  };
  auto scalar = [&](const std::string& type, double v) {
    if (type == "float") put(static_cast<float>(v));
    else if (type == "double") put(v);
    else if (type == "uchar") put(static_cast<unsigned char>(v));
    else if (type == "ushort") put(static_cast<unsigned short>(v));
    else if (type == "int") put(static_cast<int>(v));
    else if (type == "uint") put(static_cast<unsigned>(v));
  };
  for (int v = 0; v < m.vertex_count(); ++v) {
    for (int k = 0; k < 3; ++k) {
      if (format == "ascii") h += std::to_string(static_cast<float>(m.positions(v, k))) + " ";
      else scalar(coord, static_cast<float>(m.positions(v, k)));
      if (k == 1 && extras) {
        if (format == "ascii") h += "7 ";
        else scalar("uchar", 7);
      }
    }
    if (format == "ascii") h += "\n";
  }
  for (int f = 0; f < m.triangle_count(); ++f) {
    if (format == "ascii") {
      h += "3 " + std::to_string(m.triangles(f, 0)) + " " + std::to_string(m.triangles(f, 1)) + " " +
           std::to_string(m.triangles(f, 2)) + (extras ? " 0.5" : "") + "\n";
      continue;
    }
    scalar(count_type, 3);
    for (int k = 0; k < 3; ++k) scalar(index_type, m.triangles(f, k));
    if (extras) put(0.5f);
  }
  if (extras) {
    if (format == "ascii") h += "0 1\n";
    else {
      put(0);
      put(1);
    }
  }
  return h;
}

struct PlyCase {
  const char* format;
  const char* coord;
  const char* count_type;
  const char* index_type;
  bool extras;
  friend std::ostream& operator<<(std::ostream& os, const PlyCase& c) {
    return os << c.format << " " << c.coord << " " << c.count_type << " " << c.index_type << (c.extras ? " +extras" : "");
  }
};

class PlyVariants : public ::testing::TestWithParam<PlyCase> {};

TEST_P(PlyVariants, ReadsTheIcosphere) {
  const PlyCase c = GetParam();
  const LoadedMesh m =
      parse_mesh(ply_file(c.format, c.coord, c.count_type, c.index_type, c.extras), MeshFormat::ply, "variant.ply");
  const Mesh ref = make_icosphere(1);
  ASSERT_EQ(m.mesh.vertex_count(), ref.vertex_count());
  ASSERT_EQ(m.mesh.triangle_count(), ref.triangle_count());
  EXPECT_TRUE((m.mesh.triangles.array() == ref.triangles.array()).all());
  EXPECT_LT((m.mesh.positions - ref.positions).cwiseAbs().maxCoeff(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Encodings, PlyVariants,
                         ::testing::Values(PlyCase{"ascii", "float", "uchar", "int", false},
                                           PlyCase{"ascii", "double", "uchar", "int", true},
                                           PlyCase{"binary_little_endian", "float", "uchar", "int", false},
                                           PlyCase{"binary_little_endian", "double", "int", "uint", true},
                                           PlyCase{"binary_big_endian", "float", "uchar", "ushort", false},
                                           PlyCase{"binary_big_endian", "double", "ushort", "int", true}));

// Binary and ASCII STL written here; the reader must weld the corners back into the icosphere's vertices.
std::string binary_stl(const Mesh& m) {
  std::string s(80, ' ');
  const auto n = static_cast<std::uint32_t>(m.triangle_count());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (int f = 0; f < m.triangle_count(); ++f) {
    const float normal[3] = {0, 0, 0};
    s.append(reinterpret_cast<const char*>(normal), 12);
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) {
        const float x = static_cast<float>(m.positions(m.triangles(f, k), c));
        s.append(reinterpret_cast<const char*>(&x), 4);
      }
    s.append(2, '\0');
  }
  return s;
}

std::string ascii_stl(const Mesh& m) {
  std::string s = "solid ico\n";
  for (int f = 0; f < m.triangle_count(); ++f) {
    s += "  facet normal 0 0 1\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      char line[128];
      std::snprintf(line, sizeof line, "      vertex %.9g %.9g %.9g\n", static_cast<float>(m.positions(m.triangles(f, k), 0)),
                    static_cast<float>(m.positions(m.triangles(f, k), 1)), static_cast<float>(m.positions(m.triangles(f, k), 2)));
      s += line;
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid ico\n";
}

void expect_welded_icosphere(const LoadedMesh& m) {
  const Mesh ref = make_icosphere(1);
  EXPECT_EQ(m.mesh.vertex_count(), ref.vertex_count());
  EXPECT_EQ(m.mesh.triangle_count(), ref.triangle_count());
  EXPECT_EQ(m.report.welded_vertices, static_cast<std::size_t>(3 * ref.triangle_count() - ref.vertex_count()));
  // Welding numbers vertices in order of first use; each triangle's corners must match the reference's.
  for (int f = 0; f < ref.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_LT((m.mesh.positions.row(m.mesh.triangles(f, k)) - ref.positions.row(ref.triangles(f, k))).norm(), 1e-6);
}

TEST(MeshIo, BinaryStlIsWelded) { expect_welded_icosphere(parse_mesh(binary_stl(make_icosphere(1)), MeshFormat::stl, "b.stl")); }
TEST(MeshIo, AsciiStlIsWelded) { expect_welded_icosphere(parse_mesh(ascii_stl(make_icosphere(1)), MeshFormat::stl, "a.stl")); }

TEST(MeshIo, BinaryStlWhoseHeaderSaysSolidIsStillBinary) {
  std::string s = binary_stl(make_icosphere(1));
  s.replace(0, 5, "solid");
  expect_welded_icosphere(parse_mesh(s, MeshFormat::stl, "solid.stl"));
}

TEST(MeshIo, ConvertBetweenEveryFormat) {
  const auto stl = write_file("in.stl", binary_stl(make_icosphere(1)));
  const LoadedMesh from_stl = load_mesh(stl);
  for (const char* ext : {"obj", "off", "ply"}) {
    const auto path = test::scratch_dir() / (std::string("from_stl.") + ext);
    save_mesh(path, from_stl.mesh);
    expect_same(from_stl.mesh, load_mesh(path).mesh);
  }
}

}  // namespace
}  // namespace arap

namespace arap {
namespace {

// tests/data/quirks/: what other writers put in real files, which other readers open and so does arap.
TEST(MeshIo, OtherWritersQuirksOpen) {
  struct Case {
    const char* file;
    int vertices, triangles;
    const char* warning;  // after "PATH: "; empty: none
  };
  const Case cases[] = {
      // Blender 2.4x: "Created by Blender3D 247 ..." in the header, not a comment; with CR LF too.
      {"blender-2.4x.ply", 3, 1, "line 3: skipped the header line 'Created by Blender3D 247 - www.blender.org, source file: x.blend', which is not PLY"},
      {"crlf-blender.ply", 3, 1, "line 3: skipped the header line 'Created by Blender3D 247 - www.blender.org, source file: x.blend', which is not PLY"},
      // MeshLab and scanners: obj_info, a camera element before the vertices, normals, colours, quality,
      // face colours and texture coordinates, a range_grid element after the faces.
      {"scanner-extra-elements.ply", 3, 1, ""},
      // OBJ with mtllib, o, g, usemtl, s, vt, vn, v/vt/vn and v//vn corners, relative indices, l, p, vp, cstype.
      {"uv-normals-groups-materials.obj", 4, 3, ""},
      // Meshmixer and others: a binary STL whose 80-byte header starts with "solid".
      {"binary-with-solid-header.stl", 4, 2, ""},
      {"crlf.obj", 4, 3, ""},
      {"crlf.off", 3, 1, ""},
      {"coff-colours.off", 3, 1, ""},
      {"noff-normals.off", 3, 1, ""},
      {"header-on-one-line.off", 3, 1, ""},
  };
  for (const Case& c : cases) {
    const auto path = test::source_dir() / "tests/data/quirks" / c.file;
    LoadedMesh loaded;
    ASSERT_NO_THROW(loaded = load_mesh(path)) << c.file;
    EXPECT_EQ(loaded.mesh.vertex_count(), c.vertices) << c.file;
    EXPECT_EQ(loaded.mesh.triangle_count(), c.triangles) << c.file;
    if (*c.warning == '\0') {
      EXPECT_TRUE(loaded.report.warnings.empty()) << c.file << ": " << loaded.report.warnings.front();
    } else {
      ASSERT_EQ(loaded.report.warnings.size(), 1u) << c.file;
      EXPECT_EQ(loaded.report.warnings[0], path.string() + ": " + c.warning) << c.file;
    }
    // The OBJ files' faces take their material's diffuse colour from a.mtl (Blender's, with CR LF).
    if (path.extension() == ".obj") {
      ASSERT_EQ(loaded.face_colours.rows(), c.triangles) << c.file;
      for (int f = 0; f < c.triangles; ++f) EXPECT_EQ(loaded.face_colours.row(f), Eigen::RowVector3f(0.8f, 0.2f, 0.1f)) << c.file;
    }
  }
}

}  // namespace
}  // namespace arap
