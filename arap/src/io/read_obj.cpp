// Wavefront OBJ through tinyobjloader, behind a strict pass of our own. tinyobjloader is lenient (a
// malformed number reads as 0, an unknown line is skipped) and its number parser is not correctly rounded,
// so the pass here checks every record, reports the line of the first problem, and keeps the exact
// coordinates (std::from_chars); tinyobjloader supplies the polygons with their indices resolved.
// rewrite_obj writes a pose into a copy of the file (splice.h).
#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "raw_mesh.h"
#include "splice.h"
#include "text_lines.h"

namespace arap::io {

namespace {

// Statements of the OBJ format that carry nothing arap needs; they are accepted and skipped, and counted
// under what they hold (null: not a statement arap knows).
const char* ignored_statement(std::string_view key) {
  struct Kind {
    std::string_view key;
    const char* what;
  };
  static constexpr const char* free_form = "free-form curves and surfaces";
  static constexpr const char* display = "display and render attributes";
  static constexpr std::array<Kind, 34> kinds = {{
      {"vn", "normals"}, {"vp", "parameter-space vertices"}, {"l", "lines"},
      {"p", "points"}, {"g", "groups"}, {"o", "objects"}, {"s", "smoothing groups"}, {"mtllib", "material libraries"},
      {"usemtl", "material assignments"}, {"cstype", free_form}, {"deg", free_form}, {"bmat", free_form},
      {"step", free_form}, {"curv", free_form}, {"curv2", free_form}, {"surf", free_form}, {"parm", free_form},
      {"trim", free_form}, {"hole", free_form}, {"scrv", free_form}, {"sp", free_form}, {"end", free_form},
      {"con", free_form}, {"mg", "merging groups"}, {"lod", display}, {"usemap", display}, {"maplib", display},
      {"shadow_obj", display}, {"trace_obj", display}, {"ctech", display}, {"stech", display}, {"bevel", display},
      {"c_interp", display}, {"d_interp", display}}};
  for (const Kind& k : kinds)
    if (k.key == key) return k.what;
  return nullptr;
}

struct StrictPass {
  std::vector<double> xyz;
  std::vector<float> rgb;  // RawMesh::rgb
  std::size_t faces = 0;
  std::vector<FileExtra> extras;
  std::vector<std::string> libraries;  // the names mtllib gives
  std::vector<std::string> materials;  // the names usemtl gives, in order of first use
  std::vector<int> face_material;      // of each face, an index into `materials`, or -1 for none
  // Texture coordinates (u v, 2 a vt) and each face corner's, in order (0-based, -1 for none), unless the
  // first problem with them (`uv_problem`) turned them off: a mesh loads without its texture rather than not at all.
  std::vector<float> uv;
  std::vector<int> corner_uv;
  std::string uv_problem;
};

// A corner's texture coordinate index ("v/vt" or "v/vt/vn"), 0-based, -1 where it names none, or -2 where it
// is not an index of the `count` read so far (a forward one is checked at the end).
long long corner_texture(std::string_view token, long long count) {
  const std::size_t first = token.find('/');
  if (first == std::string_view::npos) return -1;
  const std::string_view rest = token.substr(first + 1);
  const std::string_view digits = rest.substr(0, rest.find('/'));
  if (digits.empty()) return -1;
  long long index = 0;
  if (TextLines::to_integer(digits, index) != TextLines::Parse::ok || index == 0 || (index < 0 && -index > count) ||
      index > std::numeric_limits<int>::max())
    return -2;
  return index < 0 ? count + index : index - 1;
}

// A statement's argument, the rest of its line without the surrounding blanks (a name may hold spaces).
std::string_view argument(std::string_view rest) {
  const std::size_t first = rest.find_first_not_of(" \t"), last = rest.find_last_not_of(" \t\r");
  return first == std::string_view::npos ? std::string_view() : rest.substr(first, last - first + 1);
}

// Checks every line; returns the exact coordinates and the face count.
StrictPass check_obj(const std::string& bytes, const std::string& name) {
  require_text(bytes, name);
  TextLines in(bytes, name);
  StrictPass out;
  struct Pending {
    long long index;
    std::size_t line;
  };
  std::vector<Pending> forward;  // positive indices beyond the vertices read so far (checked at the end)
  std::string_view token;
  int material = -1;
  std::size_t corners_seen = 0;
  while (in.next_line()) {
    const std::string_view key = in.expect_token("a statement");
    if (key == "v") {
      const long long v = static_cast<long long>(out.xyz.size() / 3);
      double values[7];
      int count = 0;
      while (in.next_token(token)) {
        if (count == 7) in.fail(fmt::format("vertex {} has more than 7 values", v + 1));
        values[count] = in.parse_double(token, [&] { return fmt::format("value {} of vertex {}", count + 1, v + 1); });
        ++count;
      }
      if (count != 3 && count != 4 && count != 6 && count != 7)
        in.fail(fmt::format("vertex {} has {} values (expected x y z, x y z w, or x y z r g b)", v + 1, count));
      out.xyz.insert(out.xyz.end(), values, values + 3);
      add_colour(out.rgb, static_cast<std::size_t>(v), count >= 6 ? values + 3 : nullptr);
    } else if (key == "vt") {
      const std::size_t vt = out.uv.size() / 2 + 1;
      float uv[2] = {0, 0};
      int count = 0;
      for (double value = 0; in.next_token(token); ++count)
        if (count >= 3 || TextLines::to_double(token, value) != TextLines::Parse::ok || !std::isfinite(value))
          count = 4;
        else if (count < 2)
          uv[count] = static_cast<float>(value);
      if ((count < 1 || count > 3) && out.uv_problem.empty())
        out.uv_problem = fmt::format("line {}: texture coordinate {} is not 1 to 3 numbers", in.line_number(), vt);
      out.uv.insert(out.uv.end(), uv, uv + 2);
      add_extra(out.extras, "texture coordinates", 1);
    } else if (key == "f") {
      const long long nv = static_cast<long long>(out.xyz.size() / 3);
      int corners = 0;
      while (in.next_token(token)) {
        const long long uv = corner_texture(token, static_cast<long long>(out.uv.size() / 2));
        if (uv == -2 && out.uv_problem.empty())
          out.uv_problem = fmt::format("line {}: corner {} names no texture coordinate the file has", in.line_number(), corners + 1);
        // Recorded from the first corner that names one (a mesh without texture coordinates keeps none).
        if (uv != -1 && out.corner_uv.size() < corners_seen) out.corner_uv.resize(corners_seen, -1);
        if (!out.corner_uv.empty() || uv != -1) out.corner_uv.push_back(static_cast<int>(uv));
        ++corners_seen;
        // "v", "v/vt", "v//vn" or "v/vt/vn": the vertex index is what arap reads.
        const std::string_view head = token.substr(0, token.find('/'));
        const long long index = in.parse_integer(head, [&] { return fmt::format("vertex index of corner {}", corners + 1); });
        if (index == 0) in.fail("vertex index 0 (OBJ indices start at 1, or count back from -1)");
        if (index < 0 && -index > nv)
          in.fail(fmt::format("relative vertex index {} reaches before the first vertex ({} read so far)", index, nv));
        if (index > nv) forward.push_back({index, in.line_number()});
        ++corners;
      }
      if (corners < 3) in.fail(fmt::format("face with {} corners (a face needs at least 3)", corners));
      ++out.faces;
      out.face_material.push_back(material);
    } else if (const char* what = ignored_statement(key)) {
      if (key == "mtllib") {
        while (in.next_token(token)) out.libraries.emplace_back(token);
      } else if (key == "usemtl") {
        const std::string_view named = argument(in.rest_of_line());
        const auto known = std::find(out.materials.begin(), out.materials.end(), named);
        material = static_cast<int>(known - out.materials.begin());
        if (known == out.materials.end()) out.materials.emplace_back(named);
      }
      add_extra(out.extras, what, 1);
    } else {
      in.fail(fmt::format("unknown statement '{}'", key));
    }
  }
  const long long total = static_cast<long long>(out.xyz.size() / 3);
  for (const Pending& p : forward)
    if (p.index > total)
      throw Error(
          fmt::format("{}: line {}: vertex index {} is out of range (the file has {} vertices)", name, p.line, p.index, total));
  if (out.xyz.empty() && out.faces == 0 && in.line_number() == 0) throw Error(fmt::format("{}: the file is empty", name));
  const auto beyond = [&](int uv) { return uv >= static_cast<int>(out.uv.size() / 2); };
  if (out.uv_problem.empty() && std::any_of(out.corner_uv.begin(), out.corner_uv.end(), beyond))
    out.uv_problem = "a face corner names a texture coordinate beyond the file's last";
  if (!out.corner_uv.empty()) out.corner_uv.resize(corners_seen, -1);
  if (!out.uv_problem.empty()) out.uv.clear(), out.corner_uv.clear();
  return out;
}

// What arap draws of a material of an OBJ's libraries: its diffuse colour (Kd, on 0..1) and texture (map_Kd).
struct Material {
  std::optional<std::array<double, 3>> colour;
  std::string texture;  // the image's path from the OBJ's folder, or empty
};
using Materials = std::map<std::string, Material, std::less<>>;

// The image a map_Kd names: the rest of its line after the options (-o u v w, -clamp on, ...), whose
// arguments are words or up to three numbers; a name may hold blanks, and an exporter on Windows writes \.
std::string texture_name(std::string_view rest) {
  rest = argument(rest);
  const auto word = [&] {
    const std::size_t blank = std::min(rest.find_first_of(" \t"), rest.size());
    const std::string_view w = rest.substr(0, blank);
    rest = argument(rest.substr(blank));
    return w;
  };
  while (rest.starts_with('-')) {
    const std::string_view option = word();
    if (option == "-o" || option == "-s" || option == "-t") {
      double number = 0;
      for (int k = 0; k < 3 && !rest.empty(); ++k) {
        const std::size_t blank = std::min(rest.find_first_of(" \t"), rest.size());
        if (TextLines::to_double(rest.substr(0, blank), number) != TextLines::Parse::ok) break;
        word();
      }
    } else {
      word();  // -blendu on, -clamp on, -bm 1, -imfchan r, -texres 512, -type sphere, -mm base gain (its second is a number)
      if (option == "-mm") word();
    }
  }
  std::string name(rest);
  std::replace(name.begin(), name.end(), '\\', '/');
  return name;
}

// The materials an MTL file defines (newmtl, then Kd r g b and map_Kd); everything else is skipped. `folder`:
// the library's, from the OBJ's, which its texture names start from.
void read_materials(std::string_view mtl, const std::filesystem::path& folder, Materials& out) {
  Material* current = nullptr;
  const auto statement = [](std::string_view line, std::string_view key) {
    return line.starts_with(key) && line.size() > key.size() && (line[key.size()] == ' ' || line[key.size()] == '\t');
  };
  while (!mtl.empty()) {
    const std::size_t end = std::min(mtl.find('\n'), mtl.size());
    std::string_view line = argument(mtl.substr(0, end));
    mtl.remove_prefix(std::min(end + 1, mtl.size()));
    if (line == "newmtl" || statement(line, "newmtl")) {
      current = &out[std::string(argument(line.substr(6)))];
    } else if (current != nullptr && statement(line, "Kd")) {
      // Three numbers on 0..1 (a spectral or CIE XYZ Kd is not a colour arap reads).
      std::array<double, 3> kd{};
      std::string_view rest = line.substr(2);
      int read = 0;
      for (; read < 3; ++read) {
        rest = argument(rest);
        const std::size_t blank = std::min(rest.find_first_of(" \t"), rest.size());
        if (TextLines::to_double(rest.substr(0, blank), kd[static_cast<std::size_t>(read)]) != TextLines::Parse::ok ||
            !std::isfinite(kd[static_cast<std::size_t>(read)]))
          break;
        rest.remove_prefix(blank);
      }
      if (read == 3) current->colour = kd;
    } else if (current != nullptr && statement(line, "map_Kd")) {
      const std::string image = texture_name(line.substr(6));
      if (!image.empty()) current->texture = (folder / image).lexically_normal().generic_string();
    }
  }
}

}  // namespace

LoadedMesh read_obj(const std::string& bytes, const std::string& name, const MaterialLibraryReader& libraries) {
  if (bytes.empty()) throw Error(fmt::format("{}: the file is empty", name));
  StrictPass strict = check_obj(bytes, name);

  tinyobj::ObjReaderConfig config;
  config.triangulate = false;  // fan triangulation is ours, shared with the other formats
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(bytes, "", config))
    throw Error(fmt::format("{}: {}", name, reader.Error().empty() ? "tinyobjloader could not parse it" : reader.Error()));
  const std::size_t nv = strict.xyz.size() / 3;
  if (reader.GetAttrib().vertices.size() != strict.xyz.size())
    throw Error(fmt::format("{}: tinyobjloader read {} vertices where the file has {}", name,
                            reader.GetAttrib().vertices.size() / 3, nv));

