#pragma once
// What every reader produces before the shared finishing step: coordinates and polygons with indices
// already checked against the vertex count.
#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "arap/error.h"
#include "arap/mesh_io.h"

namespace arap::io {

struct RawMesh {
  std::vector<double> xyz;                  // 3 per vertex, finite
  std::vector<int> polygon_indices;         // all polygons, concatenated
  std::vector<std::size_t> polygon_starts;  // where each polygon begins; size = polygon count
  // Vertex colours as the file gives them, 3 a vertex, or none; NaN for a vertex the file gives none.
  // finish_mesh divides them by `colour_range` or, where that is 0, by 255 if any exceeds 1 (else by 1).
  std::vector<float> rgb;
  float colour_range = 0;
  // Face colours the same way, 3 a polygon (each of its triangles takes them), with their own range.
  std::vector<float> face_rgb;
  float face_colour_range = 0;
  // Texture coordinates, u v a polygon corner (parallel to polygon_indices; NaN for none), or none.
  std::vector<float> corner_uv;
  std::size_t welded_vertices = 0;
  std::vector<FileExtra> extras;  // what the reader skipped (finish_mesh adds the polygons)

  std::size_t vertex_count() const { return xyz.size() / 3; }
  void begin_polygon() { polygon_starts.push_back(polygon_indices.size()); }
};

// Appends element `index`'s colour (null: it has none) to RawMesh::rgb or face_rgb, which start at the first
// element that has one.
void add_colour(std::vector<float>& rgb, std::size_t index, const double* colour);

// Counts `count` more of `what` (summed with any already counted).
void add_extra(std::vector<FileExtra>& extras, std::string_view what, std::size_t count);

// Fan-triangulates, drops degenerate triangles (a repeated index, or corners collinear up to rounding),
// counts unreferenced vertices, and fails when no vertex or no triangle is left.
LoadedMesh finish_mesh(RawMesh raw, const std::string& name);

// The largest vertex or face count a reader accepts before it checks the count against the file size.
inline constexpr long long max_element_count = (1LL << 31) - 1;

// Fails fast when `count` elements of at least `min_bytes` each cannot fit in the `bytes_left` of a file.
void require_room(long long count, std::size_t min_bytes, std::size_t bytes_left, std::string_view what,
                  const std::string& where);

// The bytes of an OBJ's material library (a name of its mtllib statements), or none where it cannot be read.
using MaterialLibraryReader = std::function<std::optional<std::string>(const std::string& library)>;
// `libraries`: where given, each face takes the diffuse colour (Kd) of its material (usemtl) as its face colour.
LoadedMesh read_obj(const std::string& bytes, const std::string& name, const MaterialLibraryReader& libraries = {});
// The largest texture side arap reads: Vulkan guarantees 4096, lavapipe and desktop GPUs give 16384.
inline constexpr int max_texture_side = 16384;
// Decodes an image file into `image` (RGBA8); returns why it cannot, or an empty string.
std::string read_texture(const std::filesystem::path& file, TextureImage& image);
LoadedMesh read_off(const std::string& bytes, const std::string& name);
LoadedMesh read_ply(const std::string& bytes, const std::string& name);
LoadedMesh read_stl(const std::string& bytes, const std::string& name);

}  // namespace arap::io
