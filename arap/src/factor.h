#pragma once
// The global step's sparse Cholesky factor, stored by supernodes for the back-substitution, which
// solves the three coordinates in one pass over the factor: the right-hand side is one padded Vec4 per
// row, so each nonzero is one vector multiply-add. The matrix comes in a fill-reducing order already
// (the solver numbers its vertices that way, ordering.h), so there is no permutation.
//
// A supernode is a run of consecutive columns c0 .. c0+k-1 whose nonzeros below the run share one row
// set R (each column's structure is the next column's plus that column): a dense k x k lower triangle
// and a dense |R| x k block. Stored row by row, the block costs one row index per row instead of one per
// nonzero, and each of its rows is one gather or scatter of the right-hand side instead of k: in
// nested-dissection order the separators form wide supernodes, and the solve streams about a quarter
// fewer bytes than Eigen's column-by-column layout.
//
// With a plan of several parts, the two triangular solves run over disjoint subtrees of the supernodal
// elimination tree, on a pool's threads or on the caller's: a supernode's rows lie on its path to the
// root, so subtrees are independent except for the "top" supernodes above them, which go serially
// (after the subtrees going forward, before them going back). Forward updates from a subtree into top
// rows collect in a buffer per part and are merged in the parts' order, whichever thread ran them.
#include <Eigen/SparseCore>
#include <vector>

#include "arap/mesh.h"
#include "simd.h"
#include "thread_pool.h"

namespace arap {

class Factor {
 public:
  // The parts the solver's factors are planned for, whatever its thread count: the plan fixes the order of
  // the sums, so a fixed one gives the same iterates on any number of threads (one thread pays 3-4% an
  // iteration for it at 26k-44k vertices, two threads 2% at 416k; docs/PERFORMANCE.md, session 22).
  static constexpr int plan_parts = 8;
  // Factors the symmetric positive definite `matrix` (lower triangle used) in its own order and plans
  // the solve in `parts` parts (from 4,096 rows), which a pool's threads share, factoring too; the
  // result depends on `parts`, not on the pool. False when the matrix is not positive definite.
  bool compute(const Eigen::SparseMatrix<double>& matrix, int parts = 1, ThreadPool* pool = nullptr);
  // Solves A X = B in place for B given as rows() padded rows (the fourth lane is carried along).
  void solve_in_place(Vec4* b, ThreadPool* pool = nullptr) const;
  // The same for a #rows by 3 B (tests).
  void solve_in_place(Positions& b, ThreadPool* pool = nullptr) const;
  int rows() const { return static_cast<int>(inv_diag_.size()); }
  // Nonzeros of the factor, diagonal included.
  long long nonzeros() const { return static_cast<long long>(values_.size() + inv_diag_.size()); }
  int supernodes() const { return static_cast<int>(first_column_.size()) - 1; }

  // The same solve with the factor's values rounded to single precision (the sums stay double): half the
  // bytes streamed, for a preconditioner (Newton's conjugate gradients), where a relative error of 1e-7 in
  // the factor costs nothing. Needs keep_single_precision() since the last compute(); else the full solve.
  void solve_single_in_place(Vec4* b, ThreadPool* pool = nullptr) const;
  void keep_single_precision();

  // The raw arrays, for the kernels.
  template <class T>
  struct BasicLayout {
    const int* first_column;
    const int* row_start;
    const int* rows;
    const std::size_t* value_start;
    const T* values;
    const double* inv_diag;
    const int* run;           // per supernode, see run_
    const int* run_back;      // per supernode, see run_back_
    std::ptrdiff_t prefetch;  // bytes ahead of each supernode's values to prefetch, 0 for none
  };
  using Layout = BasicLayout<double>;

 private:
  struct Numeric;  // the numeric factorization (factor.cpp)
  bool build(const Eigen::SparseMatrix<double>& matrix, int parts, ThreadPool* pool);
  // node_of: the supernode of each column.
  void plan(int parts, const std::vector<int>& node_of);
  void find_runs();  // run_ and run_back_, for the lists of the plan
  // Whether the plan has parts (top_buffers_ exist only for more than one part).
  bool partitioned() const;
  Layout layout() const;
  template <class T>
  void solve_with(const BasicLayout<T>& f, Vec4* y, ThreadPool* pool) const;

  // Supernode s: columns first_column_[s] .. first_column_[s+1]-1 (k of them); rows below them
  // rows_[row_start_[s] .. row_start_[s+1]-1], increasing; from values_[value_start_[s]]: the strict
  // lower triangle of its diagonal block row by row (row a holds its a entries), then the block below,
  // row by row (k entries each). The diagonal is kept inverted.
  std::vector<int> first_column_, row_start_, rows_;
  std::vector<std::size_t> value_start_;
  std::vector<double> values_, inv_diag_;
  std::vector<float> single_;  // values_ rounded, or empty
  // The parallel plan: per part, its subtrees' supernodes in increasing order; the top supernodes and
  // their columns; where each subtree supernode's rows cross into top rows.
  std::vector<std::vector<int>> part_nodes_;
  std::vector<int> top_nodes_, top_columns_;
  std::vector<int> top_slot_;  // column -> index among the top columns, or -1
  std::vector<int> split_;     // per supernode: the first of its rows (index into its rows) that is a top row
  // Runs of one-column supernodes that follow each other in one list of the plan (at 416k, 185k of the
  // 239k supernodes are one column wide): run_[s], how many start at s, run_back_[s], how many end at s
  // (0 for a wider one). The solve takes a run in one loop, with no dispatch on the width.
  std::vector<int> run_, run_back_;
  mutable std::vector<Vec4Array> top_buffers_;
};

}  // namespace arap
