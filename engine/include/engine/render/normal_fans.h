#pragma once
// Each vertex's incident triangles as fans, for normals.comp: a vertex v's list holds runs of its
// neighbours n_0, n_1, ..., n_k such that every (v, n_j, n_j+1) is one of its triangles in the mesh's
// orientation; a run starts at an entry with `fan_start` set. A closed manifold vertex of valence k is
// one run of k + 1 entries (n_0 again at the end), a boundary vertex one run of k + 1; where the triangles
// do not chain (non-manifold, inconsistently oriented), more runs. Every triangle is one consecutive pair
// in each of its corners' lists, so summing cross(n_j - v, n_j+1 - v) over them gives the area-weighted
// normal with one position load per entry, and no per-face pass.
#include <cstdint>
#include <vector>

#include "arap/mesh.h"

namespace engine {

inline constexpr std::uint32_t fan_start = 0x80000000u;

struct NormalFans {
  std::vector<std::uint32_t> offsets;  // vertex v's entries are [offsets[v], offsets[v + 1])
  std::vector<std::uint32_t> entries;  // neighbour index, | fan_start on the first entry of a run
};

// Throws std::length_error for a mesh whose indices do not fit below fan_start.
NormalFans normal_fans(const arap::Mesh& mesh);

}  // namespace engine
