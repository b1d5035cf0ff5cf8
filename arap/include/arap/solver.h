#pragma once
// The ARAP solver (Sorkine & Alexa 2007): local-global iterations over a prefactored system.
//
//   Solver solver(rest, options);          // weights, cells, threads
//   solver.set_constraints(fixed, handles); // assembles over the free vertices and factors, when the set changes
//   solver.set_targets(handle_positions);   // #handles by 3; never refactors
//   SolveResult r = solver.solve();         // warm-started from the last solution
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "arap/error.h"
#include "arap/mesh.h"
#include "arap/weights.h"

namespace arap {

enum class Energy {
  spokes,           // Sorkine & Alexa: cell i holds the edges from i to its neighbours
  spokes_and_rims,  // Chao et al. 2010: cell i holds every edge of the triangles around i
  // Levi & Gotsman 2014 (CGAL's SRE_ARAP): the spokes energy plus alpha A sum over edges ij of
  // w_ij |R_i - R_j|^2 (A the rest area, alpha SolverOptions::smoothness), which smooths the rotations
  // across the surface; the local step fits each rotation with its neighbours' (colour by colour).
  smooth_rotations,
};

inline constexpr Energy energies[] = {Energy::spokes, Energy::spokes_and_rims, Energy::smooth_rotations};
const char* to_string(Energy e);
bool parse_energy(const std::string& text, Energy& out);

enum class Acceleration {
  none,      // plain local-global iterations
  anderson,  // Anderson acceleration of the local-global map (Peng et al. 2018), with an energy safeguard
  // Newton's method on E(p') = min_R E(p', R), with the exact Hessian (the rotations' response included)
  // in a trust region: each step is conjugate gradients preconditioned with the global step's factor
  // (their first iterate is the local-global step), and the local-global step replaces a step that would
  // raise the energy. For spokes and spokes-and-rims; smooth rotations use Anderson.
  newton,
  // Anderson acceleration of the two-level map: each iteration first moves the pose by a Galerkin Newton
  // step in a coarse space (linear blend skinning over SolverOptions::coarse_nodes nodes, an affine map
  // each, on the Hessian with each cell's curvature projected to keep it convex), kept if it lowers the
  // energy, then takes the local-global step. Two local steps per iteration. For spokes and
  // spokes-and-rims; smooth rotations use Anderson.
  two_level,
  // Anderson while it converges, then Newton steps (as `newton`) from the iteration where it creeps
  // (a steady rate near 1, CreepDetector in anderson.h): after a long drag Anderson creeps along a flat
  // valley for hundreds of iterations, which Newton crosses in tens of steps. For spokes and
  // spokes-and-rims; smooth rotations use Anderson.
  hybrid,
  // L-BFGS on E(p') = min_R E(p', R) with the global step's factor as the initial inverse Hessian (Liu,
  // Bouaziz and Kavan 2017): each iteration's direction comes from the last `history` secant pairs around
  // one back-substitution (without pairs it is the local-global step), and a backtracking line search
  // keeps the energy decreasing. The default: it creeps less than Anderson, so the tolerance stops it
  // nearer the minimum (after the editor's small moves, a median 0.9% of the diagonal from it at 1e-6
  // against the hybrid's 4.2%), and it crosses the flat valley after a long drag in less time than the
  // hybrid's Newton steps (docs/PERFORMANCE.md, sessions 15 and 16). For spokes and spokes-and-rims;
  // smooth rotations use Anderson.
  lbfgs,
};
inline constexpr Acceleration accelerations[] = {Acceleration::none, Acceleration::anderson, Acceleration::newton,
                                                 Acceleration::two_level, Acceleration::hybrid, Acceleration::lbfgs};
const char* to_string(Acceleration a);
bool parse_acceleration(const std::string& text, Acceleration& out);

struct SolverOptions {
  // The default pair: with spokes and rims each triangle's terms form its own Dirichlet energy, which is
  // non-negative for cotangent weights even on obtuse triangles, so E >= 0 and both steps decrease it.
  // Spokes alone with cotangent weights can go negative on obtuse meshes (see docs/ARCHITECTURE.md).
  Energy energy = Energy::spokes_and_rims;
  Weights weights = Weights::cotangent;
  int max_iterations = 1000;  // a safety cap: solves stop on the tolerance (bunny00 takes 100-150 iterations at 1e-7)
  // Stop when |E_{k-1} - E_k| / E_k < tolerance; 0 runs every iteration. 1e-7 rather than 1e-6: after small
  // moves L-BFGS then stops 0.3% of the diagonal from the minimum instead of 0.9% (docs/PERFORMANCE.md).
  double tolerance = 1e-7;
  int threads = 1;
  // Anderson (and the hybrid's first phase): each step extrapolates from the last `history` steps of the
  // local-global map; a step whose energy (its rotations fitted) exceeds the last accepted one is replaced
  // by the plain step, and the history restarts. L-BFGS: the secant pairs it keeps. Measured on the bench
  // meshes: docs/PERFORMANCE.md.
  Acceleration acceleration = Acceleration::lbfgs;
  int history = 5;
  int coarse_nodes = 64;  // two_level: the coarse space's nodes (1..1024; at most one per 8 vertices)
  double smoothness = 0.02;  // alpha of Energy::smooth_rotations (CGAL's example value); >= 0
};

struct SolveTimings {
  double precompute_ms = 0;  // weights, assembly and factorization (the last set_constraints, plus setup)
  double local_ms = 0;       // covariances, rotation fits and energy, summed over the iterations
  double rhs_ms = 0;         // right-hand sides (L-BFGS: its gradients, the same pass with L_w p' in it)
  double solve_ms = 0;       // back-substitution
  // Anderson's least squares and extrapolation; Newton's Hessian products and CG; the two-level map's
  // coarse space (its setup, assemblies and corrections, their local steps included); L-BFGS's recursion
  double accelerate_ms = 0;
  double total_ms = 0;       // the whole solve() call
  // The iterations' own time: every part above but the precomputation.
  double iterations_ms() const { return local_ms + rhs_ms + solve_ms + accelerate_ms; }
};

struct SolveResult {
  Positions positions;  // #V by 3
  int iterations = 0;
  std::vector<double> energy;  // E_0 (the initial guess), then after each iteration (one local step and one solve)
  bool converged = false;
  // Anderson or Newton steps the safeguard replaced by the plain step (one more local step each), and
  // coarse corrections it dropped (two_level)
  int rejected_steps = 0;
  int linear_solves = 0;   // back-substitutions: one per plain or Anderson iteration, 1 + the CG steps per Newton step
  SolveTimings timings;
};

inline constexpr double max_target_reach = 1e12;  // bounding-box diagonals from the rest mesh's centre
inline constexpr double max_coordinate = 1e100;   // the largest rest coordinate the solver accepts

class Solver {
 public:
  // Throws arap::Error for an empty mesh, an index out of range, a coordinate that is not finite or
  // exceeds max_coordinate, or options out of range.
  Solver(const Mesh& rest, SolverOptions options = {});
  ~Solver();
  Solver(Solver&&) noexcept;
  Solver& operator=(Solver&&) noexcept;

