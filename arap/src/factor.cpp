#include "factor.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>

namespace arap {

namespace {

std::size_t triangle(std::size_t k) { return k * (k - 1) / 2; }  // strict lower entries of a k x k block

// The update of a descendant supernode d to supernode s, with d's block below its columns stored
// column by column (`rows_d` rows each, from `block`): its rows p .. p+height-1 (`rows`, global
// indices) against its rows p .. p+width-1, which are columns of s. F (s's dense block, column-major
// with `h` rows, its rows numbered by `relative`) loses the lower part of L_d L_d^T there. Four rows
// by four columns at a time, the rows in one vector: kd multiply-adds of a column and four broadcasts.
ARAP_SIMD_CLONES void update_supernode(const double* block, int rows_d, int kd, int p, int height, int width, const int* rows,
                                       const int* relative, int c0, double* f, int h) {
  for (int t0 = 0; t0 < width; t0 += 4) {
    const int tw = std::min(4, width - t0);
    double* column[4];
    for (int i = 0; i < tw; ++i) column[i] = f + static_cast<std::size_t>(rows[t0 + i] - c0) * static_cast<std::size_t>(h);
    for (int v0 = t0; v0 < height; v0 += 4) {
      const int lanes = std::min(4, height - v0);
      Vec4 acc0 = {}, acc1 = {}, acc2 = {}, acc3 = {};
      for (int b = 0; b < kd; ++b) {
        const double* col = block + static_cast<std::size_t>(b) * static_cast<std::size_t>(rows_d) + p;
        Vec4 lv = {};
        if (lanes == 4) {
          lv = load4(col + v0);  // a column's rows start anywhere
        } else {                 // the last rows: not past the block, which may be another thread's
          for (int lane = 0; lane < lanes; ++lane) lv[lane] = col[v0 + lane];
        }
        acc0 += lv * col[t0];
        acc1 += lv * (tw > 1 ? col[t0 + 1] : 0.0);
        acc2 += lv * (tw > 2 ? col[t0 + 2] : 0.0);
        acc3 += lv * (tw > 3 ? col[t0 + 3] : 0.0);
      }
      const Vec4 acc[4] = {acc0, acc1, acc2, acc3};
      int at[4];
      for (int lane = 0; lane < lanes; ++lane) at[lane] = relative[rows[v0 + lane]];
      for (int i = 0; i < tw; ++i)
        for (int lane = std::max(0, t0 + i - v0); lane < lanes; ++lane) column[i][at[lane]] -= acc[i][lane];
    }
  }
}

}  // namespace

// Left-looking supernodal factorization. Supernode s gathers A's columns and the updates of every
// descendant d whose rows reach its columns into a dense (k + m) x k block F, factors the top k x k by
// dense Cholesky and solves the m rows below against it. Descendants wait in per-supernode lists: when d
// has updated s it moves on to the supernode of its next row. With the parallel plan, each part factors
// its subtrees on its own thread (their descendants are in the same part), the links from a part into
// the top supernodes wait in the part's list until the parts join, and the top supernodes go serially.
struct Factor::Numeric {
  Factor& f;
  const std::vector<int>& lower_start;
  const std::vector<int>& lower_row;
  const std::vector<double>& lower_value;
  const std::vector<int>& node_of;
  std::vector<int> head, next, position;
  std::vector<char> is_top;  // per supernode, with a parallel plan
  struct Workspace {
    std::vector<int> relative;
    std::vector<double> block;
    std::vector<std::pair<int, int>> deferred;  // (descendant, top supernode) links
  };

  bool run(ThreadPool* pool) {
    const int nodes = f.supernodes();
    head.assign(nodes, -1);
    next.assign(nodes, -1);
    position.assign(nodes, 0);
    const std::size_t parts = f.part_nodes_.size();
    const bool partitioned = f.partitioned();
    std::vector<Workspace> spaces(partitioned ? parts : 1);
    for (Workspace& w : spaces) w.relative.resize(static_cast<std::size_t>(f.rows()));
    if (partitioned) {
      // The same work in the same order for any pool, on one thread or many: each part in its workspace,
      // then the links into the top in the parts' order.
      is_top.assign(nodes, 0);
      for (int s : f.top_nodes_) is_top[s] = 1;
      std::vector<char> ok(parts, 1);
      const auto run_parts = [&](std::size_t begin, std::size_t end) {
        for (std::size_t p = begin; p < end; ++p)
          for (int s : f.part_nodes_[p])
            if (!factor_node(s, spaces[p])) {
              ok[p] = 0;
              break;
            }
      };
      if (pool) pool->parallel_for(parts, run_parts, 0);
      else run_parts(0, parts);
      if (std::find(ok.begin(), ok.end(), 0) != ok.end()) return false;
      is_top.clear();
      for (const Workspace& w : spaces)
        for (const auto& [d, target] : w.deferred) link(d, target, spaces[0]);
    }
    for (int s : f.top_nodes_)
      if (!factor_node(s, spaces[0])) return false;
    return true;
  }

