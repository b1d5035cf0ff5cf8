#pragma once
// The global step's sparse Cholesky factor, with a back-substitution that solves the three coordinates
// in one pass over the factor (the right-hand side is #free by 3, row-major, so a row is contiguous).
//
// With a thread pool, the two triangular solves run in parallel over disjoint subtrees of the elimination
// tree: a column's nonzeros lie on its path to the root, so subtrees are independent except for the
// "top" columns above them, which go serially (after the subtrees going forward, before them going back).
// Forward updates from a subtree into top rows collect in a per-thread buffer and are merged.
#include <Eigen/SparseCore>
#include <vector>

#include "arap/mesh.h"
#include "thread_pool.h"

namespace arap {

class Factor {
 public:
  // Factors the symmetric positive definite `matrix` (lower triangle used) with a fill-reducing ordering
  // and plans the parallel solve for `parts` threads; false when it is not positive definite.
  bool compute(const Eigen::SparseMatrix<double>& matrix, int parts = 1);
  // Solves A X = B in place for a #rows by 3 row-major B.
  void solve_in_place(Positions& b, ThreadPool* pool = nullptr) const;
  int rows() const { return static_cast<int>(perm_.size()); }
  // Systems with at least this many rows are ordered by METIS instead of AMD.
  static constexpr int metis_threshold = 200000;
  long long nonzeros() const { return static_cast<long long>(values_.size()); }

 private:
  template <class Llt>
  bool take(const Llt& llt, int parts);
  void plan(int parts);
  void forward_columns(const std::vector<int>& columns, double* y, double* top_buffer) const;
  void backward_columns(const std::vector<int>& columns, double* y) const;

  std::vector<int> col_start_, row_;
  std::vector<double> values_, inv_diag_;
  std::vector<int> perm_;  // row i of the system is row perm_[i] of the factor
  // The parallel plan: per part, its subtrees' columns in increasing order; the top columns; and where
  // each subtree column's nonzeros cross into top rows.
  std::vector<std::vector<int>> part_columns_;
  std::vector<int> top_columns_;
  std::vector<int> top_slot_;    // factor row -> index among the top columns, or -1
  std::vector<int> split_;       // per column: the first nonzero (position in row_) that is a top row
  mutable Positions work_;
  mutable std::vector<std::vector<double>> top_buffers_;
};

}  // namespace arap
