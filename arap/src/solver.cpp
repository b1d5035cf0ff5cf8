#include "arap/solver.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "anderson.h"
#include "lbfgs.h"
#include "arap/rotation.h"
#include "cells.h"
#include "coarse.h"
#include "factor.h"
#include "huge_pages.h"
#include "ordering.h"
#include "rotation_batch.h"
#include "thread_pool.h"
#include "union_find.h"

namespace arap {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

struct Edge {
  int i, j;  // i < j
  double w;
};

}  // namespace

const char* to_string(Energy e) {
  switch (e) {
    case Energy::spokes: return "spokes";
    case Energy::spokes_and_rims: return "spokes-and-rims";
    case Energy::smooth_rotations: return "smooth-rotations";
  }
  return "?";
}

bool parse_energy(const std::string& text, Energy& out) {
  for (Energy e : energies)
    if (text == to_string(e)) {
      out = e;
      return true;
    }
  return false;
}

const char* to_string(Acceleration a) {
  switch (a) {
    case Acceleration::none: return "none";
    case Acceleration::anderson: return "anderson";
    case Acceleration::newton: return "newton";
    case Acceleration::lbfgs: return "lbfgs";
    case Acceleration::two_level: return "two-level";
    case Acceleration::hybrid: return "hybrid";
  }
  return "?";
}

bool parse_acceleration(const std::string& text, Acceleration& out) {
  for (Acceleration a : accelerations)
    if (text == to_string(a)) {
      out = a;
      return true;
    }
  return false;
}

// Inside, vertices are renumbered by a fill-reducing order (ordering.h): `rest`, `current` and every
// per-vertex array use the internal numbering; the public API speaks the caller's, and converts at the
// boundary.
struct Solver::Impl {
  Mesh rest;
  std::vector<int> order;  // internal vertex k is the caller's vertex order[k]
  std::vector<int> rank;   // the caller's vertex v is internal vertex rank[v]
  SolverOptions options;
  std::unique_ptr<Cells> cells;  // built after the renumbering
  CornerWeights corners;         // the weights the cells were built from (vertex_energies)
  ThreadPool pool;
  std::vector<Edge> edges;         // undirected, with w_ij summed over the edge's triangles, sorted by (i, j)
  std::vector<double> weight_sum;  // per vertex, the sum of its edges' weights (its Laplacian diagonal)
  std::vector<int> component;      // connected component of each vertex
  int component_count = 0;
  double setup_ms = 0.0;   // ordering, weights and cells
  double factor_ms = 0.0;  // the last assembly and factorization
  int factorizations = 0;

  // Constraints.
  std::vector<char> constrained;    // per vertex: fixed, handle, or in a component without constraints
  std::vector<int> fixed, handles;  // internal numbering
  std::vector<int> handles_given;   // the caller's numbering, as given
  Positions targets;                // #handles by 3
  Eigen::RowVector3d rest_centre;   // of the rest bounding box, and its diagonal: the reach of a target
  double rest_diagonal = 0.0;
  bool any_constraint = false;
  std::vector<int> free_vertices;   // the unconstrained vertices, increasing
  std::vector<int> coupling_start;  // per free vertex (by its index in free_vertices), its constrained neighbours
  std::vector<Coupling> coupling;
  // The system over all vertices, a constrained vertex's row and column being the identity's: its
  // right-hand side is its position, which the solve leaves as it is, so one array holds the pose, the
  // right-hand side and the solution in turn, with no gather or scatter around the solve.
  Factor factor;
  bool system_ready = true;  // false after set_constraints failed to factor, until it succeeds
  const SolveTimings* running = nullptr;  // the timings of the solve in progress (progress_timings)

  // Iteration state: the pose and the warm start.
  Vec4Array current;
  // The last two rotations of each cell as quaternions (w, x, y, z). They only start Newton's method,
  // which converges to double precision from them, so single precision serves and halves their memory
  // traffic. Laid out as the batches read them: per batch of cells, its w's, then its x's, y's and z's
  // (RotationBatch::size each), so a batch loads and stores them as contiguous vectors.
  // rotations[newest] holds the last ones, rotations[1 - newest] the ones before, which the next local
  // step overwrites with its own (then newest flips): no copy.
  std::vector<float> rotations[2];
  int newest = 0;
  std::vector<Rotation, CacheAligned<Rotation>> r;  // batches start on cache lines (stream_rotations)
  // Whether the local step writes r past the caches: only where r could not stay in them until the
  // right-hand side reads it (armadillo, 1.9 MB: the right-hand side 0.5 -> 0.8 ms when streamed; 416k
  // vertices, 30 MB: the local step 2-3 ms faster).
  bool stream_r = false;
  // Per batch of cells, the sum of its cells' sum c |e'|^2 - 2 tr(R S): the energy is their sum in batch
  // order (no per-cell arrays to write and read again, and the same sum for any thread count).
  std::vector<double> batch_energy;

  // Smooth rotations (Levi & Gotsman): each rotation is fitted to its cell's covariance plus
  // bend * sum_j w_ij R_j^T. Neighbours couple, so the cells are fitted colour by colour (no two
  // neighbours share a colour): each fit is then the exact minimum over R_i with the others held, so the
  // energy cannot rise, and the result does not depend on the thread count.
  struct Neighbour {
    int vertex;
    double w;
  };
  bool smooth = false;
  double bend = 0.0;                          // alpha times the rest area
  std::vector<int> ring_start;                // vertex i's neighbours are ring[ring_start[i] .. ring_start[i+1]]
  std::vector<Neighbour> ring;
  std::vector<int> colour_start, by_colour;   // the vertices of colour c: by_colour[colour_start[c] .. colour_start[c+1]]
  std::vector<Eigen::Matrix3d> cov;           // S_i of the last local step
  std::vector<double> deformed_sq;            // per cell
  std::vector<Eigen::Quaterniond> warm, saved_warm;  // the fits' warm starts
  std::vector<Rotation, CacheAligned<Rotation>> saved_r;
  // The rotation field's coupled step. With the pose held, the rotations' terms are f(R) = -2 sum_i
  // tr(R_i S_i) + bend sum_ij w_ij |R_i - R_j|^2. A sweep fits each R_i with its neighbours held, so it carries
  // the coupling one ring at a time while the coupling reaches about sqrt(alpha N) rings: the sweeps alone
  // needed about alpha N iterations (armadillo 451 to 1e-3, armadillo.sub1 2,061). So before each sweep, one
  // Gauss-Newton step on all the rotations at once: R_i <- exp([w_i]) R_i with H w = -g, g_i = -2 axial(R_i
  // T_i) (T_i the sweep's matrix, S_i + bend sum_j w_ij R_j^T), and H = 4 (k + bend L), k_i half the trace of
  // the cell's rest inertia sum_j w_ij e e^T: f's Hessian at a smooth field with its data blocks made
  // isotropic, hence constant, of the global step's sparsity and factored once. It is kept only where it
  // lowers E (armadillo: 7 iterations to 1e-3; sub1: 7).
  Factor field;
  bool field_ready = false;
  std::vector<Rotation, CacheAligned<Rotation>> field_r;  // the turned rotations, swapped in if kept
  Vec4Array field_w;  // the turns, kept across steps like the solver's other buffers of this size
  bool prefetch_rings = false;  // the rotations leave the caches between passes: prefetch the neighbours' (setup_smooth)

  Impl(const Mesh& m, SolverOptions o) : order(fill_reducing_order(m)), options(o), pool(std::max(1, o.threads)) {
    rest = permute_vertices(m, order);
    rank.resize(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) rank[order[k]] = static_cast<int>(k);
  }

  static Vec4 padded(const Eigen::Ref<const Eigen::RowVector3d>& v) { return Vec4{v[0], v[1], v[2], 0.0}; }

  Positions to_caller(const Vec4Array& internal) const {
    Positions out(static_cast<Eigen::Index>(internal.size()), 3);
    for (std::size_t k = 0; k < order.size(); ++k)
      for (int c = 0; c < 3; ++c) out(order[k], c) = internal[k][c];
    return out;
  }

