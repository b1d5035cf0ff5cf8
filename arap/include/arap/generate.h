#pragma once
// Meshes the project makes itself and ships under assets/. Deterministic: the same arguments give the
// same mesh, bit for bit, on the same build.
#include <string>
#include <vector>

#include "arap/error.h"
#include "arap/mesh.h"

namespace arap {

// A closed box surface, `cells` subdivisions along x, y, z; width x height x depth, base centred at the
// origin, standing along +y (the classic ARAP bending test: fix the bottom, move the top).
Mesh make_bar(int cells_x = 6, int cells_y = 24, int cells_z = 6, double width = 1.0, double height = 4.0, double depth = 1.0);

// A closed cactus: a trunk with two arms, the smooth union of capsules meshed by marching tetrahedra and
// relaxed along the surface. `spacing` is the grid step (smaller is finer).
Mesh make_cactus(double spacing = 0.15);

// A unit sphere from a subdivided icosahedron; 10 * 4^level + 2 vertices.
Mesh make_icosphere(int level = 3);

// A flat grid in the xy-plane over [-size/2, size/2]^2, facing +z, with cells x cells quads.
Mesh make_grid(int cells = 20, double size = 2.0);

// The kinds `arap generate` knows, and a mesh of one of them with its default arguments.
const std::vector<std::string>& generator_names();
Mesh generate_by_name(const std::string& name);

}  // namespace arap
