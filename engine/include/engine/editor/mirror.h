#pragma once
// Symmetric editing's pairing of vertices across a plane: each vertex's partner is the vertex nearest its
// reflection, where one lies within `reach`, and a vertex's images are its partner and every vertex whose
// partner it is. A scan is never exactly symmetric and its two sides are meshed apart; taking both
// directions lets a region painted on the coarser side cover all of its image on the denser one.
#include <Eigen/Core>
#include <vector>

#include "arap/mesh.h"

namespace engine {

class MirrorMap {
 public:
  MirrorMap() = default;
  // The plane: the points p with axis . p = offset (axis a unit vector).
  MirrorMap(const arap::Positions& rest, const Eigen::Vector3d& axis, double offset, double reach);
  struct Plane {
    Eigen::Vector3d axis;
    double offset = 0;
  };
  // The map across whichever candidate pairs the most of a sample of 4096 vertices (the first on a tie):
  // one k-d tree serves them all, and only the chosen one pairs every vertex.
  static MirrorMap across_best(const arap::Positions& rest, const std::vector<Plane>& candidates, double reach);

  bool empty() const { return partner_.empty(); }
  const Eigen::Vector3d& axis() const { return axis_; }
  double offset() const { return offset_; }
  int partner(int v) const { return partner_[static_cast<std::size_t>(v)]; }  // -1: none within reach
  double matched() const { return matched_; }  // the fraction of the vertices with a partner

  // Calls f(w) for each image w of v (its partner first), v itself included where it lies on the plane.
  template <class F>
  void for_each_image(int v, const F& f) const {
    if (partner(v) >= 0) f(partner(v));
    for (int k = starts_[static_cast<std::size_t>(v)]; k < starts_[static_cast<std::size_t>(v) + 1]; ++k)
      if (reverse_[static_cast<std::size_t>(k)] != partner(v)) f(reverse_[static_cast<std::size_t>(k)]);
  }
  // Which side of the plane p lies on: the signed distance.
  double side(const Eigen::Vector3d& p) const { return axis_.dot(p) - offset_; }
  Eigen::Vector3d reflect(const Eigen::Vector3d& p) const { return p - 2.0 * side(p) * axis_; }

 private:
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitX();
  double offset_ = 0;
  double matched_ = 0;
  std::vector<int> partner_;
  std::vector<int> starts_, reverse_;  // the vertices whose partner each vertex is, in CSR form

  class Tree;
  MirrorMap(const arap::Positions& rest, const Tree& tree, const Plane& plane, double reach);
};

}  // namespace engine
