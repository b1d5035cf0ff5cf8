#pragma once
// Topology and geometry facts about a mesh, for `arap info` and for tests.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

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

// How a pose bends the surface: the interior edges (two triangles) whose signed dihedral angle changed from
// the rest mesh to `pose` (#V by 3) by more than each threshold. A smooth bend resolved by a finer mesh
// changes each edge's angle less (in proportion to its length); a fold keeps it, whatever the resolution.
struct BentEdges {
  double degrees = 0.0;  // the threshold
  std::size_t edges = 0;
  double length = 0.0;   // their total length in the pose
};
struct BendStats {
  std::size_t interior_edges = 0;    // the edges compared
  std::size_t degenerate_edges = 0;  // left out: a triangle of zero area at rest or in the pose
  std::vector<BentEdges> bent;       // one per threshold, in the order given
};
// Throws arap::Error when pose's row count is not the mesh's or a coordinate is not finite.
BendStats bend_stats(const Mesh& rest, const Positions& pose, const std::vector<double>& degrees = {5, 10, 20, 40});

}  // namespace arap