  void link(int d, int target, Workspace& w) {
    if (!is_top.empty() && is_top[target]) {
      w.deferred.emplace_back(d, target);
      return;
    }
    next[d] = head[target];
    head[target] = d;
  }

  bool factor_node(int s, Workspace& w) {
    const auto& first_column = f.first_column_;
    const auto& row_start = f.row_start_;
    const int c0 = first_column[s], c1 = first_column[s + 1], k = c1 - c0;
    const int* rows = f.rows_.data() + row_start[s];
    const int m = row_start[s + 1] - row_start[s], h = k + m;
    int* relative = w.relative.data();
    for (int a = 0; a < k; ++a) relative[c0 + a] = a;
    for (int i = 0; i < m; ++i) relative[rows[i]] = k + i;
    w.block.assign(static_cast<std::size_t>(h) * static_cast<std::size_t>(k), 0.0);
    Eigen::Map<Eigen::MatrixXd> block(w.block.data(), h, k);
    for (int c = c0; c < c1; ++c)
      for (int q = lower_start[c]; q < lower_start[c + 1]; ++q) block(relative[lower_row[q]], c - c0) += lower_value[q];
    for (int d = head[s]; d >= 0;) {
      const int after = next[d];
      const int kd = first_column[d + 1] - first_column[d];
      const int* rd = f.rows_.data() + row_start[d];
      const int md = row_start[d + 1] - row_start[d];
      const int p = position[d];
      int q = p;
      while (q < md && rd[q] < c1) ++q;
      const double* ld = f.values_.data() + f.value_start_[d] + triangle(static_cast<std::size_t>(kd));
      update_supernode(ld, md, kd, p, md - p, q - p, rd + p, relative, c0, block.data(), h);
      position[d] = q;
      if (q < md) link(d, node_of[rd[q]], w);
      d = after;
    }
    // Dense Cholesky of the diagonal block, then the rows below: X L^T = F_below.
    if (k == 1) {
      block.col(0) /= std::sqrt(block(0, 0));  // a pivot <= 0 or not finite fails the check below
    } else {
      Eigen::Ref<Eigen::MatrixXd> top = block.topRows(k);
      const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(top);  // in place
      if (llt.info() != Eigen::Success) return false;
      if (m > 0) top.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(block.bottomRows(m));
    }
    double* diagonal = f.values_.data() + f.value_start_[s];
    double* below = diagonal + triangle(static_cast<std::size_t>(k));
    // Every entry L_ij adds L_ij^2 to the pivot of row i, so a non-finite entry anywhere shows in a pivot.
    for (int a = 0; a < k; ++a) {
      const double d = block(a, a);
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      f.inv_diag_[c0 + a] = 1.0 / d;
      for (int b = 0; b < a; ++b) diagonal[triangle(static_cast<std::size_t>(a)) + static_cast<std::size_t>(b)] = block(a, b);
    }
    for (int b = 0; b < k; ++b)  // column by column for the updates; transposed at the end
      std::copy_n(w.block.data() + static_cast<std::size_t>(b) * static_cast<std::size_t>(h) + k, m,
                  below + static_cast<std::size_t>(b) * static_cast<std::size_t>(m));
    if (m > 0) link(s, node_of[rows[0]], w);
    return true;
  }
};

namespace {
// Room for n entries: v keeps its pages where they suffice and reserves a quarter more where they do not
// (each constraint set changes the factor's size a little, and on these virtual machines every fresh page
// costs microseconds: at 416k vertices, reallocating the values was 40,000 faults, half a refactor).
template <class T>
void reserve_with_room(std::vector<T>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  v.clear();  // nothing to copy into the new block
  v.reserve(n + n / 4);
}
}  // namespace

bool Factor::compute(const Eigen::SparseMatrix<double>& matrix, int parts, ThreadPool* pool) {
  single_.clear();  // of the old values
  if (build(matrix, parts, pool)) return true;
  *this = Factor{};  // a failed factorization leaves nothing half built behind
  return false;
}

bool Factor::build(const Eigen::SparseMatrix<double>& matrix, int parts, ThreadPool* pool) {
  const int n = static_cast<int>(matrix.cols());
  if (matrix.rows() != n) return false;
  // The lower triangle by columns, and by rows (row k: the columns c < k of its entries).
  std::vector<int> lower_start(static_cast<std::size_t>(n) + 1, 0), lower_row;
  std::vector<double> lower_value;
  lower_row.reserve(static_cast<std::size_t>(matrix.nonZeros()));
  lower_value.reserve(static_cast<std::size_t>(matrix.nonZeros()));
  std::vector<int> by_row_start(static_cast<std::size_t>(n) + 1, 0);
  for (int c = 0; c < n; ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(matrix, c); it; ++it)
      if (it.row() >= c) {
        lower_row.push_back(static_cast<int>(it.row()));
        lower_value.push_back(it.value());
        if (it.row() > c) ++by_row_start[static_cast<std::size_t>(it.row()) + 1];
      }
    lower_start[c + 1] = static_cast<int>(lower_row.size());
  }
  std::partial_sum(by_row_start.begin(), by_row_start.end(), by_row_start.begin());
  std::vector<int> by_row(static_cast<std::size_t>(by_row_start.back())), fill(by_row_start.begin(), by_row_start.end() - 1);
  for (int c = 0; c < n; ++c)
    for (int q = lower_start[c]; q < lower_start[c + 1]; ++q)
      if (const int r = lower_row[q]; r > c) by_row[fill[r]++] = c;

