#pragma once
// Constraint files, shared by `arap deform` and the editor:
//   {"fixed": [i, ...],
//    "handles": [{"vertex": i, "position": [x, y, z], "group": g},
//                {"vertices": [i, ...], "translate": [x, y, z],
//                 "rotate": {"axis": [x, y, z], "degrees": d, "centre": [x, y, z]}, "group": g}, ...]}
// 0-based indices in the mesh file's vertex order. A handle names its own target, or belongs to a group
// moved rigidly (turned about its centre, by default its vertices' rest centroid, then translated). "group"
// (default 0) is the editor's handle group, dragged as a unit. Anything malformed throws arap::Error naming
// the file and the entry.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "arap/error.h"
#include "arap/mesh.h"

namespace arap {

// A rigid motion of a handle group: p -> centre + R (p - centre) + translate, R the turn by `radians` about
// the unit `axis`.
struct RigidMotion {
  Eigen::Vector3d translate = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radians = 0;

  // The fraction t of the motion: the turn by t radians, then t translate.
  Eigen::Vector3d apply(const Eigen::Vector3d& rest, double t = 1) const;
};

struct HandleTarget {
  int vertex = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  int group = 0;   // the editor's handle group
  int motion = -1; // its group's motion in Constraints::motions, or -1: a target of its own
};

struct Constraints {
  std::vector<int> fixed;
  std::vector<HandleTarget> handles;
  std::vector<RigidMotion> motions;

  std::vector<int> handle_vertices() const;
  Positions handle_positions() const;  // #handles by 3
  // The targets a fraction t of the way from the rest pose (0) to the file's (1): a motion's turn and
  // translation scaled by t, a target of its own on the straight line from rest. t = 1 is handle_positions().
  Positions handle_positions_at(double t, const Positions& rest) const;
};

// `rest` bounds the indices and places the rigid groups' targets.
Constraints parse_constraints(const std::string& text, const Positions& rest, const std::string& name);
Constraints load_constraints(const std::filesystem::path& path, const Positions& rest);
// Written atomically (a temporary file, then a rename), with round-trip-exact coordinates, each handle with
// its own target and group (a rigid group is written as its vertices' targets).
void save_constraints(const std::filesystem::path& path, const Constraints& constraints);

}  // namespace arap