  // The caller's pose in the internal numbering.
  Vec4Array to_internal(const Positions& pose) const {
    Vec4Array out(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = padded(pose.row(order[k]));
    return out;
  }
  void set_rest() {
    for (int v = 0; v < rest.vertex_count(); ++v) current[v] = padded(rest.positions.row(v));
  }

  // The free vertices' coordinates as one vector (Anderson's unknowns), and back.
  // (On the pool: at 416k vertices each is a few milliseconds.)
  void gather_free(Eigen::VectorXd& out) {
    resize_for_writes(out, 3 * static_cast<Eigen::Index>(free_vertices.size()));
    copy_free(out);
  }
  void copy_free(Eigen::VectorXd& out) {
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k)
        for (int c = 0; c < 3; ++c) out[3 * static_cast<Eigen::Index>(k) + c] = current[free_vertices[k]][c];
    });
  }
  void scatter_free(const Eigen::VectorXd& in) {
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k)
        for (int c = 0; c < 3; ++c) current[free_vertices[k]][c] = in[3 * static_cast<Eigen::Index>(k) + c];
    });
  }
  void gather_rotations(Eigen::VectorXd& out) {
    resize_for_writes(out, 9 * static_cast<Eigen::Index>(r.size() - 1));
    pool.parallel_for(r.size() - 1, [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v)
        for (int e = 0; e < 9; ++e) out[9 * static_cast<Eigen::Index>(v) + e] = r[v].c[e];
    });
  }
  // The matrices in `in`, each projected onto the nearest rotation (the fit to its transpose), become the
  // rotations and warm starts; the ones before are left in saved_r and saved_warm, swapped rather than
  // copied (43 MB at 416k vertices), for swap_saved_rotations() to bring back.
  void take_projected(const Eigen::VectorXd& in) {
    const std::size_t n = r.size() - 1;
    if (saved_r.size() != r.size() || saved_warm.size() != warm.size()) save_rotations();  // (r's padding too)
    pool.parallel_for(batch_energy.size(), [&](std::size_t begin, std::size_t end) {
      RotationBatch batch;
      for (std::size_t index = begin; index < end; ++index) {
        const std::size_t first = index * RotationBatch::size;
        const int count = static_cast<int>(std::min<std::size_t>(RotationBatch::size, n - first));
        for (int lane = 0; lane < count; ++lane) {
          const std::size_t v = first + static_cast<std::size_t>(lane);
          for (int e = 0; e < 9; ++e) batch.s[e][lane] = in[9 * static_cast<Eigen::Index>(v) + e];
          start_lane(batch, lane, warm[v]);
        }
        fit_rotations(batch, count);
        for (int lane = 0; lane < count; ++lane) {
          const std::size_t v = first + static_cast<std::size_t>(lane);
          saved_warm[v] = warm[v];
          store_lane(batch, lane, saved_r[v], saved_warm[v]);
        }
      }
    });
    swap_saved_rotations();
  }
  void swap_saved_rotations() {
    r.swap(saved_r);
    warm.swap(saved_warm);
  }
  // Every cell's covariance and deformed |e|^2 at p, for the smooth energy's passes.
  void smooth_covariances(const Vec4* p) {
    const auto n = static_cast<std::size_t>(rest.vertex_count());
    pool.parallel_for(batch_energy.size(), [&](std::size_t begin, std::size_t end) {
      RotationBatch batch;
      for (std::size_t index = begin; index < end; ++index) {
        const std::size_t first = index * RotationBatch::size;
        const int count = static_cast<int>(std::min<std::size_t>(RotationBatch::size, n - first));
        cells->covariances(static_cast<int>(first), count, p, batch, deformed_sq.data() + first);
        for (int lane = 0; lane < count; ++lane) cov[first + static_cast<std::size_t>(lane)] = covariance(batch, lane);
      }
    });
  }
  // E at p with the current rotations, none fitted.
  double smooth_energy_at(const Vec4* p) {
    smooth_covariances(p);
    return smooth_energy();
  }

  void place_constraints() {
    for (int v = 0; v < rest.vertex_count(); ++v)
      if (constrained[v]) current[v] = padded(rest.positions.row(v));
    for (std::size_t h = 0; h < handles.size(); ++h) current[handles[h]] = padded(targets.row(static_cast<Eigen::Index>(h)));
  }

  Eigen::Map<const Eigen::Matrix3d> rotation_of(int v) const { return Eigen::Map<const Eigen::Matrix3d>(r[v].c); }

  void save_rotations() {
    saved_r = r;
    saved_warm = warm;
  }
  void restore_rotations() {
    r = saved_r;
    warm = saved_warm;
  }

  // The rotation field's step, then one Gauss-Seidel sweep over the colours: returns E(p, R) with the new
  // rotations (from the covariances as they are, where the caller says they are p's already). The step
  // is kept if the sweep after it ends lower than E(p, R) before it, else the sweep runs again from the
  // rotations before it: one energy pass fewer than checking the step on its own, and no step was ever
  // dropped in the cases measured (docs/PERFORMANCE.md, session 21).
  double smooth_local_step(const Vec4* p, bool covariances_at_p = false) {
    if (!covariances_at_p) smooth_covariances(p);
    const double before = field_step();
    sweep();
    double e = smooth_energy();
    if (!(e <= before)) {  // (before is infinite when no step was taken)
      r.swap(field_r);
      rewarm();
      sweep();
      e = smooth_energy();
    }
    return e;
  }

  // A colour's cells lie across the whole mesh, so each fit waits on its neighbours' rotations from
  // memory: the loads of the cells some places ahead in the colour are started early.
  void prefetch_cell(std::size_t at, std::size_t end) const {
    constexpr std::size_t near = 16, far = 32;
    if (at + far < end) {
      const int u = by_colour[at + far];
      prefetch(ring.data() + ring_start[u]);
      prefetch(&cov[static_cast<std::size_t>(u)]);
      prefetch(&warm[static_cast<std::size_t>(u)]);
    }
    if (prefetch_rings && at + near < end) prefetch_neighbours(by_colour[at + near]);
  }
  void prefetch_neighbours(int u) const {
    for (int q = ring_start[u]; q < ring_start[u + 1]; ++q) {
      const char* x = reinterpret_cast<const char*>(&r[static_cast<std::size_t>(ring[static_cast<std::size_t>(q)].vertex)]);
      prefetch(x);
      prefetch(x + sizeof(Rotation) - 1);  // (72 bytes: often two lines)
    }
  }

  // One Gauss-Seidel sweep of the rotation fits, colour by colour, from the current rotations.
  void sweep() {
    // A colour's cells in batches of RotationBatch::size fixed by the colour's order (not by the threads'
    // split), so every thread count fits the same batches.
    constexpr std::size_t lanes = RotationBatch::size;
    for (std::size_t c = 0; c + 1 < colour_start.size(); ++c) {
      const std::size_t begin = static_cast<std::size_t>(colour_start[c]), end = static_cast<std::size_t>(colour_start[c + 1]);
      pool.parallel_for((end - begin + lanes - 1) / lanes, [&](std::size_t from, std::size_t to) {
        RotationBatch batch;
        for (std::size_t b = from; b < to; ++b) {
          const std::size_t first = begin + b * lanes;
          const int count = static_cast<int>(std::min(lanes, end - first));
          for (int lane = 0; lane < count; ++lane) {
            const int v = by_colour[first + static_cast<std::size_t>(lane)];
            prefetch_cell(first + static_cast<std::size_t>(lane), end);
            Eigen::Matrix3d s = cov[static_cast<std::size_t>(v)];
            for (int q = ring_start[v]; q < ring_start[v + 1]; ++q)
              s += (bend * ring[static_cast<std::size_t>(q)].w) * rotation_of(ring[static_cast<std::size_t>(q)].vertex).transpose();
            for (int e = 0; e < 9; ++e) batch.s[e][lane] = s(e / 3, e % 3);
            start_lane(batch, lane, warm[static_cast<std::size_t>(v)]);
          }
          fit_rotations(batch, count);
          for (int lane = 0; lane < count; ++lane) {
            const auto v = static_cast<std::size_t>(by_colour[first + static_cast<std::size_t>(lane)]);
            store_lane(batch, lane, r[v], warm[v]);
          }
        }
      });
    }
  }

  // Vertex v's share of E with the current covariances and rotations (each edge counted at its lower end).
  double vertex_energy(std::size_t v) const {
    return deformed_sq[v] - 2.0 * (rotation_of(static_cast<int>(v)).cwiseProduct(cov[v].transpose())).sum() +
           bending_share(static_cast<int>(v), true);
  }

  // E with the current covariances and rotations, summed per batch in a fixed order.
  double smooth_energy() {
    const auto n = static_cast<std::size_t>(rest.vertex_count());
    pool.parallel_for(batch_energy.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t index = begin; index < end; ++index) {
        double sum = 0.0;
        for (std::size_t v = index * RotationBatch::size; v < std::min(n, (index + 1) * RotationBatch::size); ++v) {
          if (prefetch_rings && v + 16 < n) prefetch_neighbours(static_cast<int>(v + 16));
          sum += vertex_energy(v);
        }
        batch_energy[index] = sum;
      }
    });
    return cells->rest_sq() + std::accumulate(batch_energy.begin(), batch_energy.end(), 0.0);
  }

  // The field's step (above) from the covariances of the last local step; the rotations before it are
  // left in field_r. Returns E before the step (summed as smooth_energy does, in the pass that gathers the
  // step's right-hand side, where the neighbours' rotations are at hand), or infinity with no step.
  double field_step() {
    if (!field_ready) return std::numeric_limits<double>::infinity();
    const auto n = static_cast<std::size_t>(rest.vertex_count());
    Vec4Array& w = field_w;
    w.resize(n);
    pool.parallel_for(batch_energy.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t index = begin; index < end; ++index) {
        double sum = 0.0;
        for (std::size_t v = index * RotationBatch::size; v < std::min(n, (index + 1) * RotationBatch::size); ++v) {
          if (prefetch_rings && v + 16 < n) prefetch_neighbours(static_cast<int>(v + 16));
          Eigen::Matrix3d t = cov[v];
          for (int q = ring_start[v]; q < ring_start[v + 1]; ++q)
            t += (bend * ring[static_cast<std::size_t>(q)].w) * rotation_of(ring[static_cast<std::size_t>(q)].vertex).transpose();
          const Eigen::Matrix3d x = rotation_of(static_cast<int>(v)) * t;
          // -g / 4 = axial(x) / 2, the right-hand side for k + bend L
          w[v] = Vec4{0.5 * (x(1, 2) - x(2, 1)), 0.5 * (x(2, 0) - x(0, 2)), 0.5 * (x(0, 1) - x(1, 0)), 0.0};
          sum += vertex_energy(v);
        }
        batch_energy[index] = sum;
      }
    });
    const double before = cells->rest_sq() + std::accumulate(batch_energy.begin(), batch_energy.end(), 0.0);
    field.solve_in_place(w.data(), &pool);
    field_r.resize(r.size());
    std::copy(r.begin() + static_cast<std::ptrdiff_t>(n), r.end(), field_r.begin() + static_cast<std::ptrdiff_t>(n));  // the padding
    pool.parallel_for(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) {
        const Eigen::Vector3d turn(w[v][0], w[v][1], w[v][2]);
        const double angle = turn.norm();
        const Eigen::Matrix3d next =
            angle > 0 ? Eigen::Matrix3d(Eigen::AngleAxisd(angle, turn / angle).toRotationMatrix() * rotation_of(static_cast<int>(v)))
                      : Eigen::Matrix3d(rotation_of(static_cast<int>(v)));
        for (int e = 0; e < 9; ++e) field_r[v].c[e] = next(e % 3, e / 3);
      }
    });
    r.swap(field_r);
    rewarm();
    return before;
  }

  // The fits' warm starts from the current rotations.
  void rewarm() {
    pool.parallel_for(static_cast<std::size_t>(rest.vertex_count()), [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v < end; ++v) warm[v] = Eigen::Quaterniond(Eigen::Matrix3d(rotation_of(static_cast<int>(v))));
    });
  }

  // k + bend L with the bending term's own weights; where a negative cotangent makes it indefinite, with
  // those weights clamped to 0, else no field step. (One more factor of the global step's size.)
  void setup_field() {
    const int n = rest.vertex_count();
    for (bool clamp : {false, true}) {
      std::vector<Eigen::Triplet<double>> t;
      for (int i = 0; i < n; ++i) {
        double k = 0.0, diag = 0.0;
        for (int q = ring_start[i]; q < ring_start[i + 1]; ++q) {
          const Neighbour& nb = ring[static_cast<std::size_t>(q)];
          const double w = clamp ? std::max(nb.w, 0.0) : nb.w;
          k += 0.5 * nb.w * (rest.positions.row(i) - rest.positions.row(nb.vertex)).squaredNorm();
          diag += bend * w;
          if (nb.vertex < i) t.emplace_back(i, nb.vertex, -bend * w);
        }
        t.emplace_back(i, i, ring_start[i] == ring_start[i + 1] ? 1.0 : std::max(k, 0.0) + diag);
      }
      Eigen::SparseMatrix<double> a(n, n);
      a.setFromTriplets(t.begin(), t.end());
      field_ready = bend > 0.0 && field.compute(a, Factor::plan_parts, &pool);
      if (field_ready || bend <= 0.0) break;
    }
  }

  // bend sum_j w_ij |R_i - R_j|^2 over i's neighbours j, or only those after i (each edge once).
  double bending_share(int i, bool after_only) const {
    double sum = 0.0;
    for (int q = ring_start[i]; q < ring_start[i + 1]; ++q) {
      const Neighbour& nb = ring[static_cast<std::size_t>(q)];
      if (after_only && nb.vertex < i) continue;
      sum += nb.w * (rotation_of(i) - rotation_of(nb.vertex)).squaredNorm();
    }
    return bend * sum;
  }

  // Fits every cell's rotation to `p` and returns the energy E(p, R) with those rotations. `exact` fits by
  // SVD and leaves the iteration state alone (energy_of).
  double local_step(const Vec4* p, bool exact) {
    if (smooth) {
      if (!exact) return smooth_local_step(p);
      // No closed form: sweeps from the current rotations until E settles, then the state back.
      save_rotations();
      const std::vector<Eigen::Matrix3d> saved_cov = cov;
      const std::vector<double> saved_sq = deformed_sq;
      double e = smooth_local_step(p);
      for (int sweep = 0; sweep < 500; ++sweep) {
        const double next = smooth_local_step(p);
        const bool done = std::abs(e - next) <= 1e-14 * std::max(std::abs(next), cells->rest_sq());
        e = next;
        if (done) break;
      }
      restore_rotations();
      cov = saved_cov;
      deformed_sq = saved_sq;
      return e;
    }
    const auto n = static_cast<std::size_t>(rest.vertex_count());
    pool.parallel_for(
        batch_energy.size(),
        [&](std::size_t begin, std::size_t end) {
          RotationBatch batch;
          double deformed_sq[RotationBatch::size], traces[RotationBatch::size];
          for (std::size_t index = begin; index < end; ++index) {
            const std::size_t first = index * RotationBatch::size;
            const int count = static_cast<int>(std::min<std::size_t>(RotationBatch::size, n - first));
            cells->covariances(static_cast<int>(first), count, p, batch, deformed_sq);
            if (exact) {
              for (int lane = 0; lane < count; ++lane) {
                const Eigen::Matrix3d s = covariance(batch, lane);
                traces[lane] = fit_rotation_svd(s).cwiseProduct(s.transpose()).sum();
              }
            } else {
              const float* last = rotations[newest].data() + 4 * first;
              float* next = rotations[1 - newest].data() + 4 * first;  // holds the ones before, until overwritten
              load_quaternions(last, next, batch);
              fit_rotations(batch, count);
              // Straight into r, or staged and streamed out whole.
              alignas(64) Rotation staged[RotationBatch::size];
              Rotation* fitted = stream_r ? staged : r.data() + first;
              store_rotations(batch, count, next, fitted, traces);
              for (int lane = 0; lane < count; ++lane)
                if (batch.accepted[lane] == 0.0) traces[lane] = fit_lane(batch, lane, next, fitted[lane]);
              if (stream_r) stream_rotations(staged, count, r.data() + first);
            }
            double sum = 0.0;
            for (int lane = 0; lane < count; ++lane) sum += deformed_sq[lane] - 2.0 * traces[lane];
            batch_energy[index] = sum;
          }
          if (!exact && stream_r) stream_fence();
        },
        2048 / RotationBatch::size);
    if (!exact) newest = 1 - newest;
    return cells->rest_sq() + std::accumulate(batch_energy.begin(), batch_energy.end(), 0.0);
  }

  static Eigen::Matrix3d covariance(const RotationBatch& batch, int lane) {
    Eigen::Matrix3d s;
    for (int k = 0; k < 9; ++k) s(k / 3, k % 3) = batch.s[k][lane];
    return s;
  }

  // A lane's start for the smooth energy's fits: the warm start itself (no drift to extrapolate).
  static void start_lane(RotationBatch& batch, int lane, const Eigen::Quaterniond& w) {
    const double start[4] = {w.w(), w.x(), w.y(), w.z()};
    for (int e = 0; e < 4; ++e) batch.q[e][lane] = batch.p[e][lane] = start[e];
  }
  // A fitted lane into `out` and its warm start `w`, which holds the lane's start on entry: where the batch did
  // not accept the lane, the scalar fit (which falls back to the SVD) starts from it.
  static void store_lane(const RotationBatch& batch, int lane, Rotation& out, Eigen::Quaterniond& w) {
    Eigen::Matrix3d fitted;
    if (batch.accepted[lane] != 0.0) {
      for (int e = 0; e < 9; ++e) fitted(e / 3, e % 3) = batch.r[e][lane];
      w = Eigen::Quaterniond(batch.q[0][lane], batch.q[1][lane], batch.q[2][lane], batch.q[3][lane]);
    } else {
      fitted = fit_rotation(covariance(batch, lane), w);
    }
    for (int e = 0; e < 9; ++e) out.c[e] = fitted(e % 3, e / 3);
  }

  // For a lane the batch did not accept: the scalar fit from the same warm start (which falls back to the
  // SVD), over what store_rotations wrote; returns tr(R S).
  static double fit_lane(const RotationBatch& batch, int lane, float* quaternions, Rotation& out) {
    const Eigen::Matrix3d s = covariance(batch, lane);
    Eigen::Quaterniond start(batch.p[0][lane], batch.p[1][lane], batch.p[2][lane], batch.p[3][lane]);
    const Eigen::Matrix3d rotation = fit_rotation(s, start);
    const double q[4] = {start.w(), start.x(), start.y(), start.z()};
    for (int c = 0; c < 4; ++c) quaternions[c * RotationBatch::size + lane] = static_cast<float>(q[c]);
    for (int k = 0; k < 9; ++k) out.c[k] = rotation(k % 3, k / 3);
    return rotation.cwiseProduct(s.transpose()).sum();
  }

  // The one-rings with their weights, a greedy colouring of the vertex graph, and the rest area.
  void setup_smooth() {
    const int n = rest.vertex_count();
    // (sub2, 30 MB of rotations: the local step 12% faster with the sweep's prefetches, 5-8% more with the
    // other passes'; armadillo, 2 MB: 12% slower with the latter.)
    prefetch_rings = static_cast<std::size_t>(n) * sizeof(Rotation) > cache_resident_bytes;
    ring_start.assign(static_cast<std::size_t>(n) + 1, 0);
    for (const Edge& e : edges) ++ring_start[e.i + 1], ++ring_start[e.j + 1];
    for (int v = 0; v < n; ++v) ring_start[v + 1] += ring_start[v];
    ring.resize(static_cast<std::size_t>(ring_start[n]));
    std::vector<int> fill(ring_start.begin(), ring_start.end() - 1);
    for (const Edge& e : edges) {
      ring[static_cast<std::size_t>(fill[e.i]++)] = {e.j, e.w};
      ring[static_cast<std::size_t>(fill[e.j]++)] = {e.i, e.w};
    }
    std::vector<int> colour(static_cast<std::size_t>(n), -1);
    int colours = 0;
    std::vector<char> taken;
    for (int v = 0; v < n; ++v) {
      taken.assign(static_cast<std::size_t>(colours) + 1, 0);
      for (int q = ring_start[v]; q < ring_start[v + 1]; ++q) {
        const int c = colour[static_cast<std::size_t>(ring[static_cast<std::size_t>(q)].vertex)];
        if (c >= 0) taken[static_cast<std::size_t>(c)] = 1;
      }
      int c = 0;
      while (taken[static_cast<std::size_t>(c)]) ++c;
      colour[static_cast<std::size_t>(v)] = c;
      colours = std::max(colours, c + 1);
    }
    colour_start.assign(static_cast<std::size_t>(colours) + 1, 0);
    for (int c : colour) ++colour_start[static_cast<std::size_t>(c) + 1];
    for (int c = 0; c < colours; ++c) colour_start[static_cast<std::size_t>(c) + 1] += colour_start[static_cast<std::size_t>(c)];
    by_colour.resize(static_cast<std::size_t>(n));
    std::vector<int> at(colour_start.begin(), colour_start.end() - 1);
    for (int v = 0; v < n; ++v) by_colour[static_cast<std::size_t>(at[static_cast<std::size_t>(colour[static_cast<std::size_t>(v)])]++)] = v;
    double area = 0.0;
    for (int f = 0; f < rest.triangle_count(); ++f) {
      const Eigen::Vector3d a = rest.positions.row(rest.triangles(f, 0)), b = rest.positions.row(rest.triangles(f, 1)),
                            c = rest.positions.row(rest.triangles(f, 2));
      area += 0.5 * (b - a).cross(c - a).norm();
    }
    bend = options.smoothness * area;
    cov.assign(static_cast<std::size_t>(n), Eigen::Matrix3d::Zero());
    deformed_sq.assign(static_cast<std::size_t>(n), 0.0);
    warm.assign(static_cast<std::size_t>(n), Eigen::Quaterniond::Identity());
    setup_field();
  }

  // Newton. E(p') = min_R E(p', R) has the gradient 2 kappa (L_w p' - b) and the Hessian
  // 2 kappa L_w - 2 B^T T B: the second term is how each cell's best rotation turns with the pose, with
  // B as in Cells::hessian_rows and T_i = (tr(Y_i) I - Y_i)^-1, Y_i = R_i^T S_i^T (symmetric at the fit).
  // Both agree with finite differences of the energy to 7 digits (docs/PERFORMANCE.md, session 10).
  std::vector<Eigen::Matrix3d> curvature;  // T_i
  Vec4Array newton_x, newton_z, newton_r, newton_p, newton_ap, newton_delta, newton_lg;
  std::vector<Rotation, CacheAligned<Rotation>> newton_n;  // N_i = R_i [t_i]x of the last product
  std::vector<double> partial;

  // K0_i^(-1/2), K0_i the stiffness at rest (R = I, p' = p), where T_i = K0_i^-1 exactly. Where a fit is
  // close to ambiguous (two singular values summing to about 0), T_i would be unbounded; it is clamped to
  // at most 1 / min_stiffness times K0_i^-1, in the generalized sense.
  std::vector<Eigen::Matrix3d> rest_inv_sqrt;
  std::vector<Eigen::Matrix3d> projected;  // T_i clamped to K0_i^-1: the coarse space's, PSD
  std::unique_ptr<CoarseSpace> coarse;
  int coarse_version = -1;  // the factorization its free set is from

  // f(i, S_i) for every cell i, S_i its covariance in the pose p; in parallel, by batches.
  template <class F>
  void for_each_covariance(const Vec4* p, const F& f) {
    for_each_covariance_batch(p, [&](std::size_t first, int count, const RotationBatch& batch) {
      for (int lane = 0; lane < count; ++lane) f(first + static_cast<std::size_t>(lane), covariance(batch, lane));
    });
  }

  // f(first, count, batch) for every batch of cells, its covariances in the pose p; in parallel.
  template <class F>
  void for_each_covariance_batch(const Vec4* p, const F& f) {
    const auto n = static_cast<std::size_t>(rest.vertex_count());
    pool.parallel_for(batch_energy.size(), [&](std::size_t begin, std::size_t end) {
      RotationBatch batch;
      double sq[RotationBatch::size];
      for (std::size_t index = begin; index < end; ++index) {
        const std::size_t first = index * RotationBatch::size;
        const int count = static_cast<int>(std::min<std::size_t>(RotationBatch::size, n - first));
        cells->covariances(static_cast<int>(first), count, p, batch, sq);
        f(first, count, batch);
      }
    });
  }

  void newton_setup() {
    if (!rest_inv_sqrt.empty()) return;
    cells->prepare_hessian();
    const auto n = static_cast<std::size_t>(rest.vertex_count());
    rest_inv_sqrt.resize(n);
    Vec4Array p(n);
    for (std::size_t v = 0; v < n; ++v) p[v] = padded(rest.positions.row(static_cast<Eigen::Index>(v)));
    for_each_covariance(p.data(), [&](std::size_t i, const Eigen::Matrix3d& s) {
      const Eigen::Matrix3d ys = 0.5 * (s + s.transpose());
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(ys.trace() * Eigen::Matrix3d::Identity() - ys);
      const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(1e-12 * std::max(eig.eigenvalues()[2], 1e-300));
      rest_inv_sqrt[i] = eig.eigenvectors() * lambda.cwiseSqrt().cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
    });
  }

  void newton_curvatures(const Vec4* p) {
    constexpr double min_stiffness = 1e-3;
    newton_setup();
    curvature.resize(static_cast<std::size_t>(rest.vertex_count()));
    for_each_covariance(p, [&](std::size_t i, const Eigen::Matrix3d& s) {
      const Eigen::Matrix3d y = rotation_of(static_cast<int>(i)).transpose() * s.transpose();
      const Eigen::Matrix3d ys = 0.5 * (y + y.transpose());
      const Eigen::Matrix3d k = ys.trace() * Eigen::Matrix3d::Identity() - ys;
      const Eigen::Matrix3d& h = rest_inv_sqrt[i];
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(h * k * h);
      const Eigen::Matrix3d q = h * eig.eigenvectors();
      curvature[i] = q * eig.eigenvalues().cwiseMax(min_stiffness).cwiseInverse().asDiagonal() * q.transpose();
      if (coarse) projected[i] = q * eig.eigenvalues().cwiseMax(1.0).cwiseInverse().asDiagonal() * q.transpose();
    });
  }

  // The two-level map's coarse space: its nodes once per mesh, its L_w part once per free set.
  void coarse_setup() {
    if (!coarse) {
      // At most one node per 8 vertices: the coarse unknowns (12 a node) stay at most half the fine ones.
      // More make A_c denser than the fine problem (64 nodes on a 140-vertex mesh: 768 unknowns, 45 ms an
      // iteration in its factorisation) for no better correction.
      const int nodes = std::clamp(rest.vertex_count() / 8, 1, options.coarse_nodes);
      coarse = std::make_unique<CoarseSpace>(rest, *cells, nodes, 3);
      projected.resize(static_cast<std::size_t>(rest.vertex_count()));
    }
    if (coarse_version != factorizations) {
      coarse->set_free(constrained, *cells);
      coarse_version = factorizations;
      coarse_age = -1;
    }
  }

  // out = (L_w - B^T T B / kappa) v over the free rows (v and out zero at the constrained ones).
  void hessian_product(const Vec4Array& v, Vec4Array& out) {
    newton_n.resize(static_cast<std::size_t>(rest.vertex_count()) + 1);  // + 1: Rotation::column
    for_each_covariance_batch(v.data(), [&](std::size_t first, int count, const RotationBatch& batch) {
      rotation_responses(batch, count, r.data() + first, curvature[first].data(), newton_n.data() + first);
    });
    const double scale = 1.0 / cells->cells_per_term();
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      cells->hessian_rows(free_vertices.data() + begin, end - begin, v.data(), newton_n.data(), scale, out.data());
    });
  }

  // out = L_w v over the free rows (after newton_setup, which prepares the weights it reads).
  void laplacian_product(const Vec4Array& v, Vec4Array& out) {
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      cells->laplacian_rows(free_vertices.data() + begin, end - begin, v.data(), out.data());
    });
  }

  // A_c at the current iterate (its rotations fitted). It is kept for coarse_refresh iterations, across
  // solves: with 256 nodes, reassembled every iteration, armadillo took 13 / 19 iterations to 1e-2 / 1e-3;
  // every 10, the same; every 30, 15 / 33; once, 15 / 35 with most coarse steps rejected
  // (docs/PERFORMANCE.md).
  static constexpr int coarse_refresh = 10;
  int coarse_age = -1;  // iterations since the last assembly; -1: none for this free set
  void coarse_assemble() {
    newton_curvatures(current.data());
    coarse->assemble(*cells, r.data(), projected.data(), cells->cells_per_term(), pool);
    coarse_age = 0;
  }

  // The coarse half of the two-level map: from x (its rotations fitted, at `energy`) to
  // x + P A_c^-1 P^T (b(x) - L_w x), the Galerkin Newton step in the coarse space, kept (its rotations
  // fitted) if its energy is not higher; otherwise x and its rotations again.
  void coarse_correct(double energy, SolveResult& result) {
    if (coarse_age < 0 || coarse_age >= coarse_refresh) coarse_assemble();
    ++coarse_age;
    const std::size_t n = current.size();
    Vec4Array &b = newton_r, &xz = newton_z, &lx = newton_ap, &x0 = newton_x;
    for (Vec4Array* a : {&b, &xz, &lx}) a->resize(n);
    x0 = current;
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      cells->right_hand_sides(free_vertices.data() + begin, end - begin, r.data(), coupling_start.data() + begin,
                              coupling.data(), current.data(), b.data());
    });
    std::fill(xz.begin(), xz.end(), Vec4{});  // L_w over the free block: the held vertices' part is in b
    each_free([&](std::size_t v) { xz[v] = current[v]; });
    laplacian_product(xz, lx);
    each_free([&](std::size_t v) { b[v] -= lx[v]; });
    if (!coarse->apply(b.data(), current.data(), pool)) return;
    if (local_step(current.data(), false) <= energy) return;
    ++result.rejected_steps;  // (rare: the rotations of x are fitted again rather than kept for it)
    current = x0;
    local_step(current.data(), false);
    coarse_age = coarse_refresh;  // a stale A_c is the likely cause
  }

  // One Newton step from the current iterate (its rotations fitted) at `energy`: Steihaug's truncated CG in
  // the trust region, then the safeguard. Returns the new energy.
  double newton_step(double energy, double& radius, SolveResult& result) {
    auto t = Clock::now();
    constexpr int max_cg = 30;
    constexpr double forcing = 0.1;
    newton_curvatures(current.data());  // T at x, with the rotations fitted to x
    factor.keep_single_precision();  // the CG's preconditioner (the local-global point below stays exact)
    Vec4Array &x0 = newton_x, &z = newton_z, &res = newton_r, &p = newton_p, &ap = newton_ap,
              &delta = newton_delta, &lg = newton_lg;
    x0 = current;
    result.timings.accelerate_ms += ms_since(t);
    global_step(result.timings, result.linear_solves);  // the local-global point: its step from x is the first residual
    t = Clock::now();
    lg = current;
    each_free([&](std::size_t v) { z[v] = lg[v] - x0[v]; p[v] = z[v]; delta[v] = Vec4{}; });
    laplacian_product(z, res);  // r0 = b - L x = L z0
    double rz = dot(res, z);
    const double rz0 = rz;
    // Steihaug's truncated CG on the Newton system, preconditioned by L (so its first iterate is the
    // local-global step), inside the trust region ||d||_L <= radius: it stops at the boundary, at negative
    // curvature (which it follows to the boundary) or at the forcing residual. Then the radius follows how
    // well the quadratic model predicted the energy's decrease.
    if (radius <= 0) radius = std::sqrt(rz0);
    double dmd = 0, dmp = 0, pmp = rz, q = 0;  // d^T L d, d^T L p, p^T L p, and the model's change
    bool boundary = false;
    const auto to_boundary = [&](double pap) {
      const double tau = (-dmp + std::sqrt(std::max(0.0, dmp * dmp + pmp * (radius * radius - dmd)))) / pmp;
      each_free([&](std::size_t v) { delta[v] += tau * p[v]; });
      q += -tau * rz + 0.5 * tau * tau * pap;
      dmd = radius * radius;
      boundary = true;
    };
    for (int k = 0; k < max_cg && rz > 0.0; ++k) {
      hessian_product(p, ap);
      const double pap = dot(p, ap);
      const double alpha = rz / pap;
      if (!(pap > 0.0) || dmd + 2 * alpha * dmp + alpha * alpha * pmp >= radius * radius) {
        to_boundary(pap);
        break;
      }
      each_free([&](std::size_t v) { delta[v] += alpha * p[v]; res[v] -= alpha * ap[v]; z[v] = res[v]; });
      q -= 0.5 * alpha * rz;
      dmd += 2 * alpha * dmp + alpha * alpha * pmp;
      if (k + 1 == max_cg) break;
      result.timings.accelerate_ms += ms_since(t);
      t = Clock::now();
      factor.solve_single_in_place(z.data(), &pool);
      ++result.linear_solves;
      result.timings.solve_ms += ms_since(t);
      t = Clock::now();
      const double next_rz = dot(res, z);
      if (next_rz <= forcing * forcing * rz0) break;
      const double beta = next_rz / rz;
      dmp = beta * (dmp + alpha * pmp);
      pmp = next_rz + beta * beta * pmp;
      rz = next_rz;
      each_free([&](std::size_t v) { p[v] = z[v] + beta * p[v]; });
    }
    each_free([&](std::size_t v) { current[v] = x0[v] + delta[v]; });
    result.timings.accelerate_ms += ms_since(t);
    t = Clock::now();
    double next = local_step(current.data(), false);
    const double predicted = -2.0 * cells->cells_per_term() * q, actual = energy - next;
    const double rho = predicted > 0 ? actual / predicted : -1.0;
    if (rho < 0.25) radius = 0.25 * std::sqrt(dmd);
    else if (rho > 0.75 && boundary) radius *= 2.0;
    // A step that raised the energy is halved once before the local-global point is taken: the model is
    // better nearer x (the editor's drag on armadillo: 17 steps to 2,498.968 rather than to 2,499.117), and
    // the radius follows the half that worked.
    if (!(next <= energy)) {
      each_free([&](std::size_t v) { current[v] = x0[v] + 0.5 * delta[v]; });
      next = local_step(current.data(), false);
      if (next <= energy) radius = 0.5 * std::sqrt(dmd);
    }
    if (!(next <= energy)) {  // the safeguard: the local-global point, which cannot raise the energy
      current = lg;
      next = local_step(current.data(), false);
      ++result.rejected_steps;
      if (!(next <= energy)) {  // only by rounding, at the minimum: stay at x, which is converged
        current = x0;
        local_step(current.data(), false);  // its rotations again
        next = energy;
      }
    }
    result.timings.local_ms += ms_since(t);
    return next;
  }

  // L-BFGS. The gradient of E(p') = min_R E(p', R) over the free coordinates is 2 kappa (L_w p' - b(R)) with R
  // fitted to p' (R minimises, so its own change does not count); this is that over 2 kappa, in
  // gather_free's order, and left in lbfgs_z's rows too (lane 3 zero, the held rows untouched) for H0.
  void reduced_gradient(Eigen::VectorXd& out) {
    Vec4Array& g = lbfgs_z;
    out.resize(3 * static_cast<Eigen::Index>(free_vertices.size()));
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      cells->gradient_rows(free_vertices.data() + begin, end - begin, r.data(), current.data(), g.data());
      for (std::size_t k = begin; k < end; ++k)
        for (int c = 0; c < 3; ++c) out[3 * static_cast<Eigen::Index>(k) + c] = g[free_vertices[k]][c];
    });
  }

  // Kept across solves, so that the editor's solves (one per drag step) reuse the pages: on this project's
  // virtual machine a fresh page costs microseconds, and the buffers of a solve are megabytes.
  Lbfgs lbfgs;
  Anderson anderson;  // (its buffers, not its pairs)
  Eigen::VectorXd anderson_x, anderson_g, anderson_out;  // its point, G there, and its extrapolation
  Eigen::VectorXd lbfgs_x, lbfgs_g, lbfgs_h0g, lbfgs_d;  // the accepted point, its reduced gradient, H0 g, H g
  Vec4Array lbfgs_z;  // scratch over all rows, zero at the held ones

  // out = L_w^-1 g over the free coordinates (L-BFGS's H0, in single precision like Newton's preconditioner),
  // for the g that reduced_gradient() left in lbfgs_z as well (nothing writes lbfgs_z in between), so the
  // solve starts there without a copy.
  void lbfgs_h0_of_gradient(Eigen::VectorXd& out, SolveResult& result) {
    const auto t = Clock::now();
    Vec4Array& z = lbfgs_z;
    out.resize(3 * static_cast<Eigen::Index>(free_vertices.size()));
    factor.solve_single_in_place(z.data(), &pool);
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k)
        for (int c = 0; c < 3; ++c) out[3 * static_cast<Eigen::Index>(k) + c] = z[free_vertices[k]][c];
    });
    ++result.linear_solves;
    result.timings.solve_ms += ms_since(t);
  }

  // At the solve's start, the current iterate's rotations fitted.
  void lbfgs_start() {
    factor.keep_single_precision();
    lbfgs_z.assign(current.size(), Vec4{});
    gather_free(lbfgs_x);
    reduced_gradient(lbfgs_g);
  }

  // One L-BFGS iteration from the current iterate (its rotations fitted) at `energy`: the direction -H g,
  // a backtracking line search from the full step (Armijo's test; each shortening is a rejected step and
  // one more local step), and after three shortenings the local-global step with a new history. Returns
  // the new energy.
  double lbfgs_step(double energy, SolveResult& result) {
    auto t = Clock::now();
    const double solving = result.timings.solve_ms;
    lbfgs_h0_of_gradient(lbfgs_h0g, result);
    lbfgs.record(lbfgs_x, lbfgs_g, lbfgs_h0g, &pool);
    // dE/dt along -t H g at t = 0
    const double slope = -2.0 * cells->cells_per_term() * lbfgs.apply(lbfgs_g, lbfgs_h0g, lbfgs_d, &pool);
    result.timings.accelerate_ms += ms_since(t) - (result.timings.solve_ms - solving);  // H0's solve counted there
    double next = energy;
    bool accepted = false;
    constexpr int shortenings = 3;
    constexpr double armijo = 1e-4;
    double step = 1.0;
    for (int k = 0; k <= shortenings && slope < 0; ++k, step *= 0.5) {
      t = Clock::now();
      pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
        for (std::size_t f = begin; f < end; ++f)
          for (int c = 0; c < 3; ++c) {
            const Eigen::Index i = 3 * static_cast<Eigen::Index>(f) + c;
            current[free_vertices[f]][c] = lbfgs_x[i] - step * lbfgs_d[i];
          }
      });
      next = local_step(current.data(), false);
      result.timings.local_ms += ms_since(t);
      if (next <= energy + armijo * step * slope) {
        accepted = true;
        break;
      }
      ++result.rejected_steps;
    }
    if (!accepted) {  // the local-global step from x (its rotations fitted again), which cannot raise the energy
      t = Clock::now();
      scatter_free(lbfgs_x);
      local_step(current.data(), false);
      result.timings.local_ms += ms_since(t);
      global_step(result.timings, result.linear_solves);
      t = Clock::now();
      next = local_step(current.data(), false);
      result.timings.local_ms += ms_since(t);
      lbfgs.restart();
    }
    t = Clock::now();
    reduced_gradient(lbfgs_g);
    result.timings.rhs_ms += ms_since(t);  // the right-hand side's pass, L_w p' in it
    t = Clock::now();
    gather_free(lbfgs_x);  // recorded with its H0 g at the next iteration's start
    result.timings.accelerate_ms += ms_since(t);
    return next;
  }

  // |current - previous|_L over the free rows (`previous` as gather_free gives it): the hybrid's first
  // trust radius, the length of the last step that Anderson took.
  double l_distance(const Eigen::VectorXd& previous) {
    newton_setup();
    Vec4Array &z = newton_z, &lz = newton_r;
    std::fill(z.begin(), z.end(), Vec4{});
    for (std::size_t k = 0; k < free_vertices.size(); ++k)
      for (int c = 0; c < 3; ++c)
        z[free_vertices[k]][c] = current[free_vertices[k]][c] - previous[3 * static_cast<Eigen::Index>(k) + c];
    laplacian_product(z, lz);
    return std::sqrt(std::max(0.0, dot(lz, z)));
  }

  // The right-hand side replaces the free vertices' positions (the local step has used them), and the
  // solve replaces it with the new positions.
  void global_step(SolveTimings& timings, int& solves) {
    auto t = Clock::now();
    const std::size_t nf = free_vertices.size();
    pool.parallel_for(nf, [&](std::size_t begin, std::size_t end) {
      cells->right_hand_sides(free_vertices.data() + begin, end - begin, r.data(), coupling_start.data() + begin,
                              coupling.data(), current.data(), current.data());
    });
    timings.rhs_ms += ms_since(t);
    t = Clock::now();
    if (nf > 0) factor.solve_in_place(current.data(), &pool), ++solves;
    timings.solve_ms += ms_since(t);
  }

  // f(v) for every free vertex v, in parallel.
  template <class F>
  void each_free(const F& f) {
    pool.parallel_for(free_vertices.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k) f(static_cast<std::size_t>(free_vertices[k]));
    });
  }

  // sum over the free rows of a . b, in fixed blocks (the same sum for any thread count).
  double dot(const Vec4Array& a, const Vec4Array& b) {
    double sum = 0.0;
    block_sums(free_vertices.size(), 1024, 1, &pool, partial, &sum, [&](std::size_t begin, std::size_t end, double* out) {
      Vec4 s = {};
      for (std::size_t q = begin; q < end; ++q) {
        const auto v = static_cast<std::size_t>(free_vertices[q]);
        s += a[v] * b[v];
      }
      *out = sum3(s);
    }, 4);
    return sum;
  }

  void build_system() {
    const auto t0 = Clock::now();
    const int n = rest.vertex_count();
    std::vector<int> row_of(n, -1);  // index in free_vertices
    free_vertices.clear();
    for (int v = 0; v < n; ++v)
      if (!constrained[v]) {
        row_of[v] = static_cast<int>(free_vertices.size());
        free_vertices.push_back(v);
      }
    // The lower triangle column by column, straight from the sorted edges: column v holds its diagonal,
    // then -w_vj for its free neighbours j > v in increasing order.
    std::vector<std::vector<Coupling>> couple(free_vertices.size());
    std::vector<int> outer(static_cast<std::size_t>(n) + 1, 0), inner;
    std::vector<double> values;
    inner.reserve(edges.size() + static_cast<std::size_t>(n));
    values.reserve(inner.capacity());
    std::size_t e = 0;
    for (int v = 0; v < n; ++v) {
      const bool free_v = !constrained[v];
      inner.push_back(v);
      values.push_back(free_v ? weight_sum[v] : 1.0);
      for (; e < edges.size() && edges[e].i == v; ++e) {
        const Edge& edge = edges[e];
        const bool free_j = !constrained[edge.j];
        if (free_v && free_j) inner.push_back(edge.j), values.push_back(-edge.w);
        else if (free_v) couple[row_of[v]].push_back({edge.j, edge.w});
        else if (free_j) couple[row_of[edge.j]].push_back({v, edge.w});
      }
      outer[v + 1] = static_cast<int>(inner.size());
    }
    coupling_start.assign(free_vertices.size() + 1, 0);
    coupling.clear();
    for (std::size_t k = 0; k < free_vertices.size(); ++k) {
      coupling.insert(coupling.end(), couple[k].begin(), couple[k].end());
      coupling_start[k + 1] = static_cast<int>(coupling.size());
    }
    const Eigen::SparseMatrix<double> l = Eigen::Map<const Eigen::SparseMatrix<double>>(
        n, n, static_cast<Eigen::Index>(inner.size()), outer.data(), inner.data(), values.data());
    ++factorizations;
    if (!factor.compute(l, Factor::plan_parts, &pool)) diagnose_failure(l);
    // The single-precision copy that L-BFGS's H0 and Newton's preconditioner solve with is part of the
    // factorisation (4 ms on armadillo), not of the first solve.
    const Acceleration a = options.acceleration;
    if ((a == Acceleration::lbfgs || a == Acceleration::newton || a == Acceleration::hybrid) && !smooth)
      factor.keep_single_precision();
    // So are L-BFGS's buffers, sized by the free set: touched here, each fresh page costs the first
    // solve microseconds on this project's virtual machines (9 MB at armadillo, 150 MB at 416k).
    if (a == Acceleration::lbfgs && !smooth) {
      const auto unknowns = 3 * static_cast<Eigen::Index>(free_vertices.size());
      lbfgs.reshape(unknowns, options.history);
      for (Eigen::VectorXd* v : {&lbfgs_x, &lbfgs_g, &lbfgs_h0g, &lbfgs_d}) v->setZero(unknowns);
      lbfgs_z.assign(current.size(), Vec4{});
    }
    // The two-level map's coarse space is precomputation too, like the factor (docs/PERFORMANCE.md).
    if (options.acceleration == Acceleration::two_level && !smooth) coarse_setup();
    factor_ms = ms_since(t0);
  }

  // Names the first component whose block is not positive definite.
  [[noreturn]] void diagnose_failure(const Eigen::SparseMatrix<double>& l) {
    for (int c = 0; c < component_count; ++c) {
      std::vector<int> rows;
      for (int v : free_vertices)
        if (component[v] == c) rows.push_back(v);
      if (rows.empty()) continue;
      std::vector<int> local(static_cast<std::size_t>(l.rows()), -1);
      for (std::size_t k = 0; k < rows.size(); ++k) local[rows[k]] = static_cast<int>(k);
      std::vector<Eigen::Triplet<double>> t;
      for (int col = 0; col < l.outerSize(); ++col)
        for (Eigen::SparseMatrix<double>::InnerIterator it(l, col); it; ++it)
          if (local[it.row()] >= 0 && local[it.col()] >= 0) t.emplace_back(local[it.row()], local[it.col()], it.value());
      Eigen::SparseMatrix<double> block(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.size()));
      block.setFromTriplets(t.begin(), t.end());
      Factor probe;
      if (!probe.compute(block))
        throw Error(
            fmt::format("the ARAP system of connected component {} ({} free vertices, e.g. vertex {}) is not positive definite "
                        "with {} weights: negative weights from obtuse or degenerate triangles; try --weights cotangent-clamped "
                        "or uniform, or the spokes-and-rims energy",
                        c, rows.size(), order[rows[0]], to_string(options.weights)));
    }
    throw Error(
        fmt::format("the ARAP system is not positive definite with {} weights (the failing component "
                    "factors on its own: the weights are too ill-conditioned)",
                    to_string(options.weights)));
  }
};