  // Elimination tree and column counts of L (diagonal included): row k of L is the union of the paths
  // from its entries' columns up the tree to k (the row subtree), walked once each with a mark.
  std::vector<int> parent(n, -1), count(n, 1), mark(n, -1);
  for (int k = 0; k < n; ++k) {
    mark[k] = k;
    for (int q = by_row_start[k]; q < by_row_start[k + 1]; ++q)
      for (int i = by_row[q]; mark[i] != k; i = parent[i]) {
        if (parent[i] < 0) parent[i] = k;
        ++count[i];
        mark[i] = k;
      }
  }
  // Column j-1 continues the supernode of column j when its structure is j's plus j itself: a column's
  // structure below its parent is a subset of the parent's, so the parent j and one more entry suffice.
  first_column_.assign(1, 0);
  for (int j = 1; j < n; ++j)
    if (!(parent[static_cast<std::size_t>(j) - 1] == j && count[static_cast<std::size_t>(j) - 1] == count[j] + 1))
      first_column_.push_back(j);
  if (n > 0) first_column_.push_back(n);
  const int nodes = supernodes();
  std::vector<int> node_of(static_cast<std::size_t>(n));
  row_start_.assign(nodes + 1, 0);
  value_start_.assign(nodes + 1, 0);
  for (int s = 0; s < nodes; ++s) {
    const int c0 = first_column_[s], c1 = first_column_[s + 1], k = c1 - c0;
    std::fill(node_of.begin() + c0, node_of.begin() + c1, s);
    const int below = count[static_cast<std::size_t>(c1) - 1] - 1;
    row_start_[s + 1] = row_start_[s] + below;
    value_start_[s + 1] =
        value_start_[s] + triangle(static_cast<std::size_t>(k)) + static_cast<std::size_t>(below) * static_cast<std::size_t>(k);
  }
  // Each supernode's rows: its columns' entries of A below it and its children's rows below it.
  rows_.resize(static_cast<std::size_t>(row_start_.back()));
  std::vector<int> child_head(nodes, -1), child_next(nodes, -1);
  std::fill(mark.begin(), mark.end(), -1);
  for (int s = 0; s < nodes; ++s) {
    const int c0 = first_column_[s], c1 = first_column_[s + 1];
    int* out = rows_.data() + row_start_[s];
    const int room = row_start_[s + 1] - row_start_[s];
    int len = 0;
    auto add = [&](int r) {
      if (r < c1 || mark[r] == s) return;
      mark[r] = s;
      if (len < room) out[len] = r;
      ++len;
    };
    for (int q = lower_start[c0]; q < lower_start[c1]; ++q) add(lower_row[q]);
    for (int d = child_head[s]; d >= 0; d = child_next[d])
      for (int q = row_start_[d]; q < row_start_[d + 1]; ++q) add(rows_[q]);
    if (len != room) return false;  // cannot happen: the counts are this structure's sizes
    std::sort(out, out + len);
    if (len > 0) {
      const int p = node_of[out[0]];
      child_next[s] = child_head[p];
      child_head[p] = s;
    }
  }

