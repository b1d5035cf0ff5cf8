#pragma once
// The global step's sparse Cholesky factor, with a back-substitution that solves the three coordinates
// in one pass over the factor (the right-hand side is #free by 3, row-major, so a row is contiguous).
#include <Eigen/SparseCore>
#include <vector>

#include "arap/mesh.h"

namespace arap {

class Factor {
 public:
  // Factors the symmetric positive definite `matrix` (lower triangle used) with a fill-reducing AMD
  // ordering; false when it is not positive definite.
  bool compute(const Eigen::SparseMatrix<double>& matrix);
  // Solves A X = B in place for a #rows by 3 row-major B.
  void solve_in_place(Positions& b) const;
  int rows() const { return static_cast<int>(perm_.size()); }
  long long nonzeros() const { return static_cast<long long>(values_.size()); }

 private:
  std::vector<int> col_start_, row_;
  std::vector<double> values_, inv_diag_;
  std::vector<int> perm_;  // row i of the system is row perm_[i] of the factor
  mutable Positions work_;
};

}  // namespace arap
