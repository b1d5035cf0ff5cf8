#pragma once
// The rigidity heat map's colours: viridis (perceptually uniform, lightness rising from 0 to 1, readable
// by the colour-blind), packed into the per-vertex flags word that both rasters already read, so the map
// needs no buffer or binding of its own; and the legend drawn into an RGBA image (arap render).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "arap/mesh.h"

namespace engine {

// viridis(t) for t in [0, 1] (clamped; NaN gives 0), linear between the nine stops of matplotlib's map.
std::array<float, 3> viridis(double t);

// The flags word of a vertex coloured `rgb` (VERTEX_COLOURED | r << 8 | g << 16 | b << 24); state bits
// (fixed, handle, hovered, selected) OR-ed in still win in the shaders.
std::uint32_t coloured_flags(const std::array<float, 3>& rgb);

// The top of the colour scale when none is given: the 99th percentile of the values (a few spikes at a
// handle's corners do not wash out the rest), and 1e-12 at a rigid pose.
double auto_scale(const std::vector<double>& values);

// Sets flags[v] |= coloured_flags(viridis(value[v] / scale)) for every vertex without a state bit.
void colour_vertices(const std::vector<double>& values, double scale, std::vector<std::uint32_t>& flags);
// The same with a file's vertex colours (one row a vertex; none: nothing changes).
void colour_vertices(const arap::Colours& colours, std::vector<std::uint32_t>& flags);

// White text (stb_easy_font) with its top left at (x, y), `zoom` pixels per font unit.
void draw_text(std::vector<std::uint8_t>& rgba, std::uint32_t width, std::uint32_t height, int x, int y, int zoom,
               const std::string& text);

// Draws a vertical colour bar with "0" at the bottom, the scale at its top and a title, in the image's
// right margin (RGBA, row-major from the top).
void draw_legend(std::vector<std::uint8_t>& rgba, std::uint32_t width, std::uint32_t height, double scale,
                 const std::string& title);

}  // namespace engine