  reserve_with_room(values_, value_start_.back());
  values_.assign(value_start_.back(), 0.0);
  inv_diag_.assign(n, 0.0);
  plan(parts, node_of);
  find_runs();
  Numeric numeric{*this, lower_start, lower_row, lower_value, node_of, {}, {}, {}, {}};
  if (!numeric.run(pool)) return false;
  // The solve reads the blocks row by row.
  std::vector<double> work;
  for (int s = 0; s < nodes; ++s) {
    const int k = first_column_[s + 1] - first_column_[s];
    const int m = row_start_[s + 1] - row_start_[s];
    if (k == 1 || m == 0) continue;
    double* block = values_.data() + value_start_[s] + triangle(static_cast<std::size_t>(k));
    work.assign(block, block + static_cast<std::size_t>(m) * static_cast<std::size_t>(k));
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(block, m, k) =
        Eigen::Map<const Eigen::MatrixXd>(work.data(), m, k);
  }
  return true;
}

namespace {
constexpr std::ptrdiff_t prefetch_distance = 16384;  // bytes: 8k and 32k measured the same at 416k
}  // namespace

Factor::Layout Factor::layout() const {
  // Where the values fit in a cache the prefetches are only overhead (in the bench: 44k vertices, 9 MB of
  // values, 10% slower with them; 104k vertices, 30 MB, 20-25% faster).
  const std::ptrdiff_t prefetch = values_.size() * sizeof(double) > cache_resident_bytes ? prefetch_distance : 0;
  return {first_column_.data(), row_start_.data(), rows_.data(), value_start_.data(), values_.data(), inv_diag_.data(),
          run_.data(),          run_back_.data(),  prefetch};
}

bool Factor::partitioned() const { return !top_buffers_.empty(); }

void Factor::plan(int parts, const std::vector<int>& node_of) {
  const int nodes = supernodes();
  part_nodes_.assign(static_cast<std::size_t>(std::max(parts, 1)), {});
  top_nodes_.clear();
  top_columns_.clear();
  top_slot_.assign(static_cast<std::size_t>(rows()), -1);
  split_.assign(nodes, 0);
  top_buffers_.clear();
  if (parts <= 1 || rows() < 4096) {  // serial: everything is "top"
    top_nodes_.resize(nodes);
    std::iota(top_nodes_.begin(), top_nodes_.end(), 0);
    return;
  }
  auto width = [&](int s) { return first_column_[s + 1] - first_column_[s]; };
  auto below = [&](int s) { return row_start_[s + 1] - row_start_[s]; };
  // Supernodal elimination tree: a supernode's parent holds its first row below. Work: nonzeros in the subtree.
  std::vector<int> parent(nodes, -1);
  std::vector<double> own(static_cast<std::size_t>(nodes)), work(nodes, 0.0);
  for (int s = 0; s < nodes; ++s) {
    own[s] = static_cast<double>(value_start_[s + 1] - value_start_[s] + static_cast<std::size_t>(width(s)));
    work[s] += own[s];
    if (below(s) > 0) {
      const int p = node_of[rows_[row_start_[s]]];
      parent[s] = p;
      work[p] += work[s];
    }
  }
  std::vector<std::vector<int>> children(static_cast<std::size_t>(nodes));
  std::vector<int> roots;
  for (int s = 0; s < nodes; ++s) {
    if (parent[s] >= 0) children[parent[s]].push_back(s);
    else roots.push_back(s);
  }
  const double total = std::accumulate(roots.begin(), roots.end(), 0.0, [&](double sum, int r) { return sum + work[r]; });
  // Split the largest subtree of the frontier until a greedy assignment to the parts is balanced. The
  // frontier is a heap, and the assignment is tried only when the largest subtree fits a part: with a sort
  // and a try every step, a cone's apex of 40,000 triangles (6,000 splits, a frontier of 5,700) took 0.5 s.
  auto lighter = [&](int a, int b) { return work[a] < work[b] || (work[a] == work[b] && a < b); };  // a total order
  std::vector<int> frontier = roots;
  std::make_heap(frontier.begin(), frontier.end(), lighter);
  std::vector<char> is_top(nodes, 0);
  double top_work = 0.0;
  std::vector<std::vector<int>> assignment;
  const auto assign = [&] {  // largest first, each to the lightest part; returns the heaviest part's work
    std::vector<int> sorted = frontier;
    std::sort(sorted.begin(), sorted.end(), [&](int a, int b) { return lighter(b, a); });
    std::vector<double> load(parts, 0.0);
    assignment.assign(parts, {});
    for (int s : sorted) {
      const auto lightest = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
      load[lightest] += work[s];
      assignment[lightest].push_back(s);
    }
    return *std::max_element(load.begin(), load.end());
  };
  bool balanced = false;
  for (int step = 0; step < 100000; ++step) {
    const double ideal = (total - top_work) / parts;
    if (top_work > 0.2 * total || frontier.empty()) break;
    // The part that takes the largest subtree carries at least its work.
    balanced = work[frontier.front()] <= 1.05 * ideal && assign() <= 1.05 * ideal;
    if (balanced) break;
    std::pop_heap(frontier.begin(), frontier.end(), lighter);
    const int split = frontier.back();  // the largest
    frontier.pop_back();
    is_top[split] = 1;
    top_work += own[split];
    for (int c : children[split]) {
      frontier.push_back(c);
      std::push_heap(frontier.begin(), frontier.end(), lighter);
    }
  }
  if (!balanced) assign();  // the assignment of the frontier as it was left
  // Each part's supernodes: the nodes of its subtrees, in increasing order (descendants before ancestors).
  std::vector<int> owner(nodes, -1);
  for (std::size_t p = 0; p < assignment.size(); ++p)
    for (int root : assignment[p]) owner[root] = static_cast<int>(p);
  for (int s = nodes - 1; s >= 0; --s)  // parents have larger indices: inherit the owner top-down
    if (owner[s] < 0 && !is_top[s] && parent[s] >= 0) owner[s] = owner[parent[s]];
  for (int s = 0; s < nodes; ++s) {
    if (is_top[s]) {
      top_nodes_.push_back(s);
      for (int c = first_column_[s]; c < first_column_[s + 1]; ++c) {
        top_slot_[c] = static_cast<int>(top_columns_.size());
        top_columns_.push_back(c);
      }
    } else {
      part_nodes_[owner[s]].push_back(s);
    }
  }
  // A subtree supernode's rows are its ancestors' columns, in increasing order: local ones first, then top ones.
  for (int s = 0; s < nodes; ++s) {
    int r = 0;
    while (r < below(s) && top_slot_[rows_[row_start_[s] + r]] < 0) ++r;
    split_[s] = r;
  }
  top_buffers_.assign(parts, Vec4Array(top_columns_.size()));
}

