#include "engine/render/heat_map.h"

#include <fmt/format.h>
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>

#include "shared.h"

namespace engine {

std::array<float, 3> viridis(double t) {
  // matplotlib's viridis at t = 0, 1/8, ..., 1 (#440154 #472d7b #3b528b #2c728e #21918c #28ae80 #5ec962 #addc30 #fde725).
  static constexpr std::uint32_t stops[9] = {0x440154, 0x472d7b, 0x3b528b, 0x2c728e, 0x21918c,
                                             0x28ae80, 0x5ec962, 0xaddc30, 0xfde725};
  if (!(t > 0)) t = 0;  // NaN too
  t = std::min(t, 1.0) * 8.0;
  const int i = std::min(static_cast<int>(t), 7);
  const double f = t - i;
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c) {
    const int shift = 16 - 8 * c;
    const double a = (stops[i] >> shift) & 0xff, b = (stops[i + 1] >> shift) & 0xff;
    out[static_cast<std::size_t>(c)] = static_cast<float>((a + f * (b - a)) / 255.0);
  }
  return out;
}

std::uint32_t coloured_flags(const std::array<float, 3>& rgb) {
  std::uint32_t out = VERTEX_COLOURED;
  for (int c = 0; c < 3; ++c)
    out |= static_cast<std::uint32_t>(std::lround(std::clamp(rgb[static_cast<std::size_t>(c)], 0.0f, 1.0f) * 255.0f))
           << (8 * (c + 1));
  return out;
}

double auto_scale(const std::vector<double>& values) {
  if (values.empty()) return 1e-12;
  std::vector<double> v = values;
  const auto k = v.begin() + static_cast<std::ptrdiff_t>((v.size() - 1) * 99 / 100);
  std::nth_element(v.begin(), k, v.end());
  return std::isfinite(*k) && *k > 1e-12 ? *k : 1e-12;
}

namespace {

// flags[v] |= coloured_flags(colour(v)) for the first n vertices that have no state bit.
template <class Colour>
void colour_free(std::size_t n, std::vector<std::uint32_t>& flags, const Colour& colour) {
  n = std::min(n, flags.size());
  for (std::size_t v = 0; v < n; ++v)
    if ((flags[v] & (VERTEX_FIXED | VERTEX_HANDLE | VERTEX_HOVERED | VERTEX_SELECTED)) == 0) flags[v] |= coloured_flags(colour(v));
}

}  // namespace

void colour_vertices(const std::vector<double>& values, double scale, std::vector<std::uint32_t>& flags) {
  colour_free(values.size(), flags, [&](std::size_t v) { return viridis(values[v] / scale); });
}

void colour_vertices(const arap::Colours& colours, std::vector<std::uint32_t>& flags) {
  colour_free(static_cast<std::size_t>(colours.rows()), flags, [&](std::size_t v) {
    const auto r = static_cast<Eigen::Index>(v);
    return std::array<float, 3>{colours(r, 0), colours(r, 1), colours(r, 2)};
  });
}

void draw_text(std::vector<std::uint8_t>& rgba, std::uint32_t width, std::uint32_t height, int x, int y, int zoom,
               const std::string& text) {
  std::vector<char> buffer(text.size() * 300 + 64);
  const int quads = stb_easy_font_print(0, 0, const_cast<char*>(text.c_str()), nullptr, buffer.data(),
                                        static_cast<int>(buffer.size()));
  const auto* v = reinterpret_cast<const float*>(buffer.data());  // 4 vertices of x, y, z, colour (16 bytes) per quad
  for (int q = 0; q < quads; ++q) {
    const float* a = v + 16 * q;  // corner 0 and 2 are opposite
    const int x0 = x + static_cast<int>(a[0]) * zoom, y0 = y + static_cast<int>(a[1]) * zoom;
    const int x1 = x + static_cast<int>(a[8]) * zoom, y1 = y + static_cast<int>(a[9]) * zoom;
    for (int py = std::max(y0, 0); py < std::min(y1, static_cast<int>(height)); ++py)
      for (int px = std::max(x0, 0); px < std::min(x1, static_cast<int>(width)); ++px) {
        std::uint8_t* p = rgba.data() + 4 * (static_cast<std::size_t>(py) * width + static_cast<std::size_t>(px));
        p[0] = p[1] = p[2] = 255;
        p[3] = 255;
      }
  }
}

void draw_legend(std::vector<std::uint8_t>& rgba, std::uint32_t width, std::uint32_t height, double scale,
                 const std::string& title) {
  if (width < 64 || height < 64 || rgba.size() < 4ull * width * height) return;
  const int zoom = height >= 480 ? 2 : 1;
  const int bar_w = 6 * zoom + 6, bar_h = static_cast<int>(height) * 6 / 10;
  const int x0 = static_cast<int>(width) - bar_w - 12 * zoom - 8 * zoom * 6, y0 = (static_cast<int>(height) - bar_h) / 2;
  for (int y = 0; y < bar_h; ++y) {
    const std::array<float, 3> c = viridis(1.0 - static_cast<double>(y) / (bar_h - 1));
    for (int x = 0; x < bar_w; ++x) {
      std::uint8_t* p = rgba.data() + 4 * (static_cast<std::size_t>(y0 + y) * width + static_cast<std::size_t>(x0 + x));
      for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(std::lround(c[static_cast<std::size_t>(k)] * 255.0f));
      p[3] = 255;
    }
  }
  const int label_x = x0 + bar_w + 4 * zoom;
  draw_text(rgba, width, height, label_x, y0 - 3 * zoom, zoom, fmt::format("{:.3g}", scale));
  draw_text(rgba, width, height, label_x, y0 + bar_h - 4 * zoom, zoom, "0 rigid");
  draw_text(rgba, width, height, std::max(4, x0 - 8 * zoom * static_cast<int>(title.size()) / 2), y0 - 16 * zoom, zoom, title);
}

}  // namespace engine
