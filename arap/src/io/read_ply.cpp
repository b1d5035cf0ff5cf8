// PLY, ASCII and binary (either endian): a text header of elements and properties, then the body.
// Reads x, y, z of "vertex" (any scalar type), its red, green, blue where it has them, and "vertex_indices"
// (or "vertex_index") of "face" (any list type); every other element and property is parsed and skipped.
// rewrite_ply writes a pose into a copy of the file (splice.h).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "raw_mesh.h"
#include "splice.h"
#include "text_lines.h"

namespace arap::io {

namespace {

enum class Scalar { i8, u8, i16, u16, i32, u32, f32, f64 };

bool scalar_from_name(std::string_view s, Scalar& out) {
  struct Entry {
    std::string_view name;
    Scalar type;
  };
  static constexpr Entry table[] = {
      {"char", Scalar::i8},   {"int8", Scalar::i8},     {"uchar", Scalar::u8},   {"uint8", Scalar::u8},
      {"short", Scalar::i16}, {"int16", Scalar::i16},   {"ushort", Scalar::u16}, {"uint16", Scalar::u16},
      {"int", Scalar::i32},   {"int32", Scalar::i32},   {"uint", Scalar::u32},   {"uint32", Scalar::u32},
      {"float", Scalar::f32}, {"float32", Scalar::f32}, {"double", Scalar::f64}, {"float64", Scalar::f64}};
  for (const Entry& e : table)
    if (e.name == s) {
      out = e.type;
      return true;
    }
  return false;
}

std::size_t scalar_size(Scalar t) {
  switch (t) {
    case Scalar::i8:
    case Scalar::u8: return 1;
    case Scalar::i16:
    case Scalar::u16: return 2;
    case Scalar::i32:
    case Scalar::u32:
    case Scalar::f32: return 4;
    case Scalar::f64: return 8;
  }
  return 0;
}

bool is_integer(Scalar t) { return t != Scalar::f32 && t != Scalar::f64; }

struct Property {
  std::string name;
  Scalar type = Scalar::f32;
  bool list = false;
  Scalar count_type = Scalar::u8;
};

struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> properties;
  std::size_t min_bytes(bool binary) const {  // the least an element can take in the body
    std::size_t n = 0;
    for (const Property& p : properties) n += binary ? scalar_size(p.list ? p.count_type : p.type) : 2;
    return std::max<std::size_t>(n, 1);
  }
};

enum class Encoding { ascii, little, big };

// Reads body values in binary, with every read bounds-checked against the end of the file.
class BinaryBody {
 public:
  BinaryBody(std::string_view bytes, std::size_t start, bool big_endian, const std::string& name)
      : bytes_(bytes), pos_(start), swap_(big_endian != (std::endian::native == std::endian::big)), name_(name) {}

  double read(Scalar t) {  // the caller has checked that the bytes are there
    const std::size_t n = scalar_size(t);
    unsigned char b[8];
    std::memcpy(b, bytes_.data() + pos_, n);
    if (swap_) std::reverse(b, b + n);
    pos_ += n;
    switch (t) {
      case Scalar::i8: return static_cast<std::int8_t>(b[0]);
      case Scalar::u8: return b[0];
      case Scalar::i16: return load<std::int16_t>(b);
      case Scalar::u16: return load<std::uint16_t>(b);
      case Scalar::i32: return load<std::int32_t>(b);
      case Scalar::u32: return load<std::uint32_t>(b);
      case Scalar::f32: return load<float>(b);
      case Scalar::f64: return load<double>(b);
    }
    return 0.0;
  }
  std::size_t position() const { return pos_; }
  std::size_t left() const { return bytes_.size() - pos_; }
  [[noreturn]] void fail(std::size_t at, std::string_view what) const {
    throw Error(fmt::format("{}: byte {}: {}", name_, at, what));
  }

 private:
  template <class T>
  static double load(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof v);
    return static_cast<double>(v);
  }
  std::string_view bytes_;
  std::size_t pos_;
  bool swap_;
  const std::string& name_;
};