Solver::Solver(const Mesh& rest, SolverOptions options) {
  const auto t0 = Clock::now();
  if (rest.vertex_count() == 0 || rest.triangle_count() == 0) throw Error("the solver needs a mesh with triangles");
  if (!rest.positions.allFinite()) throw Error("the rest mesh has non-finite coordinates");
  // Squared lengths, weights and energies must not overflow: 1e100 leaves room for 1e12-diagonal targets.
  if (const double largest = rest.positions.cwiseAbs().maxCoeff(); largest > max_coordinate)
    throw Error(fmt::format("the rest mesh's coordinates reach {:.3g}; the solver accepts up to {:g} (squared "
                            "lengths would overflow): scale the mesh down",
                            largest, max_coordinate));
  if ((rest.triangles.array() < 0).any() || (rest.triangles.array() >= rest.vertex_count()).any())
    throw Error("the rest mesh has a triangle index out of range");
  if (options.max_iterations < 0) throw Error(fmt::format("iterations must be >= 0 (got {})", options.max_iterations));
  if (!(options.tolerance >= 0.0)) throw Error(fmt::format("tolerance must be >= 0 (got {})", options.tolerance));
  if (options.threads < 1 || options.threads > 256)
    throw Error(fmt::format("threads must be in 1..256 (got {})", options.threads));
  if (!(options.smoothness >= 0.0) || !std::isfinite(options.smoothness))
    throw Error(fmt::format("the smoothness must be a finite number >= 0 (got {})", options.smoothness));
  if (options.coarse_nodes < 1 || options.coarse_nodes > 1024)
    throw Error(fmt::format("the coarse space's nodes must be in 1..1024 (got {})", options.coarse_nodes));
  if (options.history < 1 || options.history > 50)
    throw Error(fmt::format("the Anderson history must be in 1..50 steps (got {})", options.history));
  impl_ = std::make_unique<Impl>(rest, options);
  Impl& m = *impl_;
  const Eigen::RowVector3d lo = rest.positions.colwise().minCoeff(), hi = rest.positions.colwise().maxCoeff();
  m.rest_centre = 0.5 * (lo + hi);
  m.rest_diagonal = (hi - lo).norm();
  const Mesh& internal = m.rest;
  const int n = internal.vertex_count();
  m.corners = corner_weights(internal, options.weights);
  m.smooth = options.energy == Energy::smooth_rotations;
  m.cells = std::make_unique<Cells>(m.smooth ? Energy::spokes : options.energy, internal, m.corners);

  // The edges and their summed weights, sorted by (i, j), from the cells' one-rings (sorted by neighbour).
  UnionFind parts(static_cast<std::size_t>(n));
  m.cells->for_each_neighbour([&](int i, int j, double w) {
    if (i >= j) return;
    m.edges.push_back({i, j, w});
    parts.unite(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
  });
  m.weight_sum.assign(n, 0.0);
  for (const Edge& e : m.edges) m.weight_sum[e.i] += e.w, m.weight_sum[e.j] += e.w;
  m.component.assign(n, -1);
  std::vector<int> id(n, -1);
  for (int given = 0; given < n; ++given) {  // components numbered in the caller's vertex order
    const int v = m.rank[given];
    const std::size_t root = parts.find(static_cast<std::size_t>(v));
    if (id[root] < 0) id[root] = m.component_count++;
    m.component[v] = id[root];
  }

  m.current.resize(n);
  m.set_rest();
  m.batch_energy.resize((static_cast<std::size_t>(n) + RotationBatch::size - 1) / RotationBatch::size);
  for (auto& q : m.rotations) q = identity_quaternions(m.batch_energy.size());
  m.r.assign(n + 1, Rotation{{1, 0, 0, 0, 1, 0, 0, 0, 1}});  // + 1: Rotation::column
  m.stream_r = m.r.size() * sizeof(Rotation) > cache_resident_bytes;
  m.constrained.assign(n, 0);
  m.targets.resize(0, 3);
  if (m.smooth) m.setup_smooth();
  m.setup_ms = ms_since(t0);
}

Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

void Solver::set_constraints(const std::vector<int>& fixed, const std::vector<int>& handles) {
  Impl& m = *impl_;
  const int n = m.rest.vertex_count();
  std::vector<char> role(n, 0);  // internal numbering: 1 fixed, 2 handle
  for (int v : fixed) {
    if (v < 0 || v >= n) throw Error(fmt::format("fixed vertex {} is out of range (the mesh has {} vertices)", v, n));
    role[m.rank[v]] = 1;
  }
  std::vector<int> internal_handles;
  for (int v : handles) {
    if (v < 0 || v >= n) throw Error(fmt::format("handle vertex {} is out of range (the mesh has {} vertices)", v, n));
    char& r = role[m.rank[v]];
    if (r == 1) throw Error(fmt::format("vertex {} is both fixed and a handle", v));
    if (r == 2) throw Error(fmt::format("vertex {} is listed twice among the handles", v));
    r = 2;
    internal_handles.push_back(m.rank[v]);
  }
  std::vector<char> constrained(n, 0);
  std::vector<char> component_held(static_cast<std::size_t>(m.component_count), 0);
  for (int v = 0; v < n; ++v)
    if (role[v] != 0) {
      constrained[v] = 1;
      component_held[m.component[v]] = 1;
    }
  // A component that touches no constraint keeps its rest pose: its vertices are held where they are.
  for (int v = 0; v < n; ++v)
    if (!component_held[m.component[v]]) constrained[v] = 1;

  const bool same_handles = handles == m.handles_given;
  m.fixed.clear();
  for (int v = 0; v < n; ++v)
    if (role[v] == 1) m.fixed.push_back(v);
  m.handles = std::move(internal_handles);
  m.handles_given = handles;
  if (!same_handles) {
    m.targets.resize(static_cast<Eigen::Index>(m.handles.size()), 3);
    for (std::size_t h = 0; h < m.handles.size(); ++h)
      m.targets.row(static_cast<Eigen::Index>(h)) = m.rest.positions.row(m.handles[h]);
  }
  m.any_constraint = !fixed.empty() || !handles.empty();
  if (constrained != m.constrained || m.factorizations == 0 || !m.system_ready) {
    m.constrained = std::move(constrained);
    m.system_ready = false;
    if (m.any_constraint) m.build_system();  // throws when the system cannot be factored
    m.system_ready = true;
  }
}

void Solver::set_targets(const Positions& handle_positions) {
  Impl& m = *impl_;
  if (handle_positions.rows() != static_cast<Eigen::Index>(m.handles.size()))
    throw Error(fmt::format("{} handle targets given for {} handles", handle_positions.rows(), m.handles.size()));
  for (Eigen::Index h = 0; h < handle_positions.rows(); ++h) {
    const auto target = handle_positions.row(h);
    if (!target.allFinite()) throw Error(fmt::format("the target of handle vertex {} is not finite", m.handles_given[h]));
    // Beyond this, double precision cannot hold the mesh's shape beside the target, and the energy (a sum
    // of squared lengths) overflows long before 1e300.
    const double distance = (target - m.rest_centre).stableNorm();
    if (!(distance <= max_target_reach * m.rest_diagonal))
      throw Error(fmt::format("the target ({}, {}, {}) of handle vertex {} lies {:.3g} mesh diagonals from the mesh; "
                              "targets must lie within {:g} diagonals",
                              target[0], target[1], target[2], m.handles_given[h],
                              distance / std::max(m.rest_diagonal, std::numeric_limits<double>::min()), max_target_reach));
  }
  m.targets = handle_positions;
}

namespace {

bool all_finite(const Vec4Array& p) {
  return std::all_of(p.begin(), p.end(),
                     [](const Vec4& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); });
}

}  // namespace