  // Fixed vertices stay at their rest positions; handles go to their targets (initially their rest
  // positions). Throws arap::Error for an index out of range or a vertex that is both. Refactors only when
  // the set of constrained vertices differs from the last one.
  void set_constraints(const std::vector<int>& fixed, const std::vector<int>& handles);
  // One row per handle, in the order given to set_constraints. Throws for a wrong size, a non-finite value,
  // or a target farther than max_target_reach bounding-box diagonals from the rest mesh's centre.
  void set_targets(const Positions& handle_positions);
  // Called after each iteration with its number (1-based) and energy; returning false stops the solve
  // there (the editor stops when newer targets arrive; the CLI prints progress).
  using Progress = std::function<bool(int iteration, double energy)>;

  // Iterates from the last solution (the rest pose at first). Throws arap::Error rather than publish a
  // non-finite position.
  SolveResult solve(const Progress& progress = {});

  // Uses at most `threads` of options().threads from the next iteration on (at least one), and may be called
  // from a Progress callback: the editor gives the solver a core fewer while frames are drawn at full rate.
  // The iterates do not depend on it.
  void set_thread_limit(int threads);

  // Discards the warm start: the next solve begins from the rest pose.
  void reset();
  // The next solve begins from `pose` (#V by 3, finite), e.g. the pose a previous solver reached.
  void set_pose(const Positions& pose);
  // The current iterate, in the caller's vertex order (inside a Progress callback: the latest iteration).
  Positions current_positions() const;
  // Inside a Progress callback: the running solve's timings so far (the profiler's per-iteration parts).
  SolveTimings progress_timings() const;

  const SolverOptions& options() const;
  int vertex_count() const;
  // How many times the system was factored so far (for tests of "only when the set changes").
  int factorizations() const;
  // The two-level map's coarse nodes: options().coarse_nodes, at most one per 8 vertices; 0 before the
  // first two-level solve.
  int coarse_nodes() const;
  // The energy of any pose, with rotations fitted to it: min over R of E(p', R).
  double energy_of(const Positions& pose);
  // Fits every cell's rotation to the current iterate, as a local step does, and returns the energy with
  // them (after set_pose, before vertex_energies).
  double refit_rotations();
  // Each vertex's share of the energy at the current iterate with the rotations of the last local step
  // (fitted to it after any solve): the terms of its cell, so that they sum to E. With per_area, divided
  // by the cell's rest area (a third of its triangles'): a dimensionless measure of how far the
  // neighbourhood is from rigid, 0 where it is rigid and comparable across meshes and scales (the
  // editor's rigidity heat map). In the caller's vertex order.
  Eigen::VectorXd vertex_energies(bool per_area) const;
  // The rotations of the last local step, one per vertex in the caller's order (tests, diagnostics).
  std::vector<Eigen::Matrix3d> rotations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace arap