void Factor::find_runs() {
  const auto nodes = static_cast<std::size_t>(supernodes());
  run_.assign(nodes, 0);
  run_back_.assign(nodes, 0);
  auto narrow = [&](int s) { return first_column_[s + 1] - first_column_[s] == 1; };
  auto mark = [&](const std::vector<int>& list) {
    for (std::size_t c = 0; c < list.size(); ++c) {
      const int s = list[c];
      if (!narrow(s)) continue;
      const bool follows = c > 0 && list[c - 1] == s - 1 && narrow(s - 1);
      run_back_[s] = follows ? run_back_[static_cast<std::size_t>(s) - 1] + 1 : 1;
    }
    for (std::size_t c = list.size(); c-- > 0;) {
      const int s = list[c];
      if (!narrow(s)) continue;
      const bool followed = c + 1 < list.size() && list[c + 1] == s + 1 && narrow(s + 1);
      run_[s] = followed ? run_[s + 1] + 1 : 1;
    }
  };
  for (const auto& list : part_nodes_) mark(list);
  mark(top_nodes_);
}

namespace {

// The solve streams the factor's values in order (backward: in reverse), but a supernode at a time, in
// short runs between which the hardware prefetcher loses track: each supernode asks for the lines of
// its own values shifted by `distance` bytes (Layout::prefetch), so that the stream stays that far ahead.
template <class T>
ARAP_INLINE void prefetch_values(const T* begin, const T* end, std::ptrdiff_t distance) {
  const auto first = (reinterpret_cast<std::uintptr_t>(begin) + static_cast<std::uintptr_t>(distance)) & ~std::uintptr_t(63);
  const auto last = reinterpret_cast<std::uintptr_t>(end) + static_cast<std::uintptr_t>(distance);
  for (std::uintptr_t line = first; line < last; line += 64) __builtin_prefetch(reinterpret_cast<const void*>(line));
}

// sum over b < k of row[b] x[b], with four accumulators so that consecutive multiply-adds do not wait
// on each other (the rows of wide supernodes are long).
template <class T>
ARAP_INLINE Vec4 dot(const T* row, const Vec4* x, int k) {
  Vec4 s0 = {}, s1 = {}, s2 = {}, s3 = {};
  int b = 0;
  for (; b + 3 < k; b += 4) {
    s0 += row[b] * x[b];
    s1 += row[b + 1] * x[b + 1];
    s2 += row[b + 2] * x[b + 2];
    s3 += row[b + 3] * x[b + 3];
  }
  for (; b < k; ++b) s0 += row[b] * x[b];
  return (s0 + s1) + (s2 + s3);
}

// One supernode of L y' = y: the diagonal block row by row (x_a = (y_a - sum_b L_ab x_b) / L_aa), then
// each row i below subtracts its row of the block times x from y_i, or adds it to the top buffer from
// `end` on. K > 0 is k known at compile time: most supernodes are one to four columns wide, where
// loops over k would be mostly overhead; K = 0 is any k. (One-column supernodes go by runs instead.)
template <int K, class T>
ARAP_INLINE void forward_node(int k_any, const T* diagonal, const double* inv_diag, const int* rows, int end, int m,
                              const int* top_slot, Vec4* x, Vec4* y, Vec4* top) {
  const int k = K > 0 ? K : k_any;
  for (int a = 0; a < k; ++a) x[a] = (x[a] - dot(diagonal + triangle(static_cast<std::size_t>(a)), x, a)) * inv_diag[a];
  const T* block = diagonal + triangle(static_cast<std::size_t>(k));
  int r = 0;
  if constexpr (K > 0) {
    Vec4 xs[K];
    for (int b = 0; b < K; ++b) xs[b] = x[b];
    const auto row_dot = [&](int i) {
      const T* row = block + static_cast<std::size_t>(i) * K;
      Vec4 sum = row[0] * xs[0];
      for (int b = 1; b < K; ++b) sum += row[b] * xs[b];
      return sum;
    };
    for (; r < end; ++r) y[rows[r]] -= row_dot(r);
    for (; r < m; ++r) top[top_slot[rows[r]]] += row_dot(r);
  } else {
    for (; r < end; ++r) y[rows[r]] -= dot(block + static_cast<std::size_t>(r) * static_cast<std::size_t>(k), x, k);
    for (; r < m; ++r) top[top_slot[rows[r]]] += dot(block + static_cast<std::size_t>(r) * static_cast<std::size_t>(k), x, k);
  }
}

// A run of `length` one-column supernodes from s0 (their columns and values follow each other): for
// each, x = y_c / L_cc, then y_r -= L_rc x for its rows r (from split[s] on into the top buffer, if any).
template <class T>
ARAP_INLINE void forward_run(int s0, int length, Factor::BasicLayout<T> f, const int* split, const int* top_slot, Vec4* y, Vec4* top) {
  const int c0 = f.first_column[s0];
  const int* row_start = f.row_start + s0;
  const T* value = f.values + f.value_start[s0] - row_start[0];  // value[q] belongs to row q
  if (f.prefetch != 0) prefetch_values(value + row_start[0], value + row_start[length], f.prefetch);
  for (int j = 0; j < length; ++j) {
    const Vec4 x = y[c0 + j] * f.inv_diag[c0 + j];
    y[c0 + j] = x;
    const int q1 = row_start[j + 1], end = top != nullptr ? row_start[j] + split[s0 + j] : q1;
    int q = row_start[j];
    for (; q < end; ++q) y[f.rows[q]] -= value[q] * x;
    for (; q < q1; ++q) top[top_slot[f.rows[q]]] += value[q] * x;
  }
}

// L y' = y over the supernodes `nodes`, in order. Rows at or past split[s] are top rows: with a buffer
// they collect there instead.
template <class T>
ARAP_INLINE void forward_nodes_of(const int* nodes, std::size_t count, Factor::BasicLayout<T> f, const int* split, const int* top_slot,
                                  Vec4* y, Vec4* top) {
  for (std::size_t c = 0; c < count; ++c) {
    const int s = nodes[c];
    if (const int length = f.run[s]; length > 0) {
      forward_run(s, length, f, split, top_slot, y, top);
      c += static_cast<std::size_t>(length) - 1;
      continue;
    }
    const int c0 = f.first_column[s], k = f.first_column[s + 1] - c0;
    const int m = f.row_start[s + 1] - f.row_start[s], end = top != nullptr ? split[s] : m;
    const T* diagonal = f.values + f.value_start[s];
    const double* inv_diag = f.inv_diag + c0;
    const int* rows = f.rows + f.row_start[s];
    if (f.prefetch != 0) prefetch_values(diagonal, f.values + f.value_start[s + 1], f.prefetch);
    switch (k) {
      case 2: forward_node<2>(k, diagonal, inv_diag, rows, end, m, top_slot, y + c0, y, top); break;
      case 3: forward_node<3>(k, diagonal, inv_diag, rows, end, m, top_slot, y + c0, y, top); break;
      case 4: forward_node<4>(k, diagonal, inv_diag, rows, end, m, top_slot, y + c0, y, top); break;
      default: forward_node<0>(k, diagonal, inv_diag, rows, end, m, top_slot, y + c0, y, top); break;
    }
  }
}

// x[b] -= sum over the m rows r of block[r k + b] y[rows[r]], for b < W: W columns of a block at once,
// their sums in registers, two rows at a time.
template <int W, class T>
ARAP_INLINE void gather_columns(const T* block, int k, const int* rows, int m, const Vec4* y, Vec4* x) {
  Vec4 s0[W] = {}, s1[W] = {};
  int r = 0;
  for (; r + 1 < m; r += 2) {
    const Vec4 y0 = y[rows[r]], y1 = y[rows[r + 1]];
    const T* p0 = block + static_cast<std::size_t>(r) * static_cast<std::size_t>(k);
    const T* p1 = p0 + k;
    for (int b = 0; b < W; ++b) {
      s0[b] += p0[b] * y0;
      s1[b] += p1[b] * y1;
    }
  }
  if (r < m) {
    const Vec4 y0 = y[rows[r]];
    const T* p0 = block + static_cast<std::size_t>(r) * static_cast<std::size_t>(k);
    for (int b = 0; b < W; ++b) s0[b] += p0[b] * y0;
  }
  for (int b = 0; b < W; ++b) x[b] -= s0[b] + s1[b];
}

// One supernode of L^T x = y': its block's columns against the rows below (already solved), then its
// diagonal block from the bottom row up. K as in forward_node.
template <int K, class T>
ARAP_INLINE void backward_node(int k_any, const T* diagonal, const double* inv_diag, const int* rows, int m, Vec4* x,
                               const Vec4* y) {
  const int k = K > 0 ? K : k_any;
  const T* block = diagonal + triangle(static_cast<std::size_t>(k));
  if constexpr (K > 0) {
    gather_columns<K>(block, K, rows, m, y, x);
  } else {
    int b = 0;
    for (; b + 8 <= k; b += 8) gather_columns<8>(block + b, k, rows, m, y, x + b);
    for (; b + 4 <= k; b += 4) gather_columns<4>(block + b, k, rows, m, y, x + b);
    switch (k - b) {
      case 3: gather_columns<3>(block + b, k, rows, m, y, x + b); break;
      case 2: gather_columns<2>(block + b, k, rows, m, y, x + b); break;
      case 1: gather_columns<1>(block + b, k, rows, m, y, x + b); break;
      default: break;
    }
  }
  for (int a = k - 1; a >= 0; --a) {
    x[a] *= inv_diag[a];
    const T* row = diagonal + triangle(static_cast<std::size_t>(a));
    for (int e = 0; e < a; ++e) x[e] -= row[e] * x[a];
  }
}

// The run of `length` one-column supernodes that ends at s1, from there back: x_c = (y_c - sum over its
// rows r of L_rc x_r) / L_cc.
template <class T>
ARAP_INLINE void backward_run(int s1, int length, Factor::BasicLayout<T> f, Vec4* y) {
  const int s0 = s1 - length + 1, c0 = f.first_column[s0];
  const int* row_start = f.row_start + s0;
  const T* value = f.values + f.value_start[s0] - row_start[0];
  if (f.prefetch != 0) prefetch_values(value + row_start[0], value + row_start[length], -f.prefetch);
  for (int j = length - 1; j >= 0; --j) {
    Vec4 s0_sum = {}, s1_sum = {};
    const int q0 = row_start[j], q1 = row_start[j + 1];
    int q = q0;
    for (; q + 1 < q1; q += 2) {
      s0_sum += value[q] * y[f.rows[q]];
      s1_sum += value[q + 1] * y[f.rows[q + 1]];
    }
    if (q < q1) s0_sum += value[q] * y[f.rows[q]];
    y[c0 + j] = (y[c0 + j] - (s0_sum + s1_sum)) * f.inv_diag[c0 + j];
  }
}

// L^T x = y' over the supernodes `nodes`, from the last.
template <class T>
ARAP_INLINE void backward_nodes_of(const int* nodes, std::size_t count, Factor::BasicLayout<T> f, Vec4* y) {
  for (std::size_t c = count; c-- > 0;) {
    const int s = nodes[c];
    if (const int length = f.run_back[s]; length > 0) {
      backward_run(s, length, f, y);
      c -= static_cast<std::size_t>(length) - 1;
      continue;
    }
    const int c0 = f.first_column[s], k = f.first_column[s + 1] - c0;
    const int m = f.row_start[s + 1] - f.row_start[s];
    const T* diagonal = f.values + f.value_start[s];
    const double* inv_diag = f.inv_diag + c0;
    const int* rows = f.rows + f.row_start[s];
    if (f.prefetch != 0) prefetch_values(diagonal, f.values + f.value_start[s + 1], -f.prefetch);
    switch (k) {
      case 2: backward_node<2>(k, diagonal, inv_diag, rows, m, y + c0, y); break;
      case 3: backward_node<3>(k, diagonal, inv_diag, rows, m, y + c0, y); break;
      case 4: backward_node<4>(k, diagonal, inv_diag, rows, m, y + c0, y); break;
      default: backward_node<0>(k, diagonal, inv_diag, rows, m, y + c0, y); break;
    }
  }
}

// The kernels for each value type, each built for several instruction sets.
ARAP_SIMD_CLONES void forward_nodes(const int* nodes, std::size_t count, Factor::Layout f, const int* split, const int* top_slot,
                                    Vec4* y, Vec4* top) {
  forward_nodes_of(nodes, count, f, split, top_slot, y, top);
}
ARAP_SIMD_CLONES void forward_nodes(const int* nodes, std::size_t count, Factor::BasicLayout<float> f, const int* split,
                                    const int* top_slot, Vec4* y, Vec4* top) {
  forward_nodes_of(nodes, count, f, split, top_slot, y, top);
}
ARAP_SIMD_CLONES void backward_nodes(const int* nodes, std::size_t count, Factor::Layout f, Vec4* y) {
  backward_nodes_of(nodes, count, f, y);
}
ARAP_SIMD_CLONES void backward_nodes(const int* nodes, std::size_t count, Factor::BasicLayout<float> f, Vec4* y) {
  backward_nodes_of(nodes, count, f, y);
}

}  // namespace