SolveResult Solver::solve(const Progress& progress) {
  Impl& m = *impl_;
  const auto t_start = Clock::now();
  SolveResult result;
  result.timings.precompute_ms = m.setup_ms + m.factor_ms;
  if (!m.system_ready) throw Error("the last constraints could not be factored (see that error); set other constraints first");
  if (!m.any_constraint) {
    m.set_rest();
    result.positions = m.to_caller(m.current);
    result.energy = {0.0};
    result.converged = true;
    result.timings.total_ms = ms_since(t_start);
    return result;
  }
  const Vec4Array before = m.current;
  m.running = &result.timings;
  struct Clear {
    const SolveTimings*& p;
    ~Clear() { p = nullptr; }
  } clear{m.running};
  m.place_constraints();
  auto t = Clock::now();
  // Never a non-finite energy reported as a result: the pose goes back to where the solve began.
  const auto fail_non_finite = [&](int iteration) {
    m.current = before;
    throw Error(fmt::format("the energy is not finite at iteration {} (an overflow: the targets are too far for the "
                            "mesh's scale); the pose was not changed",
                            iteration));
  };
  double energy = m.local_step(m.current.data(), false);
  result.timings.local_ms += ms_since(t);
  if (!std::isfinite(energy)) fail_non_finite(0);
  // The expanded form (rest + deformed - 2 tr(R S)) rounds by about (vertices x epsilon) of the rest term:
  // the bar held rigid came out at -7e-12 (-7e-14 of it). What lies within that is recorded as 0.
  const double noise = 1e-10 * m.cells->rest_sq();
  // A minimum of 0 (a rigid motion) gives no relative change to stop on: the solve stops once the energy is
  // below 1e-3 tolerance of the rest term (the noise band at the default 1e-7; armadillo moved rigidly: 127
  // iterations, not 230, and 1.2e-4 of the diagonal from the motion), and never below rounding's 1e-14.
  const double tiny = std::max(1e-14, 1e-3 * m.options.tolerance) * m.cells->rest_sq();
  const auto record = [&](double e) { result.energy.push_back(std::abs(e) <= noise ? 0.0 : e); };
  record(energy);
  const SolverOptions& o = m.options;
  if (o.tolerance > 0 && std::abs(energy) <= tiny) result.converged = true;
  const std::size_t nf = m.free_vertices.size();
  // Anderson's history lives for one solve: a new solve follows new targets or constraints.
  // (Newton and the two-level map have no form for smooth rotations, whose rotations are unknowns of their
  // own: Anderson there.)
  const bool accelerate = (o.acceleration == Acceleration::anderson || o.acceleration == Acceleration::two_level ||
                           o.acceleration == Acceleration::hybrid ||
                           ((o.acceleration == Acceleration::newton || o.acceleration == Acceleration::lbfgs) && m.smooth)) &&
                          nf > 0;
  // Smooth rotations: Anderson extrapolates the rotations (below).
  const bool rotation_anderson = accelerate && m.smooth;
  Anderson& anderson = m.anderson;
  anderson.reshape(accelerate ? (rotation_anderson ? 9 * static_cast<Eigen::Index>(m.r.size() - 1) : 3 * static_cast<Eigen::Index>(nf)) : 0,
                   o.history);
  Eigen::VectorXd &x = m.anderson_x, &g = m.anderson_g, &extrapolated = m.anderson_out;
  const auto global_step = [&] { m.global_step(result.timings, result.linear_solves); };
  // Records an iteration ending at energy `next`; false when the caller's progress stops the solve.
  const auto finish = [&](double next) {
    if (!std::isfinite(next)) fail_non_finite(result.iterations + 1);
    ++result.iterations;
    record(next);
    if (o.tolerance > 0 && (std::abs(next) <= tiny || std::abs(energy - next) < o.tolerance * std::abs(next)))
      result.converged = true;
    energy = next;
    return !progress || progress(result.iterations, next);
  };
  // After a rejection the next iterations take the plain step while the history rebuilds: 1, then 2, 4, ...
  // up to 16 while rejections follow each other (bunny00: 183 -> 119 iterations to 1e-3, 323 -> 68
  // rejections; docs/PERFORMANCE.md). The pairs are still recorded meanwhile.
  constexpr int longest_backoff = 16;
  int skip = 0, backoff = 0;
  const auto rejected = [&] {
    ++result.rejected_steps;
    anderson.restart();
    backoff = backoff > 0 ? std::min(2 * backoff, longest_backoff) : 1;
    skip = backoff;
  };
  // Whether to try the extrapolation Anderson offers.
  const auto try_it = [&](bool offered) {
    if (!offered) return false;
    if (skip == 0) return true;
    --skip;
    return false;
  };
  const bool two_level = o.acceleration == Acceleration::two_level && !m.smooth && nf > 0;
  const bool hybrid = o.acceleration == Acceleration::hybrid && !m.smooth && nf > 0;
  // (The two-level map's coarse space was set up with the factor, build_system.)
  bool newton = false;
  const auto start_newton = [&] {
    newton = true;
    for (Vec4Array* a : {&m.newton_x, &m.newton_z, &m.newton_r, &m.newton_p, &m.newton_ap, &m.newton_delta, &m.newton_lg})
      a->assign(m.current.size(), Vec4{});
  };
  if (o.acceleration == Acceleration::newton && !m.smooth && nf > 0) start_newton();
  CreepDetector creeping(o.tolerance);  // the hybrid's switch
  const bool lbfgs = o.acceleration == Acceleration::lbfgs && !m.smooth && nf > 0;
  if (lbfgs) m.lbfgs.reshape(3 * static_cast<Eigen::Index>(nf), o.history);  // a new solve, new pairs
  if (lbfgs && !result.converged) {
    t = Clock::now();
    m.lbfgs_start();
    result.timings.accelerate_ms += ms_since(t);
  }
  double radius = -1;  // Newton's trust region (in the L norm), set from the first local-global step
  while (!result.converged && result.iterations < o.max_iterations) {
    if (hybrid && !newton && creeping(result.energy)) {
      start_newton();
      radius = m.l_distance(x);
    }
    // Newton's first step is the local-global one (below): from a new target far away the quadratic model
    // is poor, and a radius grown on that step overshot (armadillo: three rejected steps, none without).
    if (newton && result.iterations > 0) {
      if (!finish(m.newton_step(energy, radius, result))) break;
      continue;
    }
    if (lbfgs) {
      if (!finish(m.lbfgs_step(energy, result))) break;
      continue;
    }
    if (rotation_anderson) {
      // Anderson over the rotations alone: G(R) = local(global(R), R), each state's positions global(R), so
      // that the local step needed to judge an extrapolation is the next G's. An iteration is one local step,
      // one global step and one energy pass (the first has no local step: the solve began with one).
      const auto positions_and_energy = [&] {  // (the free positions come from the rotations alone)
        global_step();
        const auto t0 = Clock::now();
        const double e = m.smooth_energy_at(m.current.data());
        result.timings.local_ms += ms_since(t0);
        return e;
      };
      if (result.iterations == 0) {
        if (!finish(positions_and_energy())) break;
        continue;
      }
      t = Clock::now();
      m.gather_rotations(x);
      // G(R_k) at x_k = global(R_k), whose covariances the last energy pass left (the pose has not moved since)
      m.smooth_local_step(m.current.data(), true);
      result.timings.local_ms += ms_since(t);
      t = Clock::now();
      m.gather_rotations(g);
      const bool accelerated = anderson.step(x, g, extrapolated, &m.pool);
      result.timings.accelerate_ms += ms_since(t);
      if (accelerated) {
        t = Clock::now();
        m.take_projected(extrapolated);
        result.timings.local_ms += ms_since(t);
      }
      double next = positions_and_energy();
      if (accelerated && !(next <= energy)) {  // the safeguard: back to G(R_k), and a new history
        ++result.rejected_steps;
        m.swap_saved_rotations();
        next = positions_and_energy();
        anderson.restart();
      }
      if (!finish(next)) break;
      continue;
    }
    if (accelerate) m.gather_free(x);
    // Inside the map that Anderson extrapolates: G(x) = LG(x + C(x)). (Every other iteration instead:
    // armadillo 19 / 32 iterations to 1e-2 / 1e-3 against 13 / 19, bunny00 91 / 118 against 44 / 50.)
    if (two_level) {
      t = Clock::now();
      m.coarse_correct(energy, result);
      result.timings.accelerate_ms += ms_since(t);
    }
    global_step();
    bool accelerated = false;
    if (accelerate) {
      t = Clock::now();
      m.gather_free(g);
      accelerated = try_it(anderson.step(x, g, extrapolated, &m.pool));
      if (accelerated) m.scatter_free(extrapolated);
      result.timings.accelerate_ms += ms_since(t);
    }
    t = Clock::now();
    double next = m.local_step(m.current.data(), false);
    if (accelerated && !(next <= energy)) {
      // The safeguard: back to the plain step G(x), which cannot raise the energy, and a new history.
      m.scatter_free(g);
      next = m.local_step(m.current.data(), false);
      rejected();
    } else if (accelerated) {
      backoff = 0;
    }
    result.timings.local_ms += ms_since(t);
    if (!finish(next)) break;
  }
  if (!all_finite(m.current)) {
    m.current = before;
    throw Error(
        fmt::format("the solve produced non-finite positions ({} weights, {} energy); the pose was not "
                    "changed",
                    to_string(o.weights), to_string(o.energy)));
  }
  result.positions = m.to_caller(m.current);
  result.timings.total_ms = ms_since(t_start);
  return result;
}

