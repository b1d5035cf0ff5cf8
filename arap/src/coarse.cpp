#include "coarse.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <tuple>

namespace arap {

namespace {

using Clock = std::chrono::steady_clock;

// A vertex blends the nodes whose distance exceeds its nearest's by less than this many node spacings
// (sqrt(area / nodes)), with weights (1 - excess / band)^2. bunny00 to 1e-3 with 64 nodes: 52 iterations
// with 0.5, 117 with 0.25, and 164 with two nodes per vertex at most instead of three.
constexpr double band_spacings = 0.5;

// The sums over cells and vertices run in this many fixed parts, each into its own buffer, added in order:
// the same result for any thread count.
constexpr int fixed_parts = 4;

}  // namespace

CoarseSpace::CoarseSpace(const Mesh& rest, const Cells& cells, int nodes, int per_vertex) {
  const int n = rest.vertex_count();
  const auto pos = [&](int v) -> Eigen::Vector3d { return rest.positions.row(v).transpose(); };
  std::vector<double> length(static_cast<std::size_t>(cells.ring_end(n - 1)));  // per ring entry
  for (int v = 0; v < n; ++v)
    for (int q = cells.ring_begin(v); q < cells.ring_end(v); ++q)
      length[static_cast<std::size_t>(q)] = (pos(v) - pos(cells.neighbour(q))).norm();
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Farthest-point sampling: each new node is the vertex farthest from the nodes so far, by one Dijkstra
  // from it that stops where it no longer brings a vertex closer.
  std::vector<double> dist(static_cast<std::size_t>(n), inf);
  for (int v = 0; v < n; ++v)
    if (cells.ring_begin(v) == cells.ring_end(v)) dist[static_cast<std::size_t>(v)] = 0.0;  // isolated: no node
  std::vector<int> seeds;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int k = 0; k < nodes; ++k) {
    const int next = static_cast<int>(std::max_element(dist.begin(), dist.end()) - dist.begin());
    if (!(dist[static_cast<std::size_t>(next)] > 0.0)) break;
    seeds.push_back(next);
    dist[static_cast<std::size_t>(next)] = 0.0;
    heap.push({0.0, next});
    while (!heap.empty()) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (d > dist[static_cast<std::size_t>(v)]) continue;
      for (int q = cells.ring_begin(v); q < cells.ring_end(v); ++q) {
        const int m = cells.neighbour(q);
        const double nd = d + length[static_cast<std::size_t>(q)];
        if (nd < dist[static_cast<std::size_t>(m)]) {
          dist[static_cast<std::size_t>(m)] = nd;
          heap.push({nd, m});
        }
      }
    }
  }
  nodes_ = static_cast<int>(seeds.size());
  seeds_ = seeds;
  double area = 0.0;
  for (int f = 0; f < rest.triangle_count(); ++f)
    area += 0.5 * (pos(rest.triangles(f, 1)) - pos(rest.triangles(f, 0))).cross(pos(rest.triangles(f, 2)) - pos(rest.triangles(f, 0))).norm();
  const double spacing = std::max(std::sqrt(area / std::max(static_cast<int>(seeds.size()), 1)), 1e-300);
  spacing_ = spacing;
  const double band = band_spacings * spacing;
  // The `per_vertex` nearest nodes of each vertex within the band beyond its nearest (dist, from the
  // sampling): Dijkstra from all nodes at once, each vertex settled once per node, at most per_vertex times,
  // and no wave carried past the band.
  const int k_max = std::max(1, per_vertex);
  std::vector<int> count(static_cast<std::size_t>(n), 0);
  std::vector<std::pair<int, double>> hits(static_cast<std::size_t>(n) * static_cast<std::size_t>(k_max));
  const auto has = [&](int v, int s) {
    for (int k = 0; k < count[static_cast<std::size_t>(v)]; ++k)
      if (hits[static_cast<std::size_t>(v) * k_max + k].first == s) return true;
    return false;
  };
  using Wave = std::tuple<double, int, int>;  // distance, vertex, node
  std::priority_queue<Wave, std::vector<Wave>, std::greater<Wave>> waves;
  for (int s = 0; s < nodes_; ++s) waves.push({0.0, seeds[static_cast<std::size_t>(s)], s});
  while (!waves.empty()) {
    const auto [d, v, s] = waves.top();
    waves.pop();
    if (count[static_cast<std::size_t>(v)] == k_max || has(v, s)) continue;
    hits[static_cast<std::size_t>(v) * k_max + count[static_cast<std::size_t>(v)]++] = {s, d};
    for (int q = cells.ring_begin(v); q < cells.ring_end(v); ++q) {
      const int m = cells.neighbour(q);
      const double nd = d + length[static_cast<std::size_t>(q)];
      if (nd < dist[static_cast<std::size_t>(m)] + band && count[static_cast<std::size_t>(m)] < k_max && !has(m, s))
        waves.push({nd, m, s});
    }
  }
  weight_start_.assign(static_cast<std::size_t>(n) + 1, 0);
  for (int v = 0; v < n; ++v) {
    const int c = count[static_cast<std::size_t>(v)];
    const auto* h = hits.data() + static_cast<std::size_t>(v) * k_max;  // by increasing distance
    double total = 0.0;
    const std::size_t first = weights_.size();
    for (int k = 0; k < c; ++k) {
      const double t = k_max == 1 ? 0.0 : (h[k].second - h[0].second) / band;
      if (t >= 1.0) break;
      const double w = (1.0 - t) * (1.0 - t);
      total += w;
      Weight x{h[k].first, w, {}};
      const Eigen::Vector3d local = (pos(v) - pos(seeds[static_cast<std::size_t>(h[k].first)])) / spacing;
      x.basis[0] = local.x(), x.basis[1] = local.y(), x.basis[2] = local.z(), x.basis[3] = 1.0;
      weights_.push_back(x);
    }
    for (std::size_t k = first; k < weights_.size(); ++k) {
      weights_[k].phi /= total;
      for (double& b : weights_[k].basis) b *= weights_[k].phi;
    }
    weight_start_[static_cast<std::size_t>(v) + 1] = static_cast<int>(weights_.size());
  }
}

