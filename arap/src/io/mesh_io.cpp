// Dispatch by extension, file reading, and the writers.
#include "arap/mesh_io.h"

#include <fmt/format.h>

#include <unistd.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <unordered_set>

#include "arap/atomic_write.h"
#include "arap/error.h"
#include "arap/rotation.h"
#include "raw_mesh.h"
#include "splice.h"

namespace arap {

namespace fs = std::filesystem;

std::string lowercase_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

MeshFormat format_from_path(const fs::path& path) {
  const std::string ext = lowercase_extension(path);
  if (ext == ".obj") return MeshFormat::obj;
  if (ext == ".off") return MeshFormat::off;
  if (ext == ".ply") return MeshFormat::ply;
  if (ext == ".stl") return MeshFormat::stl;
  throw Error(fmt::format("{}: unknown mesh format '{}' (arap reads .obj, .off, .ply and .stl)", path.string(),
                          ext.empty() ? "no extension" : ext));
}

namespace {

LoadedMesh parse(const std::string& bytes, MeshFormat format, const std::string& name,
                 const io::MaterialLibraryReader& libraries = {}) {
  switch (format) {
    case MeshFormat::obj: return io::read_obj(bytes, name, libraries);
    case MeshFormat::off: return io::read_off(bytes, name);
    case MeshFormat::ply: return io::read_ply(bytes, name);
    case MeshFormat::stl: return io::read_stl(bytes, name);
  }
  throw Error(fmt::format("{}: unknown mesh format", name));
}

// Reads an OBJ's material libraries beside the file (or where their paths say); one that cannot be read is a
// warning, not an error (the mesh loads without its colours).
io::MaterialLibraryReader material_libraries(const fs::path& path, std::vector<std::string>& warnings) {
  return [&path, &warnings](const std::string& library) -> std::optional<std::string> {
    const fs::path file = path.parent_path() / library;
    std::ifstream in(file, std::ios::binary);
    std::error_code ec;
    if (!in || fs::is_directory(file, ec)) {
      warnings.push_back(fmt::format("{}: material library {} cannot be read ({}): the faces have no material colours",
                                     path.string(), library, fs::exists(file, ec) ? "not a readable file" : "missing"));
      return std::nullopt;
    }
    std::ostringstream mtl;
    mtl << in.rdbuf();
    return std::move(mtl).str();
  };
}

// Parses the source's bytes and keeps them with the mesh; `path`, where the bytes came from a file, finds an
// OBJ's material libraries.
LoadedMesh parse_keeping(std::shared_ptr<SourceFile> source, const fs::path& path = {}) {
  std::vector<std::string> warnings;
  io::MaterialLibraryReader libraries;
  if (source->format == MeshFormat::obj && !path.empty()) libraries = material_libraries(path, warnings);
  LoadedMesh loaded = parse(source->bytes, source->format, source->name, libraries);
  loaded.report.warnings.insert(loaded.report.warnings.end(), warnings.begin(), warnings.end());
  if (loaded.texture != nullptr) {  // named by a material: the image, beside the file
    auto image = std::make_shared<TextureImage>(*loaded.texture);
    loaded.texture = nullptr;
    if (const std::string why = io::read_texture(path.parent_path() / image->path, *image); !why.empty()) {
      loaded.report.warnings.push_back(fmt::format("{}: texture {} cannot be read ({}): the faces are drawn in their material colours",
                                                   source->name, image->path, why));
      loaded.corner_uvs.resize(0, 6);
    } else {
      loaded.texture = std::move(image);
    }
  }
  source->extras = loaded.report.extras;
  source->colours = loaded.colours;
  source->face_colours = loaded.face_colours;
  source->texture = loaded.texture;
  source->corner_uvs = loaded.corner_uvs;
  if (source->format != MeshFormat::stl) loaded.source = std::move(source);
  return loaded;
}

}  // namespace

LoadedMesh parse_mesh(const std::string& bytes, MeshFormat format, const std::string& name) {
  return parse_keeping(std::make_shared<SourceFile>(SourceFile{format, bytes, name, {}, {}, {}, {}, {}}));
}

LoadedMesh load_mesh(const fs::path& path) {
  const std::string name = path.string();
  const MeshFormat format = format_from_path(path);
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(fmt::format("{}: is a directory, not a mesh file", name));
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(fmt::format("{}: cannot open: {}", name, std::strerror(errno)));
  std::ostringstream buffer;
  buffer << file.rdbuf();
  if (file.bad()) throw Error(fmt::format("{}: read error: {}", name, std::strerror(errno)));
  return parse_keeping(std::make_shared<SourceFile>(SourceFile{format, std::move(buffer).str(), name, {}, {}, {}, {}, {}}), path);
}

namespace {

void put_int(std::string& out, long long v) {
  std::array<char, 24> buf;
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), r.ptr);
}