void Factor::solve_in_place(Vec4* y, ThreadPool* pool) const { solve_with(layout(), y, pool); }

void Factor::keep_single_precision() {
  if (!single_.empty() || values_.empty()) return;
  reserve_with_room(single_, values_.size());
  single_.assign(values_.begin(), values_.end());
}

void Factor::solve_single_in_place(Vec4* y, ThreadPool* pool) const {
  if (single_.empty()) return solve_in_place(y, pool);  // (compute() empties it with the old values)
  const Layout d = layout();
  const BasicLayout<float> f{d.first_column, d.row_start, d.rows,     d.value_start, single_.data(),
                             d.inv_diag,     d.run,       d.run_back, d.prefetch};
  solve_with(f, y, pool);
}

template <class T>
void Factor::solve_with(const BasicLayout<T>& f, Vec4* y, ThreadPool* pool) const {
  const auto forward = [&](const std::vector<int>& nodes, Vec4* top) {
    forward_nodes(nodes.data(), nodes.size(), f, split_.data(), top_slot_.data(), y, top);
  };
  const auto backward = [&](const std::vector<int>& nodes) { backward_nodes(nodes.data(), nodes.size(), f, y); };
  const std::size_t parts = part_nodes_.size();
  if (!partitioned()) {  // everything is top
    forward(top_nodes_, nullptr);
    backward(top_nodes_);
    return;
  }
  // The parts on the pool's threads or on the caller's, the same sums in the same order either way.
  const auto for_parts = [&](const std::function<void(std::size_t, std::size_t)>& fn) {
    if (pool) pool->parallel_for(parts, fn, 0);
    else fn(0, parts);
  };
  for_parts([&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      std::fill(top_buffers_[p].begin(), top_buffers_[p].end(), Vec4{});
      forward(part_nodes_[p], top_buffers_[p].data());
    }
  });
  for (std::size_t t = 0; t < top_columns_.size(); ++t)
    for (const auto& buffer : top_buffers_) y[top_columns_[t]] -= buffer[t];
  forward(top_nodes_, nullptr);
  backward(top_nodes_);
  for_parts([&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) backward(part_nodes_[p]);
  });
}

void Factor::solve_in_place(Positions& b, ThreadPool* pool) const {
  Vec4Array y(static_cast<std::size_t>(rows()));
  for (int i = 0; i < rows(); ++i) y[i] = Vec4{b(i, 0), b(i, 1), b(i, 2), 0.0};
  solve_in_place(y.data(), pool);
  for (int i = 0; i < rows(); ++i)
    for (int k = 0; k < 3; ++k) b(i, k) = y[i][k];
}

}  // namespace arap
