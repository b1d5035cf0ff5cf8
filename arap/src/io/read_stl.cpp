// STL, binary (80-byte header, a triangle count, 50 bytes a triangle) and ASCII ("solid ... endsolid").
// STL stores each triangle's corners separately; equal corners are welded into one vertex, so the mesh
// is connected and indexable.
#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <unordered_map>

#include "raw_mesh.h"
#include "text_lines.h"

namespace arap::io {

namespace {

// Welds corners with bitwise-equal coordinates (after folding -0 into +0).
class Welder {
 public:
  explicit Welder(RawMesh& raw) : raw_(raw) {}
  int add(double x, double y, double z) {
    const Key key{x + 0.0, y + 0.0, z + 0.0};
    const auto [it, inserted] = index_.try_emplace(key, static_cast<int>(raw_.vertex_count()));
    if (inserted) raw_.xyz.insert(raw_.xyz.end(), {key.x, key.y, key.z});
    else ++raw_.welded_vertices;
    return it->second;
  }

 private:
  struct Key {
    double x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = 1469598103934665603ull;
      for (double d : {k.x, k.y, k.z}) h = (h ^ std::bit_cast<std::uint64_t>(d)) * 1099511628211ull;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };
  RawMesh& raw_;
  std::unordered_map<Key, int, Hash> index_;
};

float load_le_float(const char* p) {
  std::uint32_t u;
  std::memcpy(&u, p, 4);
  if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap32(u);
  return std::bit_cast<float>(u);
}

LoadedMesh read_binary_stl(const std::string& bytes, const std::string& name, std::uint32_t count) {
  RawMesh raw;
  Welder weld(raw);
  raw.polygon_indices.reserve(std::size_t{count} * 3);
  for (std::uint32_t t = 0; t < count; ++t) {
    const std::size_t base = 84 + std::size_t{t} * 50;
    raw.begin_polygon();
    for (int c = 0; c < 3; ++c) {
      double p[3];
      for (int k = 0; k < 3; ++k) {
        const std::size_t at = base + 12 + static_cast<std::size_t>(c) * 12 + static_cast<std::size_t>(k) * 4;
        p[k] = load_le_float(bytes.data() + at);
        if (!std::isfinite(p[k]))
          throw Error(fmt::format("{}: byte {}: coordinate {} of corner {} of triangle {} is {} (must be finite)", name, at,
                                  "xyz"[k], c, t, p[k]));
      }
      raw.polygon_indices.push_back(weld.add(p[0], p[1], p[2]));
    }
  }
  return finish_mesh(std::move(raw), name);
}

LoadedMesh read_ascii_stl(const std::string& bytes, const std::string& name) {
  require_text(bytes, name);
  TextLines in(bytes, name, '\0');
  RawMesh raw;
  Welder weld(raw);
  auto keyword = [&](std::string_view expected) {
    if (!in.line_has_more() && !in.next_line()) in.fail(fmt::format("unexpected end of file: expected '{}'", expected));
    const std::string_view token = in.expect_token(expected);
    if (token != expected) in.fail(fmt::format("expected '{}', found '{}'", expected, token));
  };
  in.next_line();
  keyword("solid");
  in.rest_of_line();  // the solid's name
  while (true) {
    if (!in.next_line()) in.fail("unexpected end of file: expected 'facet' or 'endsolid'");
    const std::string_view token = in.expect_token("'facet' or 'endsolid'");
    if (token == "endsolid") {
      if (!in.next_line()) break;
      keyword("solid");  // another solid follows
      continue;
    }
    if (token != "facet") in.fail(fmt::format("expected 'facet' or 'endsolid', found '{}'", token));
    keyword("normal");
    for (int k = 0; k < 3; ++k) in.expect_double([&] { return fmt::format("normal component {}", "xyz"[k]); });
    in.next_line();
    keyword("outer");
    keyword("loop");
    raw.begin_polygon();
    for (int c = 0; c < 3; ++c) {
      in.next_line();
      keyword("vertex");
      double p[3];
      for (int k = 0; k < 3; ++k) p[k] = in.expect_double([&] { return fmt::format("coordinate {} of a vertex", "xyz"[k]); });
      raw.polygon_indices.push_back(weld.add(p[0], p[1], p[2]));
    }
    in.next_line();
    keyword("endloop");
    in.next_line();
    keyword("endfacet");
  }
  return finish_mesh(std::move(raw), name);
}

}  // namespace

LoadedMesh read_stl(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw Error(fmt::format("{}: the file is empty", name));
  const bool says_solid = bytes.compare(0, 5, "solid") == 0;
  if (bytes.size() >= 84) {
    std::uint32_t count;
    std::memcpy(&count, bytes.data() + 80, 4);
    if constexpr (std::endian::native == std::endian::big) count = __builtin_bswap32(count);
    const unsigned long long expected = 84ull + 50ull * count;
    if (expected == bytes.size()) return read_binary_stl(bytes, name, count);
    if (!says_solid)
      throw Error(fmt::format("{}: binary STL announces {} triangles ({} bytes) but the file has {} bytes", name, count, expected,
                              bytes.size()));
  } else if (!says_solid) {
    throw Error(
        fmt::format("{}: {} bytes is too short for a binary STL (84 bytes of header) and it does not start with "
                    "'solid'",
                    name, bytes.size()));
  }
  return read_ascii_stl(bytes, name);
}

}  // namespace arap::io
