#include "engine/editor/mirror.h"

#include <algorithm>
#include <cmath>

namespace engine {

// A k-d tree over the vertices, implicit in a permutation (each range's middle element splits it, on the
// axes in turn): a nearest-vertex query bounded by the reach visits a few leaves, and one far from the mesh
// almost none. (A hash grid of reach-wide cells took 3 s per axis at 416k vertices, its cells holding
// hundreds of vertices each.)
class MirrorMap::Tree {
 public:
  explicit Tree(const arap::Positions& p) : p_(p), order_(static_cast<std::size_t>(p.rows())) {
    for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
    build(0, static_cast<int>(order_.size()), 0);
    // The points in the tree's order, so that a query reads neighbouring memory.
    points_.resize(order_.size());
    for (std::size_t k = 0; k < order_.size(); ++k) points_[k] = p_.row(order_[k]).transpose();
  }
  // The vertex nearest q with a squared distance at most `best` (updated), or `found` as it was.
  void nearest(const Eigen::Vector3d& q, double& best, int& found) const { search(q, 0, static_cast<int>(order_.size()), 0, best, found); }

 private:
  static constexpr int leaf = 8;
  void build(int lo, int hi, int depth) {
    if (hi - lo <= leaf) return;
    const int mid = lo + (hi - lo) / 2, axis = depth % 3;
    std::nth_element(order_.begin() + lo, order_.begin() + mid, order_.begin() + hi,
                     [&](int a, int b) { return p_(a, axis) < p_(b, axis); });
    build(lo, mid, depth + 1);
    build(mid + 1, hi, depth + 1);
  }
  void consider(int k, const Eigen::Vector3d& q, double& best, int& found) const {
    const double d = (points_[static_cast<std::size_t>(k)] - q).squaredNorm();
    if (d < best || (d == best && found < 0)) best = d, found = order_[static_cast<std::size_t>(k)];
  }
  void search(const Eigen::Vector3d& q, int lo, int hi, int depth, double& best, int& found) const {
    if (hi - lo <= leaf) {
      for (int k = lo; k < hi; ++k) consider(k, q, best, found);
      return;
    }
    const int mid = lo + (hi - lo) / 2, axis = depth % 3;
    consider(mid, q, best, found);
    const double diff = q[axis] - points_[static_cast<std::size_t>(mid)][axis];
    const bool below = diff < 0;
    search(q, below ? lo : mid + 1, below ? mid : hi, depth + 1, best, found);
    if (diff * diff <= best) search(q, below ? mid + 1 : lo, below ? hi : mid, depth + 1, best, found);
  }
  const arap::Positions& p_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3d> points_;
};

MirrorMap::MirrorMap(const arap::Positions& rest, const Eigen::Vector3d& axis, double offset, double reach)
    : MirrorMap(rest, Tree(rest), Plane{axis, offset}, reach) {}

MirrorMap MirrorMap::across_best(const arap::Positions& rest, const std::vector<Plane>& candidates, double reach) {
  const Tree tree(rest);
  const Eigen::Index n = rest.rows(), stride = std::max<Eigen::Index>(1, n / 4096);
  std::size_t chosen = 0, most = 0;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    MirrorMap plane;  // for its reflection
    plane.axis_ = candidates[c].axis.normalized();
    plane.offset_ = candidates[c].offset;
    std::size_t paired = 0;
    for (Eigen::Index v = 0; v < n; v += stride) {
      double best = reach * reach;
      int found = -1;
      tree.nearest(plane.reflect(rest.row(v).transpose()), best, found);
      paired += found >= 0;
    }
    if (c == 0 || paired > most) chosen = c, most = paired;
  }
  return candidates.empty() ? MirrorMap() : MirrorMap(rest, tree, candidates[chosen], reach);
}

MirrorMap::MirrorMap(const arap::Positions& rest, const Tree& tree, const Plane& plane, double reach)
    : axis_(plane.axis.normalized()), offset_(plane.offset) {
  const auto n = static_cast<std::size_t>(rest.rows());
  partner_.assign(n, -1);
  std::size_t found = 0;
  std::vector<int> count(n, 0);
  for (std::size_t v = 0; v < n; ++v) {
    double best = reach * reach;
    tree.nearest(reflect(rest.row(static_cast<Eigen::Index>(v)).transpose()), best, partner_[v]);
    if (partner_[v] >= 0) ++found, ++count[static_cast<std::size_t>(partner_[v])];
  }
  matched_ = n > 0 ? static_cast<double>(found) / static_cast<double>(n) : 0.0;
  starts_.assign(n + 1, 0);
  for (std::size_t v = 0; v < n; ++v) starts_[v + 1] = starts_[v] + count[v];
  reverse_.resize(static_cast<std::size_t>(starts_[n]));
  std::vector<int> next(starts_.begin(), starts_.end() - 1);
  for (std::size_t v = 0; v < n; ++v)
    if (partner_[v] >= 0) reverse_[static_cast<std::size_t>(next[static_cast<std::size_t>(partner_[v])]++)] = static_cast<int>(v);
}

}  // namespace engine