// A colour channel on 0..255, as OFF and PLY store them.
int colour_byte(float c) { return static_cast<int>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f)); }

// x y z, then the colour where there is one: OBJ's r g b on [0, 1], or OFF's r g b a bytes.
void put_vertices(std::string& out, const Mesh& mesh, const Colours& colours, std::string_view prefix, bool colour_bytes) {
  for (int v = 0; v < mesh.vertex_count(); ++v) {
    out += prefix;
    for (int k = 0; k < 3; ++k) {
      if (k > 0) out += ' ';
      io::put_shortest(out, mesh.positions(v, k));
    }
    for (int k = 0; k < colours.cols() && v < colours.rows(); ++k) {
      out += ' ';
      if (colour_bytes) put_int(out, colour_byte(colours(v, k)));
      else io::put_shortest(out, colours(v, k));  // a float's shortest digits: 0.5019608, not 0.501960813999176
    }
    if (colour_bytes && v < colours.rows()) out += " 255";
    out += '\n';
  }
}

// A triangle's corners (from `base`), then OFF's face colour as r g b a bytes where there is one.
void put_triangle(std::string& out, const Mesh& mesh, int f, const Colours& face_colours, std::string_view prefix, int base) {
  out += prefix;
  for (int k = 0; k < 3; ++k) {
    if (k > 0) out += ' ';
    put_int(out, mesh.triangles(f, k) + base);
  }
  if (f < face_colours.rows()) {
    for (int k = 0; k < 3; ++k) out += ' ', put_int(out, colour_byte(face_colours(f, k)));
    out += " 255";
  }
  out += '\n';
}

// A face colour as OBJ's material stores it: its bytes, which name the material.
std::uint32_t colour_key(const Colours& face_colours, int f) {
  return static_cast<std::uint32_t>(colour_byte(face_colours(f, 0)) << 16 | colour_byte(face_colours(f, 1)) << 8 |
                                    colour_byte(face_colours(f, 2)));
}

std::string material_name(std::uint32_t key) { return fmt::format("colour_{:06x}", key); }

// `library`: where there are face colours, the MTL file (encode_mtl) whose materials give them.
std::string encode_obj(const Mesh& mesh, const Colours& colours, const Colours& face_colours, const std::string& library) {
  std::string out = "# written by arap\n";
  if (face_colours.rows() > 0) out += fmt::format("mtllib {}\n", library);
  put_vertices(out, mesh, colours, "v ", false);
  std::optional<std::uint32_t> material;
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    if (f < face_colours.rows() && colour_key(face_colours, f) != material) {
      material = colour_key(face_colours, f);
      out += fmt::format("usemtl {}\n", material_name(*material));
    }
    put_triangle(out, mesh, f, {}, "f ", 1);
  }
  return out;
}

// A material for each distinct face colour, in the order of first use, its diffuse colour the colour's bytes.
std::string encode_mtl(const Colours& face_colours) {
  std::string out = "# written by arap: the face colours of the mesh beside it\n";
  std::unordered_set<std::uint32_t> seen;
  for (int f = 0; f < face_colours.rows(); ++f) {
    const std::uint32_t key = colour_key(face_colours, f);
    if (!seen.insert(key).second) continue;
    out += fmt::format("newmtl {}\nKd", material_name(key));
    for (int k = 2; k >= 0; --k) out += ' ', io::put_shortest(out, static_cast<double>(key >> (8 * k) & 0xff) / 255.0);
    out += '\n';
  }
  return out;
}