// One interface over the two kinds of body, so the element loop below is written once.
class BodyReader {
 public:
  BodyReader(const std::string& bytes, std::size_t start, Encoding enc, const std::string& name, std::size_t header_lines)
      : enc_(enc),
        bytes_(bytes),
        binary_(bytes, start, enc == Encoding::big, name),
        text_(std::string_view(bytes).substr(start), name, '\0', header_lines + 1) {}

  // Starts an element record (a line in ASCII).
  template <class What>
  void begin(const What& what) {
    if (enc_ == Encoding::ascii && !text_.next_line()) fail(fmt::format("unexpected end of file: expected {}", what()));
    at_ = enc_ == Encoding::ascii ? 0 : binary_.position();
  }
  template <class What>
  void end(const What& what) {
    if (enc_ == Encoding::ascii && text_.line_has_more()) fail(fmt::format("{} has more values than its properties", what()));
  }
  template <class What>
  double value(Scalar t, const What& what) {
    if (enc_ != Encoding::ascii) {
      const std::size_t at = binary_.position();
      if (binary_.left() < scalar_size(t)) binary_.fail(at, fmt::format("unexpected end of file while reading {}", what()));
      const double v = binary_.read(t);
      if (!std::isfinite(v)) binary_.fail(at, fmt::format("{} is {} (values must be finite)", what(), v));
      last_ = std::string_view(bytes_).substr(at, scalar_size(t));
      return v;
    }
    const std::string_view token = text_.expect_token(what);
    last_ = token;
    return is_integer(t) ? static_cast<double>(text_.parse_integer(token, what)) : text_.parse_double(token, what);
  }
  // The bytes of the value read last (a token in ASCII), within the file.
  std::string_view last() const { return last_; }
  void finish() {
    if (enc_ == Encoding::ascii ? text_.next_line() : binary_.left() > 0)
      fail("unexpected data after the last element announced by the header");
  }
  [[noreturn]] void fail(std::string_view what) const {
    if (enc_ == Encoding::ascii) text_.fail(what);
    binary_.fail(at_, what);
  }
  std::size_t bytes_left() const { return enc_ == Encoding::ascii ? text_.bytes_left() : binary_.left(); }

 private:
  Encoding enc_;
  std::string_view bytes_;
  BinaryBody binary_;
  TextLines text_;
  std::size_t at_ = 0;
  std::string_view last_;
};

struct Header {
  Encoding enc = Encoding::ascii;
  std::vector<Element> elements;
  std::size_t body = 0;   // the body's first byte
  std::size_t lines = 0;  // the header's lines
  std::vector<std::string> warnings;
};

