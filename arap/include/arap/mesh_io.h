#pragma once
// Reading and writing meshes: positions and triangles, in the file's vertex order (constraint files index
// it), and poses written into a copy of the file they came from. Readers are strict: anything malformed throws arap::Error naming the file, the line or byte
// offset, and the problem. Degenerate faces are dropped and counted; unreferenced vertices are kept.
// Vertex colours are read too (OBJ "v x y z r g b", OFF's C, PLY's red green blue), shown by the renderer
// and written by every writer; so are face colours (OFF's after a face's indices, PLY's face red green blue,
// an OBJ's materials' Kd), which every writer writes (OBJ as materials), and an OBJ's texture (map_Kd and the
// corners' vt), which is read to be drawn and not written.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "arap/error.h"
#include "arap/mesh.h"

namespace arap {

enum class MeshFormat { obj, off, ply, stl };

// The path's extension in lower case, with its dot ("" for none).
std::string lowercase_extension(const std::filesystem::path& path);

// The format named by the file's extension (case-insensitive); throws arap::Error for any other.
MeshFormat format_from_path(const std::filesystem::path& path);

// Something a file holds beyond the positions, faces and vertex colours arap reads (texture coordinates, normals, colours,
// materials, groups, polygons of more than three corners...): a pose written into the file's own format
// keeps it, one written in another format does not.
struct FileExtra {
  std::string what;  // "texture coordinates", "material libraries", "vertex property 'quality'"...
  std::size_t count = 0;  // records of it: statements, vertices or elements
};

struct LoadReport {
  std::size_t faces_read = 0;             // polygons in the file, before triangulation
  std::size_t degenerate_dropped = 0;     // triangles with a repeated index or zero area
  std::size_t unreferenced_vertices = 0;  // kept, but no triangle uses them
  std::size_t welded_vertices = 0;        // STL only: corners merged into shared vertices
  std::vector<std::string> warnings;      // one line each, naming the file
  std::vector<FileExtra> extras;          // each kind once (the polygons last)
};

// "texture coordinates 1768, normals 1768" (with the counts) or "texture coordinates and normals" (without).
std::string describe_extras(const std::vector<FileExtra>& extras, bool counts);

// An image a mesh's texture coordinates index: RGBA8, rows from the top as the file stores them.
struct TextureImage {
  std::string path;  // as the material names it, from the mesh file's folder
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
};
// A triangle's corners' texture coordinates, u0 v0 u1 v1 u2 v2 (v up: 0 at the image's bottom row).
using CornerUvs = Eigen::Matrix<float, Eigen::Dynamic, 6, Eigen::RowMajor>;

// The bytes a mesh was read from (OBJ, OFF and PLY), kept so that a pose can be written into a copy of the
// file with everything else it holds.
struct SourceFile {
  MeshFormat format = MeshFormat::obj;
  std::string bytes;
  std::string name;  // the file, for messages
  std::vector<FileExtra> extras;  // the reader's LoadReport::extras, for the messages of an export
  Colours colours;                // the mesh's vertex colours, which a pose written in another format keeps
  Colours face_colours;           // and its face colours (a row a triangle), where that format holds them
  std::shared_ptr<const TextureImage> texture;  // and its texture with its coordinates (LoadedMesh's), for the editor
  CornerUvs corner_uvs;
};

struct LoadedMesh {
  Mesh mesh;
  LoadReport report;
  std::shared_ptr<const SourceFile> source;  // null for STL, whose corners are welded into other vertices
  // No rows where the file has none. PLY's integer types are read on their range (uchar: 0..255); OBJ's and
  // OFF's numbers, and PLY's floats, on 0..255 where any exceeds 1, else on 0..1. A vertex without one is white.
  Colours colours;
  // A row a triangle (each of a polygon's triangles takes its colour), read on the same scales; no rows where
  // the file has none.
  Colours face_colours;
  // An OBJ's texture (the map_Kd of the materials of the most faces) and a row a triangle of texture
  // coordinates (NaN for a triangle without them), where load_mesh could read the image; else null, no rows.
  std::shared_ptr<const TextureImage> texture;
  CornerUvs corner_uvs;
};

LoadedMesh load_mesh(const std::filesystem::path& path);

// Parses a mesh held in memory; `name` stands for the file in messages.
LoadedMesh parse_mesh(const std::string& bytes, MeshFormat format, const std::string& name);

// Writes OBJ, OFF or PLY (binary little-endian, double coordinates) by the extension, atomically: a
// temporary file beside the target, then a rename. Coordinates round-trip exactly; colours (where given, one
// row a vertex) are written as OBJ's "v x y z r g b", OFF's COFF bytes or PLY's uchar red green blue; face
// colours (one row a triangle) as bytes after OFF's indices, PLY's face uchar red green blue, or an OBJ's
// materials: one per distinct colour (Kd), in a library beside it (material_library_for), written first.
void save_mesh(const std::filesystem::path& path, const Mesh& mesh, const Colours& colours = {}, const Colours& face_colours = {});
// The material library save_mesh writes beside an OBJ for its face colours: NAME.mtl for NAME.obj (a blank
// in the name becomes _, since mtllib splits at blanks).
std::filesystem::path material_library_for(const std::filesystem::path& obj);

// Writes `pose` (#V by 3) of the mesh `rest` that was read from `source`, atomically. Where `path` has the
// source's format, it writes the source file with the vertices moved: their coordinates replaced (in the
// file's own number type in binary PLY) and the normals turned with the rotations that fit the pose
// (vertex_rotations); texture coordinates, colours, materials, groups, polygons, comments and every other
// property stay as they were (an OBJ's material library paths are rewritten to resolve from `path`'s folder).
// Otherwise (another format, or no source) it writes as save_mesh does, with the source's vertex and face colours.
enum class PoseWritten { into_source, positions_and_triangles };
PoseWritten save_pose(const std::filesystem::path& path, const Mesh& rest, const Positions& pose, const SourceFile* source);
// What a message after save_pose adds to "wrote PATH": ": SOURCE with the vertices moved", or " (positions and
// triangles)" (and the source's vertex and face colours, where it has them, with an OBJ's material library)
// and, where the source held more, what the written file lacks.
std::string pose_written_note(PoseWritten written, const SourceFile* source, const std::filesystem::path& written_to);
// The bytes save_pose writes into a copy of `source` (an OBJ, OFF or PLY). Given the `destination`, an OBJ's
// relative material library paths are rewritten to reach the same files from the destination's folder.
std::string pose_into_source(const SourceFile& source, const Mesh& rest, const Positions& pose,
                             const std::filesystem::path& destination = {});

}  // namespace arap
