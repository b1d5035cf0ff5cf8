#include "factor.h"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <numeric>

namespace arap {

bool Factor::compute(const Eigen::SparseMatrix<double>& matrix, int parts) {
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> llt(matrix);
  if (llt.info() != Eigen::Success) return false;
  // Eigen's factor is column-major with the diagonal first in each column.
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
  plan(parts);
  return true;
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
  top_buffers_.assign(static_cast<std::size_t>(parts), Vec4Array(top_columns_.size()));
}

namespace {

// L y' = y over `columns`: x_j = y_j / L_jj, then y_i -= L_ij x_j below the diagonal. Rows at or past
// split[j] are top rows: with a buffer they collect there instead (+= L_ij x_j).
ARAP_SIMD_CLONES void forward_columns(const int* columns, std::size_t count, const int* cs, const int* rows,
                                      const double* v, const double* inv_diag, const int* split,
                                      const int* top_slot, Vec4* y, Vec4* top) {
  for (std::size_t c = 0; c < count; ++c) {
    const int j = columns[c];
    const Vec4 x = y[j] * inv_diag[j];
    y[j] = x;
    const int end = top != nullptr ? split[j] : cs[j + 1];
    for (int q = cs[j] + 1; q < end; ++q) y[rows[q]] -= v[q] * x;
    for (int q = end; q < cs[j + 1]; ++q) top[top_slot[rows[q]]] += v[q] * x;
  }
}

// L^T x = y' over `columns`, from the last up: x_j = (y_j - sum_i L_ij x_i) / L_jj, with two
// accumulators so that consecutive nonzeros do not wait on each other's addition.
ARAP_SIMD_CLONES void backward_columns(const int* columns, std::size_t count, const int* cs, const int* rows,
                                       const double* v, const double* inv_diag, Vec4* y) {
  for (std::size_t c = count; c-- > 0;) {
    const int j = columns[c];
    Vec4 s0 = y[j], s1 = {};
    int q = cs[j] + 1;
    for (; q + 1 < cs[j + 1]; q += 2) {
      s0 -= v[q] * y[rows[q]];
      s1 -= v[q + 1] * y[rows[q + 1]];
    }
    if (q < cs[j + 1]) s0 -= v[q] * y[rows[q]];
    y[j] = (s0 + s1) * inv_diag[j];
  }
}

}  // namespace

void Factor::solve_in_place(Vec4* y, ThreadPool* pool) const {
  const auto forward = [&](const std::vector<int>& columns, Vec4* top) {
    forward_columns(columns.data(), columns.size(), col_start_.data(), row_.data(), values_.data(), inv_diag_.data(),
                    split_.data(), top_slot_.data(), y, top);
  };
  const auto backward = [&](const std::vector<int>& columns) {
    backward_columns(columns.data(), columns.size(), col_start_.data(), row_.data(), values_.data(), inv_diag_.data(), y);
  };
  const std::size_t parts = part_columns_.size();
  const bool parallel = pool != nullptr && parts > 1 && !top_buffers_.empty() && pool->threads() >= static_cast<int>(parts);
  if (parallel) {
    pool->parallel_for(parts, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) {
        std::fill(top_buffers_[p].begin(), top_buffers_[p].end(), Vec4{});
        forward(part_columns_[p], top_buffers_[p].data());
      }
    }, 0);
    for (std::size_t t = 0; t < top_columns_.size(); ++t)
      for (const auto& buffer : top_buffers_) y[top_columns_[t]] -= buffer[t];
    forward(top_columns_, nullptr);
    backward(top_columns_);
    pool->parallel_for(parts, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) backward(part_columns_[p]);
    }, 0);
  } else {
    for (const auto& columns : part_columns_) forward(columns, nullptr);
    forward(top_columns_, nullptr);
    backward(top_columns_);
    for (const auto& columns : part_columns_) backward(columns);
  }
}

void Factor::solve_in_place(Positions& b, ThreadPool* pool) const {
  Vec4Array y(static_cast<std::size_t>(rows()));
  for (int i = 0; i < rows(); ++i) y[static_cast<std::size_t>(i)] = Vec4{b(i, 0), b(i, 1), b(i, 2), 0.0};
  solve_in_place(y.data(), pool);
  for (int i = 0; i < rows(); ++i)
    for (int k = 0; k < 3; ++k) b(i, k) = y[static_cast<std::size_t>(i)][k];
}

}  // namespace arap
