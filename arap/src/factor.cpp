#include "factor.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <iostream>  // Eigen's MetisSupport uses std::cerr without including it
#include <Eigen/MetisSupport>
#include <algorithm>
#include <numeric>
#include <queue>

namespace arap {

template <class Llt>
bool Factor::take(const Llt& llt, int parts) {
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
  plan(parts);
  return true;
}

bool Factor::compute(const Eigen::SparseMatrix<double>& matrix, int parts) {
  // Up to 200k rows: AMD (fast to compute; at 104k rows METIS saved 15% of a back-substitution but doubled
  // the factorization). Beyond: METIS nested dissection, slower to compute but with markedly less fill
  // (armadillo subdivided twice, 416k rows: 15.8M nonzeros against 21.1M, a quarter off every
  // back-substitution) and a balanced tree for the parallel solve.
  if (matrix.rows() >= metis_threshold) {
    Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::MetisOrdering<int>> llt(matrix);
    return llt.info() == Eigen::Success && take(llt, parts);
  }
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> llt(matrix);
  return llt.info() == Eigen::Success && take(llt, parts);
}


void Factor::plan(int parts) {
  const int n = rows();
  part_columns_.assign(static_cast<std::size_t>(std::max(parts, 1)), {});
  top_columns_.clear();
  top_slot_.assign(static_cast<std::size_t>(n), -1);
  split_.assign(static_cast<std::size_t>(n), 0);
  if (parts <= 1 || n < 4096) {  // serial: everything is "top"
    top_columns_.resize(static_cast<std::size_t>(n));
    std::iota(top_columns_.begin(), top_columns_.end(), 0);
    return;
  }
  // Elimination tree: a column's parent is its first off-diagonal row. Work: nonzeros in the subtree.
  std::vector<int> parent(static_cast<std::size_t>(n), -1);
  std::vector<double> work(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const int begin = col_start_[static_cast<std::size_t>(j)], end = col_start_[static_cast<std::size_t>(j) + 1];
    if (end - begin > 1) parent[static_cast<std::size_t>(j)] = row_[static_cast<std::size_t>(begin) + 1];
    work[static_cast<std::size_t>(j)] += end - begin;
    if (parent[static_cast<std::size_t>(j)] >= 0) work[static_cast<std::size_t>(parent[static_cast<std::size_t>(j)])] += work[static_cast<std::size_t>(j)];
  }
  std::vector<std::vector<int>> children(static_cast<std::size_t>(n));
  std::vector<int> roots;
  for (int j = 0; j < n; ++j) {
    if (parent[static_cast<std::size_t>(j)] >= 0) children[static_cast<std::size_t>(parent[static_cast<std::size_t>(j)])].push_back(j);
    else roots.push_back(j);
  }
  const double total = std::accumulate(roots.begin(), roots.end(), 0.0, [&](double s, int r) { return s + work[static_cast<std::size_t>(r)]; });
  // Split the largest subtree of the frontier until a greedy assignment to the parts is balanced.
  auto by_work = [&](int a, int b) { return work[static_cast<std::size_t>(a)] < work[static_cast<std::size_t>(b)]; };
  std::vector<int> frontier = roots;
  std::vector<char> is_top(static_cast<std::size_t>(n), 0);
  double top_work = 0.0;
  std::vector<std::vector<int>> assignment;
  for (int step = 0; step < 100000; ++step) {
    std::sort(frontier.begin(), frontier.end(), by_work);
    std::vector<double> load(static_cast<std::size_t>(parts), 0.0);
    assignment.assign(static_cast<std::size_t>(parts), {});
    for (auto it = frontier.rbegin(); it != frontier.rend(); ++it) {
      const auto lightest = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
      load[lightest] += work[static_cast<std::size_t>(*it)];
      assignment[lightest].push_back(*it);
    }
    const double heaviest = *std::max_element(load.begin(), load.end());
    const double ideal = (total - top_work) / parts;
    if (heaviest <= 1.05 * ideal || top_work > 0.2 * total || frontier.empty()) break;
    const int split = frontier.back();  // the largest
    frontier.pop_back();
    is_top[static_cast<std::size_t>(split)] = 1;
    top_work += static_cast<double>(col_start_[static_cast<std::size_t>(split) + 1] - col_start_[static_cast<std::size_t>(split)]);
    for (int c : children[static_cast<std::size_t>(split)]) frontier.push_back(c);
  }
  // Each part's columns: the nodes of its subtrees, in increasing order (descendants before ancestors).
  std::vector<int> owner(static_cast<std::size_t>(n), -1);
  for (std::size_t p = 0; p < assignment.size(); ++p)
    for (int root : assignment[p]) owner[static_cast<std::size_t>(root)] = static_cast<int>(p);
  for (int j = n - 1; j >= 0; --j)  // parents have larger indices: inherit the owner top-down
    if (owner[static_cast<std::size_t>(j)] < 0 && !is_top[static_cast<std::size_t>(j)] && parent[static_cast<std::size_t>(j)] >= 0)
      owner[static_cast<std::size_t>(j)] = owner[static_cast<std::size_t>(parent[static_cast<std::size_t>(j)])];
  for (int j = 0; j < n; ++j) {
    if (is_top[static_cast<std::size_t>(j)]) {
      top_slot_[static_cast<std::size_t>(j)] = static_cast<int>(top_columns_.size());
      top_columns_.push_back(j);
    } else {
      part_columns_[static_cast<std::size_t>(owner[static_cast<std::size_t>(j)])].push_back(j);
    }
  }
  // Nonzeros of a subtree column are its ancestors, in increasing order: local ones first, then top ones.
  for (int j = 0; j < n; ++j) {
    int q = col_start_[static_cast<std::size_t>(j)] + 1;
    while (q < col_start_[static_cast<std::size_t>(j) + 1] && top_slot_[static_cast<std::size_t>(row_[static_cast<std::size_t>(q)])] < 0) ++q;
    split_[static_cast<std::size_t>(j)] = q;
  }
  top_buffers_.assign(static_cast<std::size_t>(parts), std::vector<double>(3 * top_columns_.size(), 0.0));
}

// L y' = y over `columns`: x_j = y_j / L_jj, then y_i -= L_ij x_j below the diagonal. Rows at or past
// split_[j] are top rows: with a buffer they collect there instead.
void Factor::forward_columns(const std::vector<int>& columns, double* y, double* top) const {
  const int* cs = col_start_.data();
  const int* rows = row_.data();
  const double* v = values_.data();
  for (const int j : columns) {
    const double d = inv_diag_[static_cast<std::size_t>(j)];
    const double x0 = y[3 * j] * d, x1 = y[3 * j + 1] * d, x2 = y[3 * j + 2] * d;
    y[3 * j] = x0, y[3 * j + 1] = x1, y[3 * j + 2] = x2;
    const int split = top != nullptr ? split_[static_cast<std::size_t>(j)] : cs[j + 1];
    for (int q = cs[j] + 1; q < split; ++q) {
      double* yi = y + 3 * rows[q];
      const double l = v[q];
      yi[0] -= l * x0, yi[1] -= l * x1, yi[2] -= l * x2;
    }
    for (int q = split; q < cs[j + 1]; ++q) {
      double* ti = top + 3 * top_slot_[static_cast<std::size_t>(rows[q])];
      const double l = v[q];
      ti[0] += l * x0, ti[1] += l * x1, ti[2] += l * x2;
    }
  }
}

// L^T x = y' over `columns`, from the last up: x_j = (y_j - sum_i L_ij x_i) / L_jj.
void Factor::backward_columns(const std::vector<int>& columns, double* y) const {
  const int* cs = col_start_.data();
  const int* rows = row_.data();
  const double* v = values_.data();
  for (auto it = columns.rbegin(); it != columns.rend(); ++it) {
    const int j = *it;
    double s0 = y[3 * j], s1 = y[3 * j + 1], s2 = y[3 * j + 2];
    for (int q = cs[j] + 1; q < cs[j + 1]; ++q) {
      const double* xi = y + 3 * rows[q];
      const double l = v[q];
      s0 -= l * xi[0], s1 -= l * xi[1], s2 -= l * xi[2];
    }
    const double d = inv_diag_[static_cast<std::size_t>(j)];
    y[3 * j] = s0 * d, y[3 * j + 1] = s1 * d, y[3 * j + 2] = s2 * d;
  }
}

void Factor::solve_in_place(Positions& b, ThreadPool* pool) const {
  const int n = rows();
  double* y = work_.data();
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) y[3 * perm_[static_cast<std::size_t>(i)] + k] = b(i, k);
  const std::size_t parts = part_columns_.size();
  const bool parallel = pool != nullptr && parts > 1 && !top_buffers_.empty() && pool->threads() >= static_cast<int>(parts);
  if (parallel) {
    pool->parallel_for(parts, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) {
        std::fill(top_buffers_[p].begin(), top_buffers_[p].end(), 0.0);
        forward_columns(part_columns_[p], y, top_buffers_[p].data());
      }
    }, 0);
    for (std::size_t t = 0; t < top_columns_.size(); ++t)
      for (const auto& buffer : top_buffers_)
        for (int k = 0; k < 3; ++k) y[3 * top_columns_[t] + k] -= buffer[3 * t + static_cast<std::size_t>(k)];
    forward_columns(top_columns_, y, nullptr);
    backward_columns(top_columns_, y);
    pool->parallel_for(parts, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) backward_columns(part_columns_[p], y);
    }, 0);
  } else {
    for (const auto& columns : part_columns_) forward_columns(columns, y, nullptr);
    forward_columns(top_columns_, y, nullptr);
    backward_columns(top_columns_, y);
    for (const auto& columns : part_columns_) backward_columns(columns, y);
  }
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) b(i, k) = y[3 * perm_[static_cast<std::size_t>(i)] + k];
}

}  // namespace arap