  RawMesh raw;
  raw.xyz = std::move(strict.xyz);
  raw.extras = std::move(strict.extras);
  raw.rgb = std::move(strict.rgb);
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    std::size_t next = 0;
    for (const unsigned int corners : shape.mesh.num_face_vertices) {
      raw.begin_polygon();
      for (unsigned k = 0; k < corners; ++k) {
        const int index = shape.mesh.indices[next++].vertex_index;
        if (index < 0 || static_cast<std::size_t>(index) >= nv)
          throw Error(fmt::format("{}: vertex index {} is out of range (the file has {} vertices)", name, index + 1, nv));
        raw.polygon_indices.push_back(index);
      }
    }
  }
  if (raw.polygon_starts.size() != strict.faces)
    throw Error(
        fmt::format("{}: tinyobjloader read {} faces where the file has {}", name, raw.polygon_starts.size(), strict.faces));
  // The faces' materials: their colours, and the one texture arap draws.
  Materials materials;
  for (const std::string& library : strict.libraries)
    if (const std::optional<std::string> mtl = libraries ? libraries(library) : std::nullopt)
      read_materials(*mtl, std::filesystem::path(library).parent_path(), materials);
  std::vector<const Material*> used(strict.materials.size(), nullptr);
  bool coloured = false;
  for (std::size_t m = 0; m < used.size(); ++m)
    if (const auto it = materials.find(strict.materials[m]); it != materials.end())
      used[m] = &it->second, coloured |= it->second.colour.has_value();
  const auto material_of = [&](std::size_t f) {
    const int m = strict.face_material[f];
    return m >= 0 ? used[static_cast<std::size_t>(m)] : nullptr;
  };
  if (coloured) {
    raw.face_colour_range = 1;
    for (std::size_t f = 0; f < strict.face_material.size(); ++f) {
      const Material* m = material_of(f);
      add_colour(raw.face_rgb, f, m != nullptr && m->colour ? m->colour->data() : nullptr);
    }
  }
  // The texture of the most faces (a renderer binds one); the others' faces keep their material colours.
  std::map<std::string_view, std::size_t> faces_of;
  for (std::size_t f = 0; f < strict.face_material.size() && !strict.corner_uv.empty(); ++f)
    if (const Material* m = material_of(f); m != nullptr && !m->texture.empty()) ++faces_of[m->texture];
  const auto most = std::max_element(faces_of.begin(), faces_of.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
  std::vector<std::string> warnings;
  if (!strict.uv_problem.empty() && std::any_of(materials.begin(), materials.end(), [](const auto& m) { return !m.second.texture.empty(); }))
    warnings.push_back(fmt::format("{}: {}: the mesh is drawn without its texture", name, strict.uv_problem));
  std::shared_ptr<TextureImage> texture;
  if (most != faces_of.end()) {
    texture = std::make_shared<TextureImage>();
    texture->path = std::string(most->first);
    if (faces_of.size() > 1)
      warnings.push_back(fmt::format("{}: its materials use {} textures; arap draws one, {} (the most faces'), and the "
                                     "other faces in their material colours", name, faces_of.size(), texture->path));
    raw.corner_uv.assign(2 * raw.polygon_indices.size(), std::nanf(""));
    for (std::size_t f = 0; f < raw.polygon_starts.size(); ++f) {
      const Material* m = material_of(f);
      if (m == nullptr || m->texture != texture->path) continue;
      const std::size_t end = f + 1 < raw.polygon_starts.size() ? raw.polygon_starts[f + 1] : raw.polygon_indices.size();
      for (std::size_t c = raw.polygon_starts[f]; c < end; ++c)
        if (const int uv = strict.corner_uv[c]; uv >= 0)
          std::copy_n(strict.uv.begin() + 2 * uv, 2, raw.corner_uv.begin() + static_cast<std::ptrdiff_t>(2 * c));
    }
  }
  LoadedMesh out = finish_mesh(std::move(raw), name);
  if (texture != nullptr) out.texture = std::move(texture);
  out.report.warnings.insert(out.report.warnings.end(), warnings.begin(), warnings.end());
  return out;
}

