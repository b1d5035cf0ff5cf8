#pragma once
// The global step's sparse Cholesky factor, with a back-substitution that solves the three coordinates
// in one pass over the factor: the right-hand side is one padded Vec4 per row, so each nonzero is one
// vector operation. The matrix comes in a fill-reducing order already (the solver numbers its vertices
// that way, ordering.h), so there is no permutation.
//
// With a thread pool, the two triangular solves run in parallel over disjoint subtrees of the elimination
// tree: a column's nonzeros lie on its path to the root, so subtrees are independent except for the
// "top" columns above them, which go serially (after the subtrees going forward, before them going back).
// Forward updates from a subtree into top rows collect in a per-thread buffer and are merged.
#include <Eigen/SparseCore>
#include <vector>

#include "arap/mesh.h"
#include "simd.h"
#include "thread_pool.h"

namespace arap {

class Factor {
 public:
  // Factors the symmetric positive definite `matrix` (lower triangle used) in its own order and plans
  // the parallel solve for `parts` threads; false when it is not positive definite.
  bool compute(const Eigen::SparseMatrix<double>& matrix, int parts = 1);
  // Solves A X = B in place for B given as rows() padded rows (the fourth lane is carried along).
  void solve_in_place(Vec4* b, ThreadPool* pool = nullptr) const;
  // The same for a #rows by 3 B (tests).
  void solve_in_place(Positions& b, ThreadPool* pool = nullptr) const;
  int rows() const { return static_cast<int>(inv_diag_.size()); }
  long long nonzeros() const { return static_cast<long long>(values_.size()); }

 private:
  void plan(int parts);

  std::vector<int> col_start_, row_;
  std::vector<double> values_, inv_diag_;
  // The parallel plan: per part, its subtrees' columns in increasing order; the top columns; and where
  // each subtree column's nonzeros cross into top rows.
  std::vector<std::vector<int>> part_columns_;
  std::vector<int> top_columns_;
  std::vector<int> top_slot_;    // factor row -> index among the top columns, or -1
  std::vector<int> split_;       // per column: the first nonzero (position in row_) that is a top row
  mutable std::vector<Vec4Array> top_buffers_;
};

}  // namespace arap