Header read_header(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw Error(fmt::format("{}: the file is empty", name));
  const std::size_t header_end = bytes.find("end_header");
  if (bytes.compare(0, 3, "ply") != 0) throw Error(fmt::format("{}: line 1: expected the magic 'ply'", name));
  if (header_end == std::string::npos) throw Error(fmt::format("{}: no 'end_header' line: the header is truncated", name));
  Header h;
  h.body = bytes.find('\n', header_end);
  h.body = h.body == std::string::npos ? bytes.size() : h.body + 1;
  require_text(std::string_view(bytes).substr(0, h.body), name);

  TextLines header(std::string_view(bytes).substr(0, h.body), name, '\0');
  header.next_line();
  if (header.expect_token("the magic 'ply'") != "ply" || header.line_has_more()) header.fail("expected the magic 'ply'");
  bool have_format = false;
  while (header.next_line()) {
    const std::string_view key = header.expect_token("a header keyword");
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") break;
    if (key == "format") {
      const std::string_view f = header.expect_token("the format");
      if (f == "ascii") h.enc = Encoding::ascii;
      else if (f == "binary_little_endian") h.enc = Encoding::little;
      else if (f == "binary_big_endian") h.enc = Encoding::big;
      else header.fail(fmt::format("unknown format '{}'", f));
      if (header.expect_token("the format version") != "1.0") header.fail("only PLY version 1.0 is supported");
      have_format = true;
    } else if (key == "element") {
      Element e;
      e.name = header.expect_token("the element name");
      e.count = header.expect_integer(fmt::format("the count of element '{}'", e.name));
      h.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (h.elements.empty()) header.fail("a property before any element");
      Property p;
      std::string_view type = header.expect_token("the property type");
      if (type == "list") {
        p.list = true;
        const std::string_view count = header.expect_token("the list count type");
        if (!scalar_from_name(count, p.count_type) || !is_integer(p.count_type))
          header.fail(fmt::format("'{}' is not an integer type for a list count", count));
        type = header.expect_token("the list item type");
      }
      if (!scalar_from_name(type, p.type)) header.fail(fmt::format("unknown property type '{}'", type));
      p.name = header.expect_token("the property name");
      h.elements.back().properties.push_back(std::move(p));
    } else {
      // Blender 2.4x writes "Created by Blender3D ..." without "comment"; other readers skip such lines.
      // A line that mattered would leave the body unlike the declared elements, which fails below.
      std::string_view rest = header.line_has_more() ? header.rest_of_line() : std::string_view{};
      while (!rest.empty() && std::isspace(static_cast<unsigned char>(rest.back()))) rest.remove_suffix(1);  // a CR
      h.warnings.push_back(fmt::format("{}: line {}: skipped the header line '{}{}{}', which is not PLY", name,
                                     header.line_number(), key, rest.empty() ? "" : " ", rest));
      continue;
    }
    if (header.line_has_more()) header.fail(fmt::format("unexpected '{}' at the end of the line", header.rest_of_line()));
  }
  if (!have_format) header.fail("the header has no 'format' line");

  h.lines = header.line_number();
  return h;
}

// The vertex element and the slots of its coordinates and, where it has all three, its normal.
struct VertexLayout {
  const Element* vertex = nullptr;
  int xyz[3] = {-1, -1, -1};
  int normal[3] = {-1, -1, -1};  // nx, ny, nz where all three are scalars
  int colour[3] = {-1, -1, -1};  // red, green, blue (or diffuse_red..., or r, g, b) where all three are scalars
  float colour_range = 0;        // the largest value of the colours' type where it is an integer (uchar: 255)
};

// The largest value of an integer type (0 for the floats: their range is the data's).
float integer_range(Scalar t) {
  switch (t) {
    case Scalar::i8: return 127.0f;
    case Scalar::u8: return 255.0f;
    case Scalar::i16: return 32767.0f;
    case Scalar::u16: return 65535.0f;
    case Scalar::i32: return 2147483647.0f;
    case Scalar::u32: return 4294967295.0f;
    case Scalar::f32:
    case Scalar::f64: return 0.0f;
  }
  return 0.0f;
}

// The slots of an element's red, green and blue (or diffuse_red..., or r, g, b) where all three are
// scalars, else -1; returns their integer range (integer_range).
float colour_slots(const Element& e, int (&slot)[3]) {
  slot[0] = slot[1] = slot[2] = -1;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const Property& p = e.properties[i];
    for (int k = 0; k < 3 && !p.list; ++k) {
      for (const char* prefix : {"", "diffuse_"})
        if (p.name == std::string(prefix) + std::array{"red", "green", "blue"}[k]) slot[k] = static_cast<int>(i);
      if (p.name == std::string(1, "rgb"[k])) slot[k] = static_cast<int>(i);
    }
  }
  if (slot[0] < 0 || slot[1] < 0 || slot[2] < 0) {
    slot[0] = slot[1] = slot[2] = -1;
    return 0;
  }
  return integer_range(e.properties[static_cast<std::size_t>(slot[0])].type);
}