int CoarseSpace::block_of(int a, int b) const {
  const auto first = block_col_.begin() + block_start_[static_cast<std::size_t>(a)],
             last = block_col_.begin() + block_start_[static_cast<std::size_t>(a) + 1];
  return static_cast<int>(std::lower_bound(first, last, b) - block_col_.begin());
}

void CoarseSpace::set_free(const std::vector<char>& constrained, const Cells& cells) {
  constrained_ = constrained;
  const int n = static_cast<int>(constrained.size());
  // The nodes reaching each cell (through its free vertices), and the block pattern from them.
  cell_start_.assign(static_cast<std::size_t>(n) + 1, 0);
  cell_nodes_.clear();
  std::vector<std::vector<int>> pattern(static_cast<std::size_t>(nodes_));
  std::vector<int> here;
  for (int i = 0; i < n; ++i) {
    here.clear();
    const auto add = [&](int v) {
      if (constrained[static_cast<std::size_t>(v)]) return;
      for (int k = weight_start_[static_cast<std::size_t>(v)]; k < weight_start_[static_cast<std::size_t>(v) + 1]; ++k)
        here.push_back(weights_[static_cast<std::size_t>(k)].node);
    };
    add(i);
    for (int q = cells.ring_begin(i); q < cells.ring_end(i); ++q) add(cells.neighbour(q));
    std::sort(here.begin(), here.end());
    here.erase(std::unique(here.begin(), here.end()), here.end());
    cell_nodes_.insert(cell_nodes_.end(), here.begin(), here.end());
    cell_start_[static_cast<std::size_t>(i) + 1] = static_cast<int>(cell_nodes_.size());
    for (int a : here)
      for (int b : here)
        if (b <= a) pattern[static_cast<std::size_t>(a)].push_back(b);
  }
  block_start_.assign(static_cast<std::size_t>(nodes_) + 1, 0);
  block_col_.clear();
  for (int a = 0; a < nodes_; ++a) {
    auto& p = pattern[static_cast<std::size_t>(a)];
    p.push_back(a);  // every diagonal block, for the regularisation
    std::sort(p.begin(), p.end());
    p.erase(std::unique(p.begin(), p.end()), p.end());
    block_col_.insert(block_col_.end(), p.begin(), p.end());
    block_start_[static_cast<std::size_t>(a) + 1] = static_cast<int>(block_col_.size());
  }
  // The L_w part: sum over edges of w (Phi_i - Phi_j)^T (Phi_i - Phi_j), 4 x 4 per pair of nodes (the same
  // for each coordinate), then spread over the coordinates' diagonal blocks.
  std::vector<double> scalar(block_col_.size() * 16, 0.0);
  struct Entry {
    int node;
    double b[4];
  };
  std::vector<Entry> diff;
  cells.for_each_neighbour([&](int i, int m, double w) {
    if (i >= m) return;
    diff.clear();  // Phi_i - Phi_m, one entry per node
    for (int v : {i, m}) {
      if (constrained[static_cast<std::size_t>(v)]) continue;
      const double sign = v == i ? 1.0 : -1.0;
      for (int k = weight_start_[static_cast<std::size_t>(v)]; k < weight_start_[static_cast<std::size_t>(v) + 1]; ++k) {
        const Weight& x = weights_[static_cast<std::size_t>(k)];
        auto at = std::find_if(diff.begin(), diff.end(), [&](const Entry& e) { return e.node == x.node; });
        if (at == diff.end()) at = diff.insert(diff.end(), Entry{x.node, {0, 0, 0, 0}});
        for (int c = 0; c < 4; ++c) at->b[c] += sign * x.basis[c];
      }
    }
    for (const Entry& a : diff)
      for (const Entry& b : diff) {
        if (b.node > a.node) continue;  // the lower blocks only
        double* block = scalar.data() + static_cast<std::size_t>(block_of(a.node, b.node)) * 16;
        for (int c = 0; c < 4; ++c) {
          const double wb = w * b.b[c];
          for (int r = 0; r < 4; ++r) block[c * 4 + r] += a.b[r] * wb;
        }
      }
  });
  l_part_.assign(block_col_.size() * 144, 0.0);
  for (std::size_t k = 0; k < block_col_.size(); ++k)
    for (int d = 0; d < 3; ++d)
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) l_part_[k * 144 + static_cast<std::size_t>((4 * d + c) * 12 + 4 * d + r)] = scalar[k * 16 + static_cast<std::size_t>(c * 4 + r)];
  // The matrix's lower triangle.
  const int size = 12 * nodes_;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(block_col_.size() * 144);
  for (int a = 0; a < nodes_; ++a)
    for (int k = block_start_[static_cast<std::size_t>(a)]; k < block_start_[static_cast<std::size_t>(a) + 1]; ++k) {
      const int b = block_col_[static_cast<std::size_t>(k)];
      for (int c = 0; c < 12; ++c)
        for (int r = a == b ? c : 0; r < 12; ++r) t.emplace_back(12 * a + r, 12 * b + c, 1.0);
    }
  matrix_.resize(size, size);
  matrix_.setFromTriplets(t.begin(), t.end());
  llt_.analyzePattern(matrix_);
  analysed_ = true;
  ready_ = false;
}

