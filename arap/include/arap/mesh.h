#pragma once
// The triangle mesh every layer shares: rest positions (#V by 3) and triangles (#F by 3), row-major so
// that a vertex's coordinates are contiguous (the renderer uploads them as they are, after a float cast).
#include <Eigen/Core>

namespace arap {

using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
// Per-vertex RGB in [0, 1] (#V by 3) as files store them (sRGB); no rows for a mesh without colours.
using Colours = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct Mesh {
  Positions positions;
  Triangles triangles;

  int vertex_count() const { return static_cast<int>(positions.rows()); }
  int triangle_count() const { return static_cast<int>(triangles.rows()); }
};

}  // namespace arap