VertexLayout vertex_layout(const Header& h, const std::string& name) {
  VertexLayout l;
  for (const Element& e : h.elements)
    if (e.name == "vertex") l.vertex = &e;
  if (l.vertex == nullptr) throw Error(fmt::format("{}: the header declares no 'vertex' element", name));
  for (std::size_t i = 0; i < l.vertex->properties.size(); ++i) {
    const Property& p = l.vertex->properties[i];
    for (int k = 0; k < 3; ++k) {
      if (p.name == std::string(1, "xyz"[k])) {
        if (p.list) throw Error(fmt::format("{}: vertex property '{}' is a list", name, p.name));
        l.xyz[k] = static_cast<int>(i);
      }
      if (p.name == std::string("n") + "xyz"[k] && !p.list) l.normal[k] = static_cast<int>(i);
    }
  }
  l.colour_range = colour_slots(*l.vertex, l.colour);
  for (int k = 0; k < 3; ++k)
    if (l.xyz[k] < 0) throw Error(fmt::format("{}: the vertex element has no '{}' property", name, "xyz"[k]));
  if (l.normal[0] < 0 || l.normal[1] < 0 || l.normal[2] < 0) l.normal[0] = l.normal[1] = l.normal[2] = -1;
  return l;
}

// `v` as the file stores a value of type `t`: integers rounded and held to the type's range; binary floats
// at the type's precision. An ASCII number has no width, so it keeps the double (a float reader rounds it
// as it would have), and the rest pose written back reads as the same mesh.
std::string encode_value(Scalar t, double v, Encoding enc) {
  std::string out;
  const auto put = [&](auto x) {
    if (enc == Encoding::ascii) {
      put_shortest(out, x);
      return;
    }
    char b[sizeof x];
    std::memcpy(b, &x, sizeof x);
    if ((enc == Encoding::big) != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof x);
    out.append(b, sizeof x);
  };
  const auto integer = [&](auto type) {
    using T = decltype(type);
    const double held = std::clamp(std::round(v), static_cast<double>(std::numeric_limits<T>::min()),
                                   static_cast<double>(std::numeric_limits<T>::max()));
    if (enc == Encoding::ascii) put(static_cast<long long>(held));
    else put(static_cast<T>(held));
  };
  switch (t) {
    case Scalar::i8: integer(std::int8_t{}); break;
    case Scalar::u8: integer(std::uint8_t{}); break;
    case Scalar::i16: integer(std::int16_t{}); break;
    case Scalar::u16: integer(std::uint16_t{}); break;
    case Scalar::i32: integer(std::int32_t{}); break;
    case Scalar::u32: integer(std::uint32_t{}); break;
    case Scalar::f32: {
      if (enc == Encoding::ascii) {
        put(v);
        break;
      }
      const double most = std::numeric_limits<float>::max();
      put(static_cast<float>(std::clamp(v, -most, most)));
      break;
    }
    case Scalar::f64: put(v); break;
  }
  return out;
}

// What the elements hold beyond the vertices' x y z and the faces' indices, by property name.
std::vector<FileExtra> ply_extras(const Header& h, const Element* vertex, const Element* face, bool colours_read,
                                  bool face_colours_read) {
  const auto in = [](std::string_view name, std::initializer_list<std::string_view> names) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  std::vector<FileExtra> extras;
  for (const Element& e : h.elements) {
    const auto count = static_cast<std::size_t>(e.count);
    if (&e != vertex && &e != face) {
      add_extra(extras, fmt::format("element '{}'", e.name), count);
      continue;
    }
    std::vector<std::string> seen;  // a category once per element, not once per property
    for (const Property& p : e.properties) {
      std::string what;
      if (&e == vertex) {
        if (in(p.name, {"x", "y", "z"})) continue;
        if (in(p.name, {"nx", "ny", "nz"})) what = "normals";
        else if (in(p.name, {"red", "green", "blue", "alpha", "r", "g", "b", "a", "diffuse_red", "diffuse_green", "diffuse_blue"})) {
          if (colours_read) continue;
          what = "vertex colours";
        }
        else if (in(p.name, {"u", "v", "s", "t", "texture_u", "texture_v", "texture_s", "texture_t"})) what = "texture coordinates";
        else what = fmt::format("vertex property '{}'", p.name);
      } else {
        if (in(p.name, {"vertex_indices", "vertex_index"})) continue;
        if (in(p.name, {"texcoord", "texcoords"})) what = "texture coordinates (per corner)";
        else if (in(p.name, {"red", "green", "blue", "alpha", "r", "g", "b", "a", "diffuse_red", "diffuse_green", "diffuse_blue"})) {
          if (face_colours_read) continue;
          what = "face colours";
        }
        else what = fmt::format("face property '{}'", p.name);
      }
      if (std::find(seen.begin(), seen.end(), what) != seen.end()) continue;
      seen.push_back(what);
      add_extra(extras, what, count);
    }
  }
  return extras;
}

}  // namespace