void Solver::set_thread_limit(int threads) { impl_->pool.set_active(threads); }

void Solver::reset() {
  impl_->set_rest();
  for (auto& q : impl_->rotations) q = identity_quaternions(impl_->batch_energy.size());
  if (impl_->smooth) {  // the rotations are the sweeps' state, not only a warm start
    impl_->r.assign(impl_->r.size(), Rotation{{1, 0, 0, 0, 1, 0, 0, 0, 1}});
    impl_->warm.assign(impl_->warm.size(), Eigen::Quaterniond::Identity());
  }
}

std::vector<Eigen::Matrix3d> Solver::rotations() const {
  const Impl& m = *impl_;
  std::vector<Eigen::Matrix3d> out(m.order.size());
  for (std::size_t k = 0; k < m.order.size(); ++k) out[static_cast<std::size_t>(m.order[k])] = m.rotation_of(static_cast<int>(k));
  return out;
}

void Solver::set_pose(const Positions& pose) {
  Impl& m = *impl_;
  if (pose.rows() != m.rest.vertex_count()) throw Error("set_pose: the pose has the wrong vertex count");
  if (!pose.allFinite()) throw Error("set_pose: the pose has non-finite coordinates");
  m.current = m.to_internal(pose);
}

Positions Solver::current_positions() const { return impl_->to_caller(impl_->current); }