namespace {

// The normal index of a face corner ("v//vn" or "v/vt/vn"), 0-based, or -1 where the corner names none.
long long corner_normal(std::string_view token, long long normals_so_far) {
  const std::size_t first = token.find('/');
  if (first == std::string_view::npos) return -1;
  const std::size_t second = token.find('/', first + 1);
  if (second == std::string_view::npos || second + 1 >= token.size()) return -1;
  long long index = 0;
  if (TextLines::to_integer(token.substr(second + 1), index) != TextLines::Parse::ok || index == 0) return -1;
  return index < 0 ? normals_so_far + index : index - 1;
}

}  // namespace

std::string rewrite_obj(const std::string& bytes, const std::string& name, PoseToWrite& pose) {
  // First pass: the vertices, and which vertices use each normal (a normal turns with them).
  long long vertices = 0;
  std::vector<Eigen::Vector3d> normals;
  std::vector<Eigen::Matrix3d> turns;
  std::vector<bool> used;
  std::string_view token;
  {
    TextLines in(bytes, name);
    std::vector<std::pair<long long, int>> corners;  // (normal, vertex)
    while (in.next_line()) {
      const std::string_view key = in.expect_token("a statement");
      if (key == "v") {
        ++vertices;
      } else if (key == "vn") {
        // The reader skips normals, so one that is not three numbers is kept as it is rather than refused here.
        Eigen::Vector3d n = Eigen::Vector3d::Constant(std::nan(""));
        for (int k = 0; k < 3 && in.next_token(token); ++k)
          if (TextLines::to_double(token, n[k]) != TextLines::Parse::ok) n[k] = std::nan("");
        normals.push_back(n);
      } else if (key == "f") {
        while (in.next_token(token)) {
          const long long normal = corner_normal(token, static_cast<long long>(normals.size()));
          if (normal < 0) continue;
          long long v = in.parse_integer(token.substr(0, token.find('/')), "a corner's vertex");
          v = v < 0 ? vertices + v : v - 1;
          corners.emplace_back(normal, static_cast<int>(v));
        }
      }
    }
    pose.require_vertices(vertices, name);
    turns.assign(normals.size(), Eigen::Matrix3d::Zero());
    used.assign(normals.size(), false);
    for (const auto& [normal, v] : corners) {
      if (normal >= static_cast<long long>(normals.size()) || v < 0 || v >= vertices) continue;
      if (!normals[static_cast<std::size_t>(normal)].allFinite()) continue;
      turns[static_cast<std::size_t>(normal)] += pose.rotation(v);
      used[static_cast<std::size_t>(normal)] = true;
    }
  }
  // Second pass: the coordinates replaced; every other byte as it was.
  TextLines in(bytes, name);
  Splice out(bytes);
  int v = 0;
  std::size_t n = 0;
  while (in.next_line()) {
    const std::string_view key = in.expect_token("a statement");
    if (key == "mtllib" && !pose.destination_folder.empty()) {
      for (std::string_view library; in.next_token(library);) out.replace(library, pose.relink(library));
      continue;
    }
    const bool is_vertex = key == "v";
    if (!is_vertex && key != "vn") continue;
    Eigen::Vector3d value;
    if (is_vertex) {
      value = pose.positions().row(v++).transpose();
    } else {
      const std::size_t normal = n++;
      if (!used[normal]) continue;  // no face uses it: no vertex to turn it with
      value = pose.turn(normals[normal], turns[normal]);
    }
    for (int k = 0; k < 3; ++k) out.replace_number(in.expect_token("a coordinate"), value[k]);
  }
  return out.finish();
}

}  // namespace arap::io