LoadedMesh read_ply(const std::string& bytes, const std::string& name) {
  const Header h = read_header(bytes, name);
  const Encoding enc = h.enc;
  const std::vector<Element>& elements = h.elements;
  const VertexLayout layout = vertex_layout(h, name);
  const Element* vertex = layout.vertex;
  const int* xyz_slot = layout.xyz;
  const Element* face = nullptr;
  for (const Element& e : elements)
    if (e.name == "face") face = &e;
  int index_slot = -1;
  if (face != nullptr)
    for (std::size_t i = 0; i < face->properties.size(); ++i)
      if (face->properties[i].name == "vertex_indices" || face->properties[i].name == "vertex_index") {
        if (!face->properties[i].list || !is_integer(face->properties[i].type))
          throw Error(fmt::format("{}: face property '{}' must be a list of integers", name, face->properties[i].name));
        index_slot = static_cast<int>(i);
      }
  if (face != nullptr && index_slot < 0) throw Error(fmt::format("{}: the face element has no 'vertex_indices' list", name));

  BodyReader in(bytes, h.body, enc, name, h.lines);
  std::size_t room = in.bytes_left();
  for (const Element& e : elements) {
    require_room(e.count, e.min_bytes(enc != Encoding::ascii), room, fmt::format("'{}' elements", e.name),
                 fmt::format("{}: element '{}'", name, e.name));
    room -= static_cast<std::size_t>(e.count) * e.min_bytes(enc != Encoding::ascii);
  }

  RawMesh raw;
  const bool colours = layout.colour[0] >= 0;
  int face_colour[3] = {-1, -1, -1};
  if (face != nullptr) raw.face_colour_range = colour_slots(*face, face_colour);
  raw.extras = ply_extras(h, vertex, face, colours, face_colour[0] >= 0);
  if (face_colour[0] >= 0) raw.face_rgb.reserve(static_cast<std::size_t>(face->count) * 3);
  const long long nv = vertex->count;
  raw.xyz.resize(static_cast<std::size_t>(nv) * 3);
  if (colours) raw.rgb.resize(static_cast<std::size_t>(nv) * 3), raw.colour_range = layout.colour_range;
  for (const Element& e : elements) {
    const bool is_vertex = &e == vertex, is_face = &e == face;
    for (long long i = 0; i < e.count; ++i) {
      const auto record = [&] { return fmt::format("{} {}", e.name, i); };
      in.begin(record);
      double face_rgb[3] = {0, 0, 0};
      for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
        const Property& p = e.properties[pi];
        if (!p.list) {
          const double v = in.value(p.type, [&] { return fmt::format("property '{}' of {}", p.name, record()); });
          if (is_vertex)
            for (int k = 0; k < 3; ++k) {
              if (xyz_slot[k] == static_cast<int>(pi)) raw.xyz[static_cast<std::size_t>(i) * 3 + k] = v;
              if (layout.colour[k] == static_cast<int>(pi)) raw.rgb[static_cast<std::size_t>(i) * 3 + k] = static_cast<float>(v);
            }
          if (is_face)
            for (int k = 0; k < 3; ++k)
              if (face_colour[k] == static_cast<int>(pi)) face_rgb[k] = v;
          continue;
        }
        const double count =
            in.value(p.count_type, [&] { return fmt::format("the length of list '{}' of {}", p.name, record()); });
        if (count < 0) in.fail(fmt::format("{}: list '{}' has negative length {}", record(), p.name, count));
        const bool indices = is_face && static_cast<int>(pi) == index_slot;
        if (indices) {
          if (count < 3) in.fail(fmt::format("{} has {} corners (a face needs at least 3)", record(), count));
          if (count > static_cast<double>(nv))
            in.fail(fmt::format("{} has {} corners but the file has {} vertices", record(), count, nv));
          raw.begin_polygon();
        }
        for (long long k = 0; k < static_cast<long long>(count); ++k) {
          const double v = in.value(p.type, [&] { return fmt::format("item {} of list '{}' of {}", k, p.name, record()); });
          if (!indices) continue;
          if (v < 0 || v >= static_cast<double>(nv))
            in.fail(fmt::format("{}: vertex index {} is out of range (the file has {} vertices)", record(), v, nv));
          raw.polygon_indices.push_back(static_cast<int>(v));
        }
      }
      if (is_face && face_colour[0] >= 0) raw.face_rgb.insert(raw.face_rgb.end(), face_rgb, face_rgb + 3);
      in.end(record);
    }
  }
  in.finish();
  LoadedMesh loaded = finish_mesh(std::move(raw), name);
  loaded.report.warnings.insert(loaded.report.warnings.begin(), h.warnings.begin(), h.warnings.end());
  return loaded;
}