bool CoarseSpace::assemble(const Cells& cells, const Rotation* r, const Eigen::Matrix3d* t, double kappa, ThreadPool& pool) {
  const auto t0 = Clock::now();
  ready_ = false;
  if (!analysed_ || nodes_ == 0) return false;
  const int n = static_cast<int>(constrained_.size());
  const int parts = fixed_parts;
  scratch_.resize(static_cast<std::size_t>(parts));
  pool.parallel_for(static_cast<std::size_t>(parts), [&](std::size_t begin, std::size_t end) {
    for (std::size_t part = begin; part < end; ++part) {
      std::vector<double>& acc = scratch_[part];
      acc.assign(l_part_.size(), 0.0);
      std::vector<double> g;  // G_i = B_i P, 3 x 12k row-major; then W = L^T G with T_i = L L^T
      const int from = static_cast<int>(static_cast<long long>(n) * static_cast<long long>(part) / parts);
      const int to = static_cast<int>(static_cast<long long>(n) * static_cast<long long>(part + 1) / parts);
      for (int i = from; i < to; ++i) {
        const int* nodes = cell_nodes_.data() + cell_start_[static_cast<std::size_t>(i)];
        const int k = cell_start_[static_cast<std::size_t>(i) + 1] - cell_start_[static_cast<std::size_t>(i)];
        if (k == 0) continue;
        const int width = 12 * k;
        g.assign(static_cast<std::size_t>(3 * width), 0.0);
        const Eigen::Matrix3d rt = Eigen::Map<const Eigen::Matrix3d>(r[i].c).transpose();
        const auto add = [&](int v, const Eigen::Matrix3d& d) {
          if (constrained_[static_cast<std::size_t>(v)]) return;
          for (int w = weight_start_[static_cast<std::size_t>(v)]; w < weight_start_[static_cast<std::size_t>(v) + 1]; ++w) {
            const Weight& x = weights_[static_cast<std::size_t>(w)];
            const int b = static_cast<int>(std::lower_bound(nodes, nodes + k, x.node) - nodes);
            for (int row = 0; row < 3; ++row) {
              double* out = g.data() + row * width + 12 * b;
              for (int c = 0; c < 3; ++c)
                for (int a = 0; a < 4; ++a) out[4 * c + a] += d(row, c) * x.basis[a];
            }
          }
        };
        Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
        for (int q = cells.ring_begin(i); q < cells.ring_end(i); ++q) {
          const Vec4 u = cells.term(i, q);
          Eigen::Matrix3d cross;
          cross << 0, -u[2], u[1], u[2], 0, -u[0], -u[1], u[0], 0;
          const Eigen::Matrix3d d = cross * rt;  // a_i = sum_q [u_q]x R^T (v_m - v_i)
          sum += d;
          add(cells.neighbour(q), d);
        }
        add(i, -sum);
        Eigen::LLT<Eigen::Matrix3d> llt(t[i]);
        if (llt.info() != Eigen::Success) continue;  // leaving the term out only stiffens A_c
        const Eigen::Matrix3d lt = llt.matrixU();     // L^T
        for (int col = 0; col < width; ++col) {
          const double g0 = g[col], g1 = g[width + col], g2 = g[2 * width + col];
          g[col] = lt(0, 0) * g0 + lt(0, 1) * g1 + lt(0, 2) * g2;
          g[width + col] = lt(1, 1) * g1 + lt(1, 2) * g2;
          g[2 * width + col] = lt(2, 2) * g2;
        }
        const double scale = 1.0 / kappa;
        for (int a = 0; a < k; ++a)
          for (int b = 0; b <= a; ++b) {
            double* block = acc.data() + static_cast<std::size_t>(block_of(nodes[a], nodes[b])) * 144;
            const double *wa0 = g.data() + 12 * a, *wa1 = wa0 + width, *wa2 = wa1 + width;
            const double *wb0 = g.data() + 12 * b, *wb1 = wb0 + width, *wb2 = wb1 + width;
            for (int c = 0; c < 12; ++c) {
              const double b0 = scale * wb0[c], b1 = scale * wb1[c], b2 = scale * wb2[c];
              for (int rr = 0; rr < 12; ++rr) block[c * 12 + rr] -= wa0[rr] * b0 + wa1[rr] * b1 + wa2[rr] * b2;
            }
          }
      }
    }
  }, 1);
  values_ = l_part_;
  for (const auto& acc : scratch_)
    for (std::size_t k = 0; k < values_.size(); ++k) values_[k] += acc[k];
  double diagonal = 0.0;
  for (int a = 0; a < nodes_; ++a) {
    const double* block = l_part_.data() + static_cast<std::size_t>(block_of(a, a)) * 144;
    for (int j = 0; j < 12; ++j) diagonal = std::max(diagonal, block[j * 13]);
  }
  const double regular = 1e-10 * std::max(diagonal, 1e-300);
  for (int col = 0; col < matrix_.outerSize(); ++col) {
    const int b = col / 12, c = col % 12;
    for (Eigen::SparseMatrix<double>::InnerIterator it(matrix_, col); it; ++it) {
      const int a = static_cast<int>(it.row()) / 12, rr = static_cast<int>(it.row()) % 12;
      it.valueRef() = values_[static_cast<std::size_t>(block_of(a, b)) * 144 + static_cast<std::size_t>(c * 12 + rr)] +
                      (it.row() == col ? regular : 0.0);
    }
  }
  const auto tf = Clock::now();
  llt_.factorize(matrix_);
  factor_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - tf).count();
  ready_ = llt_.info() == Eigen::Success;
  assemble_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return ready_;
}