std::string encode_off(const Mesh& mesh, const Colours& colours, const Colours& face_colours) {
  std::string out = fmt::format("{}OFF\n{} {} 0\n", colours.rows() > 0 ? "C" : "", mesh.vertex_count(), mesh.triangle_count());
  put_vertices(out, mesh, colours, "", true);
  for (int f = 0; f < mesh.triangle_count(); ++f) put_triangle(out, mesh, f, face_colours, "3 ", 0);
  return out;
}

template <class T>
void put_le(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

std::string encode_ply(const Mesh& mesh, const Colours& colours, const Colours& face_colours) {
  const bool coloured = colours.rows() > 0, faces_coloured = face_colours.rows() > 0;
  const char* rgb = "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment written by arap\nelement vertex {}\nproperty double x\n"
      "property double y\nproperty double z\n{}element face {}\nproperty list uchar int vertex_indices\n{}end_header\n",
      mesh.vertex_count(), coloured ? rgb : "", mesh.triangle_count(), faces_coloured ? rgb : "");
  out.reserve(out.size() + static_cast<std::size_t>(mesh.vertex_count()) * (coloured ? 27 : 24) +
              static_cast<std::size_t>(mesh.triangle_count()) * (faces_coloured ? 16 : 13));
  for (int v = 0; v < mesh.vertex_count(); ++v) {
    for (int k = 0; k < 3; ++k) put_le(out, mesh.positions(v, k));
    if (coloured)
      for (int k = 0; k < 3; ++k) put_le(out, static_cast<unsigned char>(colour_byte(colours(v, k))));
  }
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    put_le(out, static_cast<unsigned char>(3));
    for (int k = 0; k < 3; ++k) put_le(out, static_cast<std::int32_t>(mesh.triangles(f, k)));
    if (faces_coloured)
      for (int k = 0; k < 3; ++k) put_le(out, static_cast<unsigned char>(colour_byte(face_colours(f, k))));
  }
  return out;
}

}  // namespace

fs::path material_library_for(const fs::path& obj) {
  std::string name = fs::path(obj.filename()).replace_extension(".mtl").string();
  std::replace_if(name.begin(), name.end(), [](char c) { return c == ' ' || c == '\t'; }, '_');  // mtllib splits at blanks
  return obj.parent_path() / name;
}

void save_mesh(const fs::path& path, const Mesh& mesh, const Colours& colours, const Colours& face_colours) {
  if (colours.rows() != 0 && colours.rows() != mesh.vertex_count())
    throw Error(fmt::format("{}: {} vertex colours for {} vertices", path.string(), colours.rows(), mesh.vertex_count()));
  if (face_colours.rows() != 0 && face_colours.rows() != mesh.triangle_count())
    throw Error(fmt::format("{}: {} face colours for {} triangles", path.string(), face_colours.rows(), mesh.triangle_count()));
  switch (format_from_path(path)) {
    case MeshFormat::obj: {
      const fs::path library = material_library_for(path);
      if (face_colours.rows() > 0) write_atomically(library, encode_mtl(face_colours));
      return write_atomically(path, encode_obj(mesh, colours, face_colours, library.filename().string()));
    }
    case MeshFormat::off: return write_atomically(path, encode_off(mesh, colours, face_colours));
    case MeshFormat::ply: return write_atomically(path, encode_ply(mesh, colours, face_colours));
    case MeshFormat::stl:
      throw Error(
          fmt::format("{}: writing STL is not supported (STL loses the shared vertices); use .obj, .off or .ply", path.string()));
  }
}

namespace io {

const Eigen::Matrix3d& PoseToWrite::rotation(int vertex) {
  if (rotations_.empty()) rotations_ = vertex_rotations(rest_, pose_);
  return rotations_[static_cast<std::size_t>(vertex)];
}

Eigen::Vector3d PoseToWrite::turn(const Eigen::Vector3d& normal, const Eigen::Matrix3d& summed_rotations) const {
  const Eigen::Vector3d turned = summed_rotations * normal;
  const double length = turned.norm();
  if (!(length > 1e-6 * normal.norm())) return normal;
  return turned * (normal.norm() / length);
}

std::string PoseToWrite::relink(std::string_view relative_path) const {
  const fs::path path(relative_path);
  if (destination_folder.empty() || path.is_absolute()) return std::string(relative_path);
  const fs::path target = (source_folder / path).lexically_normal();
  const fs::path from_destination = target.lexically_relative(destination_folder);
  return (from_destination.empty() ? target : from_destination).generic_string();
}

void PoseToWrite::require_vertices(long long count, const std::string& name) const {
  if (count != pose_.rows())
    throw Error(fmt::format("{}: the file holds {} vertices, the pose {}: it is not this mesh's file", name, count, pose_.rows()));
}

}  // namespace io