SolveTimings Solver::progress_timings() const { return impl_->running ? *impl_->running : SolveTimings{}; }

const SolverOptions& Solver::options() const { return impl_->options; }
int Solver::vertex_count() const { return impl_->rest.vertex_count(); }
int Solver::factorizations() const { return impl_->factorizations; }

int Solver::coarse_nodes() const { return impl_->coarse ? impl_->coarse->nodes() : 0; }

double Solver::refit_rotations() { return impl_->local_step(impl_->current.data(), false); }

Eigen::VectorXd Solver::vertex_energies(bool per_area) const {
  const Impl& m = *impl_;
  const Mesh& rest = m.rest;
  const CornerWeights& c = m.corners;
  const int n = rest.vertex_count();
  Eigen::VectorXd energy = Eigen::VectorXd::Zero(n), area = Eigen::VectorXd::Zero(n);
  const auto edge = [&](int j, int k) {
    return Eigen::Vector3d(m.current[j][0] - m.current[k][0], m.current[j][1] - m.current[k][1], m.current[j][2] - m.current[k][2]);
  };
  const auto term = [&](int cell, int j, int k, double w) {
    const Rotation& r = m.r[static_cast<std::size_t>(cell)];
    const Eigen::Map<const Eigen::Matrix3d> rotation(r.c);  // column-major, as stored
    const Eigen::Vector3d e = (rest.positions.row(j) - rest.positions.row(k)).transpose();
    return w * (edge(j, k) - rotation * e).squaredNorm();
  };
  for (int f = 0; f < rest.triangle_count(); ++f) {
    const int t[3] = {rest.triangles(f, 0), rest.triangles(f, 1), rest.triangles(f, 2)};
    const Eigen::Vector3d a = rest.positions.row(t[0]), b = rest.positions.row(t[1]), d = rest.positions.row(t[2]);
    const double third = (b - a).cross(d - a).norm() / 6.0;
    for (int corner = 0; corner < 3; ++corner) {
      area[t[corner]] += third;
      const int j = t[(corner + 1) % 3], k = t[(corner + 2) % 3];
      const double w = c(f, corner);
      if (m.options.energy != Energy::spokes_and_rims) {
        energy[j] += term(j, j, k, w);
        energy[k] += term(k, j, k, w);
      } else {
        for (int cell : t) energy[cell] += term(cell, j, k, w);
      }
    }
  }
  if (m.smooth)  // half of each edge's bending term to each end
    for (int v = 0; v < n; ++v) energy[v] += 0.5 * m.bending_share(v, false);
  Eigen::VectorXd out(n);
  for (int v = 0; v < n; ++v)
    out[m.order[static_cast<std::size_t>(v)]] = per_area ? (area[v] > 0 ? energy[v] / area[v] : 0.0) : energy[v];
  return out;
}

double Solver::energy_of(const Positions& pose) {
  Impl& m = *impl_;
  if (pose.rows() != m.rest.vertex_count()) throw Error("energy_of: the pose has the wrong vertex count");
  return m.local_step(m.to_internal(pose).data(), true);
}

}  // namespace arap
