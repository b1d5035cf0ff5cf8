#pragma once
// Constraint files, shared by `arap deform` and the editor:
//   {"fixed": [i, ...], "handles": [{"vertex": i, "position": [x, y, z]}, ...]}
// 0-based indices in the mesh file's vertex order. Anything malformed throws arap::Error naming the file
// and the entry.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "arap/error.h"
#include "arap/mesh.h"

namespace arap {

struct HandleTarget {
  int vertex = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

struct Constraints {
  std::vector<int> fixed;
  std::vector<HandleTarget> handles;

  std::vector<int> handle_vertices() const;
  Positions handle_positions() const;  // #handles by 3
};

// `vertex_count` bounds the indices.
Constraints parse_constraints(const std::string& text, int vertex_count, const std::string& name);
Constraints load_constraints(const std::filesystem::path& path, int vertex_count);
// Written atomically (a temporary file, then a rename), with round-trip-exact coordinates.
void save_constraints(const std::filesystem::path& path, const Constraints& constraints);

}  // namespace arap
