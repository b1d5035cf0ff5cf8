#pragma once
// Midpoint subdivision: every triangle becomes four, each edge gains its midpoint. The original vertices
// keep their indices; the midpoints follow in order of first use. #V' = #V + #E, #F' = 4 #F.
#include "arap/mesh.h"

namespace arap {

// `colours`, where given with a row a vertex, gain their midpoints' (the mean of the edge's ends);
// `face_colours`, with a row a triangle, give each triangle's colour to its four.
Mesh subdivide_midpoint(const Mesh& mesh, Colours* colours = nullptr, Colours* face_colours = nullptr);

}  // namespace arap
