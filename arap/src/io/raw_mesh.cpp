#include "raw_mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "arap/error.h"

namespace arap::io {

namespace {

bool degenerate(const RawMesh& raw, int a, int b, int c) {
  if (a == b || b == c || a == c) return true;
  const double* pa = &raw.xyz[3 * static_cast<std::size_t>(a)];
  const double* pb = &raw.xyz[3 * static_cast<std::size_t>(b)];
  const double* pc = &raw.xyz[3 * static_cast<std::size_t>(c)];
  double u[3], v[3], w[3];
  for (int k = 0; k < 3; ++k) {
    u[k] = pb[k] - pa[k];
    v[k] = pc[k] - pa[k];
    w[k] = pc[k] - pb[k];
  }
  const double cx = u[1] * v[2] - u[2] * v[1];
  const double cy = u[2] * v[0] - u[0] * v[2];
  const double cz = u[0] * v[1] - u[1] * v[0];
  const double area2 = cx * cx + cy * cy + cz * cz;  // (2 * area)^2
  auto len2 = [](const double* d) { return d[0] * d[0] + d[1] * d[1] + d[2] * d[2]; };
  const double longest2 = std::max({len2(u), len2(v), len2(w)});
  // Zero area up to rounding: |u x v| is below 1e-14 of the longest edge squared.
  return area2 <= 1e-28 * longest2 * longest2;
}

}  // namespace

void add_colour(std::vector<float>& rgb, std::size_t index, const double* colour) {
  constexpr float none = std::numeric_limits<float>::quiet_NaN();
  if (colour == nullptr && rgb.empty()) return;
  rgb.resize(3 * index, none);  // the elements before the first coloured one have none
  for (int k = 0; k < 3; ++k) rgb.push_back(colour != nullptr ? static_cast<float>(colour[k]) : none);
}

namespace {

// `rgb` (of n elements) on [0, 1], white where an element has none (tinyobjloader's and MeshLab's choice).
Colours finish_colours(const std::vector<float>& rgb, float range, std::size_t n) {
  Colours out;
  if (rgb.empty()) return out;
  if (range == 0) {
    float most = 0;
    for (float c : rgb)
      if (c > most) most = c;
    range = most > 1 ? 255.0f : 1.0f;
  }
  out.resize(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    const float c = i < rgb.size() ? rgb[i] : std::numeric_limits<float>::quiet_NaN();
    out.data()[i] = std::isnan(c) ? 1.0f : std::clamp(c / range, 0.0f, 1.0f);
  }
  return out;
}

}  // namespace

void add_extra(std::vector<FileExtra>& extras, std::string_view what, std::size_t count) {
  if (count == 0) return;
  for (FileExtra& e : extras)
    if (e.what == what) {
      e.count += count;
      return;
    }
  extras.push_back({std::string(what), count});
}

void require_room(long long count, std::size_t min_bytes, std::size_t bytes_left, std::string_view what,
                  const std::string& where) {
  if (count < 0) throw Error(fmt::format("{}: negative {} count {}", where, what, count));
  if (count > max_element_count)
    throw Error(fmt::format("{}: {} count {} is larger than arap supports ({})", where, what, count, max_element_count));
  const auto needed = static_cast<unsigned long long>(count) * min_bytes;
  if (needed > bytes_left)
    throw Error(
        fmt::format("{}: the header announces {} {} (at least {} bytes) but only {} bytes follow: the file "
                    "is truncated or the count is wrong",
                    where, count, what, needed, bytes_left));
}

LoadedMesh finish_mesh(RawMesh raw, const std::string& name) {
  LoadedMesh out;
  LoadReport& report = out.report;
  report.faces_read = raw.polygon_starts.size();
  report.welded_vertices = raw.welded_vertices;
  const std::size_t n = raw.vertex_count();
  if (n == 0) throw Error(fmt::format("{}: the file has no vertices", name));
  if (raw.polygon_starts.empty()) throw Error(fmt::format("{}: the file has no faces (no triangles to deform)", name));

  std::vector<int> tris;
  std::vector<std::size_t> polygon_of;  // each triangle's polygon, for its colour
  std::vector<float> uvs;                // each triangle's corners' texture coordinates, where there are some
  tris.reserve(raw.polygon_indices.size() * 3);
  for (std::size_t p = 0; p < raw.polygon_starts.size(); ++p) {
    const std::size_t begin = raw.polygon_starts[p];
    const std::size_t end = p + 1 < raw.polygon_starts.size() ? raw.polygon_starts[p + 1] : raw.polygon_indices.size();
    for (std::size_t k = begin + 1; k + 1 < end; ++k) {
      const int a = raw.polygon_indices[begin], b = raw.polygon_indices[k], c = raw.polygon_indices[k + 1];
      if (degenerate(raw, a, b, c)) {
        ++report.degenerate_dropped;
        continue;
      }
      tris.insert(tris.end(), {a, b, c});
      polygon_of.push_back(p);
      if (raw.corner_uv.empty()) continue;
      for (const std::size_t corner : {begin, k, k + 1}) uvs.insert(uvs.end(), {raw.corner_uv[2 * corner], raw.corner_uv[2 * corner + 1]});
    }
  }
  std::size_t polygons = 0;
  for (std::size_t p = 0; p < raw.polygon_starts.size(); ++p) {
    const std::size_t end = p + 1 < raw.polygon_starts.size() ? raw.polygon_starts[p + 1] : raw.polygon_indices.size();
    polygons += end - raw.polygon_starts[p] > 3;
  }
  add_extra(raw.extras, "polygons of 4 or more corners", polygons);
  report.extras = std::move(raw.extras);
  if (tris.empty())
    throw Error(
        fmt::format("{}: no triangles left: all {} faces are degenerate (repeated index or zero area)", name, report.faces_read));

  out.colours = finish_colours(raw.rgb, raw.colour_range, n);
  const Colours polygon_colours = finish_colours(raw.face_rgb, raw.face_colour_range, raw.polygon_starts.size());
  if (polygon_colours.rows() > 0) {
    out.face_colours.resize(static_cast<Eigen::Index>(polygon_of.size()), 3);
    for (std::size_t t = 0; t < polygon_of.size(); ++t)
      out.face_colours.row(static_cast<Eigen::Index>(t)) = polygon_colours.row(static_cast<Eigen::Index>(polygon_of[t]));
  }
  if (!uvs.empty()) {
    out.corner_uvs = Eigen::Map<const CornerUvs>(uvs.data(), static_cast<Eigen::Index>(uvs.size() / 6), 6);
    for (Eigen::Index t = 0; t < out.corner_uvs.rows(); ++t)  // a triangle is textured whole or not at all
      if (!out.corner_uvs.row(t).allFinite()) out.corner_uvs.row(t).setConstant(std::nanf(""));
  }
  Mesh& mesh = out.mesh;
  mesh.positions = Eigen::Map<const Positions>(raw.xyz.data(), static_cast<Eigen::Index>(n), 3);
  mesh.triangles = Eigen::Map<const Triangles>(tris.data(), static_cast<Eigen::Index>(tris.size() / 3), 3);

  std::vector<char> used(n, 0);
  for (int v : tris) used[static_cast<std::size_t>(v)] = 1;
  report.unreferenced_vertices = static_cast<std::size_t>(std::count(used.begin(), used.end(), 0));

  if (report.degenerate_dropped > 0)
    report.warnings.push_back(fmt::format("{}: dropped {} degenerate triangle{} (repeated index or zero area)", name,
                                          report.degenerate_dropped, report.degenerate_dropped == 1 ? "" : "s"));
  if (report.unreferenced_vertices > 0)
    report.warnings.push_back(fmt::format("{}: {} vertex{} used by no triangle (kept)", name, report.unreferenced_vertices,
                                          report.unreferenced_vertices == 1 ? " is" : "es are"));
  return out;
}

}  // namespace arap::io
