#include "factor.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>

namespace arap {

bool Factor::compute(const Eigen::SparseMatrix<double>& matrix) {
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> llt(matrix);
  if (llt.info() != Eigen::Success) return false;
  // Eigen solves P A P^T = L L^T with (P x)[P.indices()[i]] = x[i]; its factor is column-major with the
  // diagonal first in each column.
  const Eigen::SparseMatrix<double>& l = llt.matrixL().nestedExpression();
  const int n = static_cast<int>(l.cols());
  col_start_.assign(l.outerIndexPtr(), l.outerIndexPtr() + n + 1);
  row_.assign(l.innerIndexPtr(), l.innerIndexPtr() + l.nonZeros());
  values_.assign(l.valuePtr(), l.valuePtr() + l.nonZeros());
  inv_diag_.resize(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    if (row_[static_cast<std::size_t>(col_start_[static_cast<std::size_t>(j)])] != j) return false;
    const double d = values_[static_cast<std::size_t>(col_start_[static_cast<std::size_t>(j)])];
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    inv_diag_[static_cast<std::size_t>(j)] = 1.0 / d;
  }
  perm_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) perm_[static_cast<std::size_t>(i)] = llt.permutationP().indices()[i];
  work_.resize(n, 3);
  return true;
}

void Factor::solve_in_place(Positions& b) const {
  const int n = rows();
  double* y = work_.data();
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) y[3 * perm_[static_cast<std::size_t>(i)] + k] = b(i, k);
  const int* cs = col_start_.data();
  const int* rows = row_.data();
  const double* v = values_.data();
  // L y' = y, column by column: x_j = y_j / L_jj, then y_i -= L_ij x_j below the diagonal.
  for (int j = 0; j < n; ++j) {
    const double d = inv_diag_[static_cast<std::size_t>(j)];
    const double x0 = y[3 * j] * d, x1 = y[3 * j + 1] * d, x2 = y[3 * j + 2] * d;
    y[3 * j] = x0, y[3 * j + 1] = x1, y[3 * j + 2] = x2;
    for (int q = cs[j] + 1; q < cs[j + 1]; ++q) {
      double* yi = y + 3 * rows[q];
      const double l = v[q];
      yi[0] -= l * x0, yi[1] -= l * x1, yi[2] -= l * x2;
    }
  }
  // L^T x = y', from the last row up: x_j = (y_j - sum_i L_ij x_i) / L_jj.
  for (int j = n - 1; j >= 0; --j) {
    double s0 = y[3 * j], s1 = y[3 * j + 1], s2 = y[3 * j + 2];
    for (int q = cs[j] + 1; q < cs[j + 1]; ++q) {
      const double* xi = y + 3 * rows[q];
      const double l = v[q];
      s0 -= l * xi[0], s1 -= l * xi[1], s2 -= l * xi[2];
    }
    const double d = inv_diag_[static_cast<std::size_t>(j)];
    y[3 * j] = s0 * d, y[3 * j + 1] = s1 * d, y[3 * j + 2] = s2 * d;
  }
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) b(i, k) = y[3 * perm_[static_cast<std::size_t>(i)] + k];
}

}  // namespace arap
