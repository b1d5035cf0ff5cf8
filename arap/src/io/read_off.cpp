// OFF (Geomview): "[ST][C][N]OFF" header, counts on the header line or the next, vertex lines with
// optional normal, colour and texture values after x y z, polygon faces with an optional colour after the indices.
// rewrite_off writes a pose into a copy of the file (splice.h).
#include <fmt/format.h>

#include "raw_mesh.h"
#include "splice.h"
#include "text_lines.h"

namespace arap::io {

namespace {

// How many numbers follow x y z on a vertex line for this header keyword; -1 for an unknown keyword.
// Normals, where the keyword has N, come first (then colours, then texture coordinates).
int extra_vertex_values(std::string_view keyword, bool& colours, bool& normals) {
  if (keyword.size() < 3 || keyword.substr(keyword.size() - 3) != "OFF") return -1;
  std::string_view prefix = keyword.substr(0, keyword.size() - 3);
  int extra = 0;
  colours = false;
  normals = false;
  if (prefix.starts_with("ST")) {
    extra += 2;
    prefix.remove_prefix(2);
  }
  if (prefix.starts_with("C")) {
    colours = true;
    prefix.remove_prefix(1);
  }
  if (prefix.starts_with("N")) {
    extra += 3;
    normals = true;
    prefix.remove_prefix(1);
  }
  return prefix.empty() ? extra : -1;
}

}  // namespace

LoadedMesh read_off(const std::string& bytes, const std::string& name) {
  require_text(bytes, name);
  TextLines in(bytes, name);
  if (!in.next_line()) throw Error(fmt::format("{}: the file is empty", name));
  const std::string_view keyword = in.expect_token("the OFF header");
  bool colours = false, normals = false;
  const int extra = extra_vertex_values(keyword, colours, normals);
  if (keyword.ends_with("OFF") && (keyword.find('4') != std::string_view::npos || keyword.starts_with("n")))
    in.fail(fmt::format("'{}' (homogeneous or n-dimensional OFF) is not supported; use 3D OFF", keyword));
  if (extra < 0) in.fail(fmt::format("expected the header 'OFF', found '{}'", keyword));
  std::string_view token;
  if (in.line_has_more()) {
    const std::string_view peek = in.rest_of_line();
    if (peek.find("BINARY") != std::string_view::npos) in.fail("binary OFF is not supported; use ASCII OFF");
  } else if (!in.next_line()) {
    in.fail("unexpected end of file: expected the vertex, face and edge counts");
  }
  const long long nv = in.expect_integer("the vertex count");
  const long long nf = in.expect_integer("the face count");
  if (in.next_token(token)) in.parse_integer(token, "the edge count");
  if (in.line_has_more()) in.fail(fmt::format("unexpected '{}' after the counts", in.rest_of_line()));
  // Counts are checked against the bytes that follow before anything is allocated: the smallest vertex
  // is "0 0 0\n" (6 bytes), the smallest face "3 0 0 0" (7 bytes).
  const std::string where = fmt::format("{}: line {}", name, in.line_number());
  require_room(nv, 6, in.bytes_left(), "vertices", where);
  require_room(nf, 7, in.bytes_left() - static_cast<std::size_t>(nv) * 6, "faces", where);

  RawMesh raw;
  raw.xyz.reserve(static_cast<std::size_t>(nv) * 3);
  for (long long v = 0; v < nv; ++v) {
    if (!in.next_line()) in.fail(fmt::format("unexpected end of file: the header announces {} vertices, found {}", nv, v));
    for (int k = 0; k < 3; ++k)
      raw.xyz.push_back(in.expect_double([&] { return fmt::format("coordinate {} of vertex {}", "xyz"[k], v); }));
    // Normals, a colour and texture coordinates may follow, in that order; they must still be numbers.
    double after[9];
    int values = 0;
    while (in.next_token(token)) {
      const double x = in.parse_double(token, [&] { return fmt::format("value {} after the coordinates of vertex {}", values + 4, v); });
      if (values < 9) after[values] = x;
      ++values;
    }
    if (values < extra || (!colours && values > extra) || (colours && values > extra + 4))
      in.fail(fmt::format("vertex {} has {} values after x y z; '{}' expects {}{}", v, values, keyword, extra,
                          colours ? " plus 3 or 4 colour values" : ""));
    // 3 or 4 values are RGB(A); 1 or 2 index Geomview's colour map, which the file does not hold.
    const int colour_values = values - extra;
    if (colour_values == 1 || colour_values == 2) add_extra(raw.extras, "vertex colour map indices", 1);
    if (colours) add_colour(raw.rgb, static_cast<std::size_t>(v), colour_values >= 3 ? after + (normals ? 3 : 0) : nullptr);
  }
  if (normals) add_extra(raw.extras, "normals", static_cast<std::size_t>(nv));
  if (keyword.starts_with("ST")) add_extra(raw.extras, "texture coordinates", static_cast<std::size_t>(nv));
  for (long long f = 0; f < nf; ++f) {
    if (!in.next_line()) in.fail(fmt::format("unexpected end of file: the header announces {} faces, found {}", nf, f));
    const long long corners = in.expect_integer([&] { return fmt::format("the corner count of face {}", f); });
    if (corners < 3) in.fail(fmt::format("face {} has {} corners (a face needs at least 3)", f, corners));
    if (corners > nv) in.fail(fmt::format("face {} has {} corners but the file has {} vertices", f, corners, nv));
    raw.begin_polygon();
    for (long long k = 0; k < corners; ++k) {
      const long long index = in.expect_integer([&] { return fmt::format("vertex index {} of face {}", k, f); });
      if (index < 0 || index >= nv)
        in.fail(fmt::format("face {}: vertex index {} is out of range (the file has {} vertices)", f, index, nv));
      raw.polygon_indices.push_back(static_cast<int>(index));
    }
    // 3 or 4 values are RGB(A) (more are read as RGBA and the rest ignored); 1 or 2 index the colour map.
    double colour[4];
    int values = 0;
    for (; in.next_token(token); ++values) {
      const double x = in.parse_double(token, [&] { return fmt::format("colour value of face {}", f); });
      if (values < 4) colour[values] = x;
    }
    if (values == 1 || values == 2) add_extra(raw.extras, "face colour map indices", 1);
    add_colour(raw.face_rgb, static_cast<std::size_t>(f), values >= 3 ? colour : nullptr);
  }
  if (in.next_line())
    in.fail(fmt::format("unexpected data after the last face (the header announces {} vertices and {} faces)", nv, nf));
  return finish_mesh(std::move(raw), name);
}

std::string rewrite_off(const std::string& bytes, const std::string& name, PoseToWrite& pose) {
  TextLines in(bytes, name);  // the file was read when it was loaded: its structure is known to be sound
  in.next_line();
  bool colours = false, normals = false;
  extra_vertex_values(in.expect_token("the OFF header"), colours, normals);
  if (!in.line_has_more()) in.next_line();
  const long long nv = in.expect_integer("the vertex count");
  pose.require_vertices(nv, name);
  Splice out(bytes);
  for (int v = 0; v < static_cast<int>(nv); ++v) {
    in.next_line();
    for (int k = 0; k < 3; ++k) out.replace_number(in.expect_token("a coordinate"), pose.positions()(v, k));
    if (!normals) continue;
    // The normal (Geomview: right after x y z), read whole before it is turned.
    std::string_view token[3];
    Eigen::Vector3d n;
    for (int k = 0; k < 3; ++k) n[k] = in.parse_double(token[k] = in.expect_token("a normal"), "a normal");
    const Eigen::Vector3d turned = pose.turn(n, pose.rotation(v));
    for (int k = 0; k < 3; ++k) out.replace_number(token[k], turned[k]);
  }
  return out.finish();
}

}  // namespace arap::io
