#pragma once
// Helpers shared by the test suites: temporary files, the source tree, the real meshes.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "arap/mesh.h"
#include "arap/mesh_io.h"

namespace arap::test {

inline std::filesystem::path source_dir() { return ARAP_SOURCE_DIR; }

// A folder of this process's own, removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("arap-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() / ("arap-test-" + std::to_string(::getpid())), ec);
    });
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_file(const std::string& name, const std::string& bytes) {
  const auto path = scratch_dir() / name;
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The bundled cactus turned to stand along +Z, (x, y, z) -> (x, -z, y): with +Z up its front view (from -Y)
// is the cactus' own from +Z. Written to the scratch folder as `name`.
inline std::pair<Mesh, std::filesystem::path> cactus_standing_on_z(const std::string& name) {
  const Mesh cactus = load_mesh(source_dir() / "assets/cactus.obj").mesh;
  Mesh turned = cactus;
  turned.positions.col(1) = -cactus.positions.col(2);
  turned.positions.col(2) = cactus.positions.col(1);
  const auto path = scratch_dir() / name;
  save_mesh(path, turned);
  return {turned, path};
}

// The cactus with a colour a triangle, red where its centroid is left of the box's centre and blue right of
// it, written to the scratch folder as `name` (an .off or .ply, which hold face colours). The default view
// (from +Z, framing the box) puts the centre at the image's middle column.
inline std::filesystem::path cactus_red_left_blue_right(const std::string& name, const Colours& vertex_colours = {}) {
  const Mesh cactus = load_mesh(source_dir() / "assets/cactus.obj").mesh;
  const double middle = 0.5 * (cactus.positions.col(0).minCoeff() + cactus.positions.col(0).maxCoeff());
  Colours faces(cactus.triangle_count(), 3);
  for (int f = 0; f < cactus.triangle_count(); ++f) {
    double x = 0;
    for (int k = 0; k < 3; ++k) x += cactus.positions(cactus.triangles(f, k), 0) / 3;
    faces.row(f) = x < middle ? Eigen::RowVector3f(1, 0.1f, 0.1f) : Eigen::RowVector3f(0.1f, 0.2f, 1);
  }
  const auto path = scratch_dir() / name;
  save_mesh(path, cactus, vertex_colours, faces);
  return path;
}

// The cactus textured red on the left and blue on the right of the same middle: an OBJ whose texture
// coordinate u runs with x over 0.1..0.9 of an 8x1 image (cactus-texture.ppm: four red texels, then four
// blue), with the material's Kd green, the face colour a raster without the texture would draw. Written to the
// scratch folder as `name` (an .obj) with its NAME.mtl and the image.
inline std::filesystem::path cactus_textured_red_left_blue_right(const std::string& name) {
  const Mesh cactus = load_mesh(source_dir() / "assets/cactus.obj").mesh;
  const double lo = cactus.positions.col(0).minCoeff(), hi = cactus.positions.col(0).maxCoeff();
  std::string obj = fmt::format("mtllib {}.mtl\n", std::filesystem::path(name).stem().string());
  for (int v = 0; v < cactus.vertex_count(); ++v)
    obj += fmt::format("v {} {} {}\nvt {} 0.5\n", cactus.positions(v, 0), cactus.positions(v, 1), cactus.positions(v, 2),
                       0.1 + 0.8 * (cactus.positions(v, 0) - lo) / (hi - lo));
  obj += "usemtl skin\n";
  for (int f = 0; f < cactus.triangle_count(); ++f)
    obj += fmt::format("f {0}/{0} {1}/{1} {2}/{2}\n", cactus.triangles(f, 0) + 1, cactus.triangles(f, 1) + 1, cactus.triangles(f, 2) + 1);
  const auto path = write_file(name, obj);
  write_file(std::filesystem::path(name).stem().string() + ".mtl", "newmtl skin\nKd 0.1 1 0.1\nmap_Kd cactus-texture.ppm\n");
  std::string ppm = "P6\n8 1\n255\n";
  for (int k = 0; k < 8; ++k) ppm += k < 4 ? std::string("\xff\x10\x10", 3) : std::string("\x10\x20\xff", 3);
  write_file("cactus-texture.ppm", ppm);
  return path;
}

// A colour written as bytes, read back on 0..1.
inline Eigen::RowVector3f colour_bytes(int r, int g, int b) {
  return Eigen::RowVector3f(static_cast<float>(r), static_cast<float>(g), static_cast<float>(b)) / 255.0f;
}

// What a loaded file lists as left out, by name.
inline std::vector<std::string> extra_names(const LoadedMesh& m) {
  std::vector<std::string> out;
  for (const FileExtra& e : m.report.extras) out.push_back(e.what);
  return out;
}

// A real mesh from assets/external/, which tools/setup (and so tools/test) fetches: missing, the test
// fails rather than skips, so that a run that did not fetch them cannot pass for a full one.
#define ARAP_REQUIRE_EXTERNAL(path_var, file)                                                     \
  const std::filesystem::path path_var = ::arap::test::source_dir() / "assets/external" / (file); \
  if (!std::filesystem::exists(path_var)) FAIL() << path_var << " is missing: run tools/fetch-meshes";

}  // namespace arap::test
