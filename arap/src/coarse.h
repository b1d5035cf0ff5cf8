#pragma once
// A coarse space for Newton's conjugate gradients: the slow error of ARAP is a smooth affine field (limbs
// turning; docs/PERFORMANCE.md, session 11), which the global step's factor L_w barely sees, because the
// Hessian's rotation term cancels most of L_w there. The coarse space is linear blend skinning: nodes by
// farthest-point sampling over geodesic (edge-path) distances, each vertex blended from its nearest nodes,
// an affine map (12 unknowns) per node. Its Galerkin matrix A_c = P^T A P of the Hessian A (with the cells'
// curvatures projected so that A_c is positive semi-definite) is assembled cell by cell and factored; the
// preconditioner adds P A_c^-1 P^T r to L_w^-1 r.
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <vector>

#include "arap/mesh.h"
#include "cells.h"
#include "rotation_batch.h"
#include "simd.h"
#include "thread_pool.h"

namespace arap {

class CoarseSpace {
 public:
  // Nodes and weights over the rest mesh (the cells' numbering): `nodes` nodes, each vertex blended from at
  // most `per_vertex` of them.
  CoarseSpace(const Mesh& rest, const Cells& cells, int nodes, int per_vertex);

  // The L_w part of A_c for this free set (constrained[v] != 0: v is held).
  void set_free(const std::vector<char>& constrained, const Cells& cells);

  // A_c = P^T (L_w - B^T T B / kappa) P with the rotations r and the curvatures t (projected, PSD), factored.
  // False when it is not positive definite (the coarse correction is then off until the next assembly).
  bool assemble(const Cells& cells, const Rotation* r, const Eigen::Matrix3d* t, double kappa, ThreadPool& pool);

  // z += P A_c^-1 P^T res over the free vertices; false (z unchanged) when the last assembly failed.
  bool apply(const Vec4* res, Vec4* z, ThreadPool& pool) const;

  void restrict_to(const Vec4* res, Eigen::VectorXd& y, ThreadPool* pool = nullptr) const;  // y = P^T res
  void prolong_add(const Eigen::VectorXd& y, Vec4* z, ThreadPool* pool = nullptr) const;    // z += P y
  // The lower triangle of A_c (tests); unknowns 12 a + 4 c + k: node a, coordinate c, and k = 0..2 the
  // linear part's column, 3 the translation.
  const Eigen::SparseMatrix<double>& matrix() const { return matrix_; }
  int nodes() const { return nodes_; }
  int node_vertex(int a) const { return seeds_[static_cast<std::size_t>(a)]; }  // node a sits at this vertex
  double spacing() const { return spacing_; }  // the affine parts' unit: (p - node) / spacing
  double assemble_ms() const { return assemble_ms_; }
  double factor_ms() const { return factor_ms_; }

 private:
  struct Weight {
    int node;
    double phi;
    double basis[4];  // phi times (the rest position relative to the node, over the spacing; 1)
  };
  int block_of(int a, int b) const;  // index of block (a, b) in the pattern

  int nodes_ = 0;
  std::vector<int> seeds_;
  double spacing_ = 1.0;
  std::vector<int> weight_start_;  // vertex v's weights: weights_[weight_start_[v] .. weight_start_[v+1]]
  std::vector<Weight> weights_;
  std::vector<char> constrained_;
  std::vector<int> cell_start_, cell_nodes_;  // the nodes reaching each cell's free vertices
  std::vector<int> block_start_, block_col_;  // block pattern: row node a's blocks (a, block_col_[k])
  std::vector<double> l_part_;                // per block, 12 x 12 column-major
  std::vector<double> values_;                // assembled
  std::vector<std::vector<double>> scratch_;  // per thread
  Eigen::SparseMatrix<double> matrix_;
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt_;
  bool analysed_ = false, ready_ = false;
  double assemble_ms_ = 0.0, factor_ms_ = 0.0;
  mutable Eigen::VectorXd y_;
  mutable std::vector<Eigen::VectorXd> partial_;  // restrict_to's per part
};

}  // namespace arap
