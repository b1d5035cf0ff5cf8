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
  static constexpr std::array<Kind, 35> kinds = {{
      {"vt", "texture coordinates"}, {"vn", "normals"}, {"vp", "parameter-space vertices"}, {"l", "lines"},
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
};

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
    } else if (key == "f") {
      const long long nv = static_cast<long long>(out.xyz.size() / 3);
      int corners = 0;
      while (in.next_token(token)) {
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
  return out;
}

}  // namespace

namespace {

// The diffuse colour (Kd, on 0..1) of each material of an OBJ's material libraries, by name.
using MaterialColours = std::map<std::string, std::array<double, 3>, std::less<>>;

// The colours of the materials an MTL file defines (newmtl, then Kd r g b); everything else is skipped.
void read_material_colours(std::string_view mtl, MaterialColours& out) {
  std::string current;
  bool named = false;
  while (!mtl.empty()) {
    const std::size_t end = std::min(mtl.find('\n'), mtl.size());
    std::string_view line = argument(mtl.substr(0, end));
    mtl.remove_prefix(std::min(end + 1, mtl.size()));
    if (line.starts_with("newmtl") && (line.size() == 6 || line[6] == ' ' || line[6] == '\t')) {
      current = std::string(argument(line.substr(6)));
      named = true;
    } else if (named && line.starts_with("Kd") && line.size() > 2 && (line[2] == ' ' || line[2] == '\t')) {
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
      if (read == 3) out[current] = kd;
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
  // The faces' material colours, where a library gave any of the materials used one.
  MaterialColours materials;
  for (const std::string& library : strict.libraries)
    if (const std::optional<std::string> mtl = libraries ? libraries(library) : std::nullopt) read_material_colours(*mtl, materials);
  std::vector<const std::array<double, 3>*> kd(strict.materials.size(), nullptr);
  bool coloured = false;
  for (std::size_t m = 0; m < kd.size(); ++m)
    if (const auto it = materials.find(strict.materials[m]); it != materials.end()) kd[m] = &it->second, coloured = true;
  if (coloured) {
    raw.face_colour_range = 1;
    for (std::size_t f = 0; f < strict.face_material.size(); ++f) {
      const int m = strict.face_material[f];
      add_colour(raw.face_rgb, f, m >= 0 && kd[static_cast<std::size_t>(m)] != nullptr ? kd[static_cast<std::size_t>(m)]->data() : nullptr);
    }
  }
  return finish_mesh(std::move(raw), name);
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
