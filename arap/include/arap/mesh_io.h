#pragma once
// Reading and writing meshes: positions and triangles only, in the file's vertex order (constraint files
// index it). Readers are strict: anything malformed throws arap::Error naming the file, the line or byte
// offset, and the problem. Degenerate faces are dropped and counted; unreferenced vertices are kept.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "arap/error.h"
#include "arap/mesh.h"

namespace arap {

enum class MeshFormat { obj, off, ply, stl };

// The format named by the file's extension (case-insensitive); throws arap::Error for any other.
MeshFormat format_from_path(const std::filesystem::path& path);

struct LoadReport {
  std::size_t faces_read = 0;             // polygons in the file, before triangulation
  std::size_t degenerate_dropped = 0;     // triangles with a repeated index or zero area
  std::size_t unreferenced_vertices = 0;  // kept, but no triangle uses them
  std::size_t welded_vertices = 0;        // STL only: corners merged into shared vertices
  std::vector<std::string> warnings;      // one line each, naming the file
};

struct LoadedMesh {
  Mesh mesh;
  LoadReport report;
};

LoadedMesh load_mesh(const std::filesystem::path& path);

// Parses a mesh held in memory; `name` stands for the file in messages.
LoadedMesh parse_mesh(const std::string& bytes, MeshFormat format, const std::string& name);

// Writes OBJ, OFF or PLY (binary little-endian, double coordinates) by the extension, atomically: a
// temporary file beside the target, then a rename. Coordinates round-trip exactly.
void save_mesh(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace arap