void CoarseSpace::restrict_to(const Vec4* res, Eigen::VectorXd& y, ThreadPool* pool) const {
  const int n = static_cast<int>(constrained_.size());
  const int parts = fixed_parts;
  partial_.resize(static_cast<std::size_t>(parts));
  const auto part = [&](std::size_t k) {
    Eigen::VectorXd& out = partial_[k];
    out.setZero(12 * nodes_);
    const int from = static_cast<int>(static_cast<long long>(n) * static_cast<long long>(k) / parts);
    const int to = static_cast<int>(static_cast<long long>(n) * static_cast<long long>(k + 1) / parts);
    for (int v = from; v < to; ++v) {
      if (constrained_[static_cast<std::size_t>(v)]) continue;
      for (int w = weight_start_[static_cast<std::size_t>(v)]; w < weight_start_[static_cast<std::size_t>(v) + 1]; ++w) {
        const Weight& x = weights_[static_cast<std::size_t>(w)];
        double* o = out.data() + 12 * x.node;
        for (int c = 0; c < 3; ++c)
          for (int a = 0; a < 4; ++a) o[4 * c + a] += res[v][c] * x.basis[a];
      }
    }
  };
  const auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) part(k);
  };
  if (pool)
    pool->parallel_for(static_cast<std::size_t>(parts), run, 1);
  else
    run(0, static_cast<std::size_t>(parts));
  y = partial_[0];
  for (int k = 1; k < parts; ++k) y += partial_[static_cast<std::size_t>(k)];
}

void CoarseSpace::prolong_add(const Eigen::VectorXd& y, Vec4* z, ThreadPool* pool) const {
  const auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      if (constrained_[v]) continue;
      for (int w = weight_start_[v]; w < weight_start_[v + 1]; ++w) {
        const Weight& x = weights_[static_cast<std::size_t>(w)];
        const double* c4 = y.data() + 12 * x.node;
        for (int c = 0; c < 3; ++c)
          z[v][c] += x.basis[0] * c4[4 * c] + x.basis[1] * c4[4 * c + 1] + x.basis[2] * c4[4 * c + 2] + x.basis[3] * c4[4 * c + 3];
      }
    }
  };
  if (pool)
    pool->parallel_for(constrained_.size(), run);
  else
    run(0, constrained_.size());
}

bool CoarseSpace::apply(const Vec4* res, Vec4* z, ThreadPool& pool) const {
  if (!ready_) return false;
  restrict_to(res, y_, &pool);
  y_ = llt_.solve(y_);
  prolong_add(y_, z, &pool);
  return true;
}

}  // namespace arap