std::string rewrite_ply(const std::string& bytes, const std::string& name, PoseToWrite& pose) {
  const Header h = read_header(bytes, name);
  const VertexLayout l = vertex_layout(h, name);
  pose.require_vertices(l.vertex->count, name);
  const bool normals = l.normal[0] >= 0;
  BodyReader in(bytes, h.body, h.enc, name, h.lines);
  Splice out(bytes);
  std::vector<std::pair<std::string_view, std::string>> edits;  // a record's, in the file's order
  for (const Element& e : h.elements) {
    const bool is_vertex = &e == l.vertex;
    for (long long i = 0; i < e.count; ++i) {
      const auto record = [&] { return fmt::format("{} {}", e.name, i); };
      const int v = static_cast<int>(i);
      in.begin(record);
      edits.clear();
      Eigen::Vector3d normal;
      std::string_view normal_at[3];
      for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
        const Property& p = e.properties[pi];
        if (p.list) {
          const double count = in.value(p.count_type, record);
          for (long long k = 0; k < static_cast<long long>(count); ++k) in.value(p.type, record);
          continue;
        }
        const double value = in.value(p.type, record);
        if (!is_vertex) continue;
        for (int k = 0; k < 3; ++k) {
          if (l.xyz[k] == static_cast<int>(pi)) edits.emplace_back(in.last(), encode_value(p.type, pose.positions()(v, k), h.enc));
          if (l.normal[k] == static_cast<int>(pi)) normal[k] = value, normal_at[k] = in.last();
        }
      }
      in.end(record);
      if (!is_vertex) continue;
      if (normals) {
        const Eigen::Vector3d turned = pose.turn(normal, pose.rotation(v));
        for (int k = 0; k < 3; ++k)
          edits.emplace_back(normal_at[k], encode_value(e.properties[static_cast<std::size_t>(l.normal[k])].type, turned[k], h.enc));
      }
      std::sort(edits.begin(), edits.end(), [](const auto& a, const auto& b) { return a.first.data() < b.first.data(); });
      for (const auto& [at, with] : edits) out.replace(at, with);
    }
    if (is_vertex) break;  // what follows the vertices is copied as it is
  }
  return out.finish();
}

}  // namespace arap::io
