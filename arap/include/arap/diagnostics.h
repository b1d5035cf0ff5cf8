#pragma once
// Topology and geometry facts about a mesh, for `arap info` and for tests.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>

#include "arap/mesh.h"

namespace arap {

struct MeshStats {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  std::size_t unreferenced_vertices = 0;
  std::size_t edges = 0;
  std::size_t components = 0;             // connected through triangles; unreferenced vertices not counted
  std::size_t boundary_edges = 0;         // edges with one incident triangle
  std::size_t boundary_loops = 0;         // connected chains of boundary edges
  std::size_t non_manifold_edges = 0;     // edges with more than two incident triangles
  std::size_t non_manifold_vertices = 0;  // triangles around the vertex form more than one fan
  std::size_t inconsistent_edges = 0;     // manifold edges whose two triangles traverse it the same way
  long long euler_characteristic = 0;     // V - E + F over referenced vertices
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();
  double mean_edge_length = 0.0;

  bool closed() const { return boundary_edges == 0; }
  bool manifold() const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
};

MeshStats compute_stats(const Mesh& mesh);

// Signed volume enclosed by the triangles (positive for a closed mesh oriented outwards).
double signed_volume(const Mesh& mesh);

}  // namespace arap