std::string pose_into_source(const SourceFile& source, const Mesh& rest, const Positions& pose, const fs::path& destination) {
  if (pose.rows() != rest.vertex_count())
    throw Error(fmt::format("{}: the pose has {} vertices, the mesh {}", source.name, pose.rows(), rest.vertex_count()));
  io::PoseToWrite to_write(rest, pose);
  if (!destination.empty()) {
    const fs::path from = fs::absolute(source.name).parent_path().lexically_normal();
    const fs::path to = fs::absolute(destination).parent_path().lexically_normal();
    if (from != to) to_write.source_folder = from, to_write.destination_folder = to;
  }
  switch (source.format) {
    case MeshFormat::obj: return io::rewrite_obj(source.bytes, source.name, to_write);
    case MeshFormat::off: return io::rewrite_off(source.bytes, source.name, to_write);
    case MeshFormat::ply: return io::rewrite_ply(source.bytes, source.name, to_write);
    case MeshFormat::stl: break;
  }
  throw Error(fmt::format("{}: an STL file keeps no vertex order to write a pose into", source.name));
}

std::string describe_extras(const std::vector<FileExtra>& extras, bool counts) {
  std::string out;
  for (std::size_t k = 0; k < extras.size(); ++k) {
    if (k > 0) out += counts ? ", " : k + 1 == extras.size() ? " and " : ", ";
    out += counts ? fmt::format("{} {}", extras[k].what, extras[k].count) : extras[k].what;
  }
  return out;
}

std::string pose_written_note(PoseWritten written, const SourceFile* source, const fs::path& written_to) {
  if (written == PoseWritten::into_source && source != nullptr) return fmt::format(": {} with the vertices moved", source->name);
  std::vector<std::string> kept = {"positions", "triangles"};
  const std::vector<FileExtra> lost = source != nullptr ? source->extras : std::vector<FileExtra>{};
  if (source != nullptr && source->colours.rows() > 0) kept.emplace_back("vertex colours");
  if (source != nullptr && source->face_colours.rows() > 0)
    kept.emplace_back(format_from_path(written_to) == MeshFormat::obj
                          ? fmt::format("face colours as materials in {}", material_library_for(written_to).filename().string())
                          : "face colours");
  std::string what;
  for (std::size_t k = 0; k < kept.size(); ++k) what += (k == 0 ? "" : k + 1 == kept.size() ? " and " : ", ") + kept[k];
  if (lost.empty()) return fmt::format(" ({})", what);
  const char* keep = source->format == MeshFormat::obj ? ".obj" : source->format == MeshFormat::off ? ".off" : ".ply";
  return fmt::format(" ({}: {}'s {} {} not in it; export as {} to keep them)", what, source->name, describe_extras(lost, false),
                     lost.size() == 1 && lost[0].what.ends_with('\'') ? "is" : "are", keep);  // "element 'x'" is one thing
}

PoseWritten save_pose(const fs::path& path, const Mesh& rest, const Positions& pose, const SourceFile* source) {
  std::error_code ec;
  if (source != nullptr && fs::equivalent(path, source->name, ec))
    throw Error(fmt::format("{}: is the mesh being posed: writing the pose over it would lose its rest shape; "
                            "choose another name", path.string()));
  if (source == nullptr || source->format != format_from_path(path) || source->format == MeshFormat::stl) {
    if (pose.rows() != rest.vertex_count())  // pose_into_source checks its own
      throw Error(fmt::format("{}: the pose has {} vertices, the mesh {}", path.string(), pose.rows(), rest.vertex_count()));
    save_mesh(path, Mesh{pose, rest.triangles}, source != nullptr ? source->colours : Colours(),
              source != nullptr ? source->face_colours : Colours());
    return PoseWritten::positions_and_triangles;
  }
  write_atomically(path, pose_into_source(*source, rest, pose, path));
  return PoseWritten::into_source;
}

}  // namespace arap
