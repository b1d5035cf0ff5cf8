// The supernodal Cholesky factor (factor.h) against dense solves: random sparse SPD systems, the parallel
// plan on two threads, and the matrices it must refuse.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <random>

#include "factor.h"
#include "ordering.h"
#include "thread_pool.h"

namespace arap {
namespace {

// A side x side grid's Laplacian with random edge weights, plus `shift` on the diagonal, in the solver's
// fill-reducing order (whose elimination tree splits into subtrees for the threads).
Eigen::SparseMatrix<double> ordered_grid(int side, double shift, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.1, 2.0);
  const int m = side * side;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const int v = i * side + j;
      t.emplace_back(v, v, shift);
      for (const auto& [a, c] : {std::pair{i + 1, j}, std::pair{i, j + 1}})
        if (a < side && c < side) {
          const int w = a * side + c;
          const double weight = u(rng);
          t.emplace_back(v, v, weight), t.emplace_back(w, w, weight), t.emplace_back(v, w, -weight),
              t.emplace_back(w, v, -weight);
        }
    }
  Eigen::SparseMatrix<double> natural(m, m);
  natural.setFromTriplets(t.begin(), t.end());
  const std::vector<int> order = fill_reducing_order(natural);
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_new(m);
  for (int k = 0; k < m; ++k) to_new.indices()[order[static_cast<std::size_t>(k)]] = k;
  Eigen::SparseMatrix<double> grid(m, m);
  grid = natural.twistedBy(to_new);
  return grid;
}

TEST(Factor, ThreeColumnSolveMatchesADenseSolve) {
  // A random sparse SPD matrix: a weighted graph Laplacian plus a positive diagonal.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  const int n = 300;
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
  for (int e = 0; e < 4 * n; ++e) {
    const int i = static_cast<int>(rng() % n), j = static_cast<int>(rng() % n);
    if (i == j) continue;
    const double w = u(rng);
    dense(i, i) += w, dense(j, j) += w, dense(i, j) -= w, dense(j, i) -= w;
  }
  dense.diagonal().array() += 0.05;
  const Eigen::SparseMatrix<double> sparse = dense.sparseView();
  Factor f;
  ASSERT_TRUE(f.compute(sparse));
  Positions b = Positions::Random(n, 3);
  const Eigen::MatrixXd expected = dense.ldlt().solve(Eigen::MatrixXd(b));
  f.solve_in_place(b);
  EXPECT_LT((Eigen::MatrixXd(b) - expected).cwiseAbs().maxCoeff(), 1e-10);
  // The parallel plan needs a larger system: a grid Laplacian, solved on two threads.
  const int side = 90, m = side * side;
  const Eigen::SparseMatrix<double> grid = ordered_grid(side, 1e-3, rng);
  Factor serial, parallel;
  ThreadPool pool(2);
  ASSERT_TRUE(serial.compute(grid, 1));
  ASSERT_TRUE(parallel.compute(grid, 2, &pool));  // factored on two threads too
  // The separators of nested dissection form supernodes of many columns (dense blocks in the solve).
  EXPECT_LT(serial.supernodes(), m * 3 / 4);
  Positions x = Positions::Random(m, 3), y = x;
  const Eigen::MatrixXd rhs = x;
  serial.solve_in_place(x);
  parallel.solve_in_place(y, &pool);
  EXPECT_LT((grid * Eigen::MatrixXd(x) - rhs).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((x - y).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::MatrixXd indefinite = dense;
  indefinite(0, 0) = -1;
  EXPECT_FALSE(f.compute(Eigen::SparseMatrix<double>(indefinite.sparseView())));
}

TEST(Factor, APlanOfPartsGivesTheSameBitsOnAnyPool) {
  // The plan, not the pool, fixes the order of the sums: factored and solved without a pool, on one thread
  // and on three, a plan of Factor::plan_parts parts gives the same factor and the same solution, to the
  // bit, in double and in single precision; and it solves the system.
  std::mt19937 rng(13);
  const int side = 90, m = side * side;
  const Eigen::SparseMatrix<double> grid = ordered_grid(side, 1e-3, rng);
  Vec4Array b(static_cast<std::size_t>(m));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& v : b) v = Vec4{u(rng), u(rng), u(rng), 0.0};
  ThreadPool one(1), three(3);
  std::vector<Vec4Array> exact, single;
  for (ThreadPool* pool : {static_cast<ThreadPool*>(nullptr), &one, &three}) {
    Factor f;
    ASSERT_TRUE(f.compute(grid, Factor::plan_parts, pool));
    exact.push_back(b);
    f.solve_in_place(exact.back().data(), pool);
    f.keep_single_precision();
    single.push_back(b);
    f.solve_single_in_place(single.back().data(), pool);
  }
  const auto same = [](const Vec4Array& x, const Vec4Array& y) {
    for (std::size_t i = 0; i < x.size(); ++i)
      for (int c = 0; c < 4; ++c)
        if (x[i][c] != y[i][c]) return false;
    return true;
  };
  for (std::size_t k = 1; k < exact.size(); ++k) {
    EXPECT_TRUE(same(exact[k], exact[0])) << k;
    EXPECT_TRUE(same(single[k], single[0])) << k;
  }
  Positions x(m, 3);
  for (int i = 0; i < m; ++i)
    for (int c = 0; c < 3; ++c) x(i, c) = exact[0][static_cast<std::size_t>(i)][c];
  Eigen::MatrixXd rhs(m, 3);
  for (int i = 0; i < m; ++i)
    for (int c = 0; c < 3; ++c) rhs(i, c) = b[static_cast<std::size_t>(i)][c];
  EXPECT_LT((grid * Eigen::MatrixXd(x) - rhs).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Factor, SolvesWithItsValuesInSinglePrecisionToAboutSevenDigits) {
  // The preconditioner's solve: the factor of a grid Laplacian rounded to floats, serial and on two
  // threads, against the exact solve. Its error is that of a relative perturbation of 1e-7 of the factor,
  // amplified by the condition number, and nowhere near the double solve's.
  const int side = 60, m = side * side;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  const Eigen::SparseMatrix<double> grid = ordered_grid(side, 1e-2, rng);
  ThreadPool pool(2);
  Factor f;
  ASSERT_TRUE(f.compute(grid, 2, &pool));
  Vec4Array b(static_cast<std::size_t>(m));
  for (auto& v : b) v = Vec4{u(rng), u(rng), u(rng), 0.0};
  Vec4Array exact = b, before = b, single = b, parallel = b;
  f.solve_in_place(exact.data());
  f.solve_single_in_place(before.data());  // without the rounded copy: the full solve
  f.keep_single_precision();
  f.solve_single_in_place(single.data());
  f.solve_single_in_place(parallel.data(), &pool);
  double error = 0, scale = 0, same = 0, threads = 0;
  for (std::size_t i = 0; i < b.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      error = std::max(error, std::abs(single[i][c] - exact[i][c]));
      scale = std::max(scale, std::abs(exact[i][c]));
      same = std::max(same, std::abs(before[i][c] - exact[i][c]));
      threads = std::max(threads, std::abs(parallel[i][c] - single[i][c]));
    }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(error, 1e-12 * scale);  // the values were rounded
  EXPECT_LT(error, 1e-4 * scale);
  EXPECT_LT(threads, 1e-9 * scale);
  // A new factorization drops the rounded copy of the old values.
  Eigen::SparseMatrix<double> doubled = 2.0 * grid;
  ASSERT_TRUE(f.compute(doubled, 2, &pool));
  Vec4Array half = b;
  f.solve_single_in_place(half.data());
  for (std::size_t i = 0; i < b.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(half[i][c], 0.5 * exact[i][c], 1e-9 * scale);
}

TEST(Factor, RefactorsSystemsThatGrowAndShrinkAndSolvesEach) {
  // The editor refactors one Factor whenever the constraints change: a system larger than any before
  // (constraints erased) gets new room for its values, a smaller one reuses the old. Each solve, exact and
  // in single precision, must be the new system's, with nothing of the last one's values left in it.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ThreadPool pool(2);
  Factor f;
  for (const int side : {30, 70, 50, 71}) {
    const Eigen::SparseMatrix<double> grid = ordered_grid(side, 1e-2, rng);
    const int m = side * side;
    ASSERT_TRUE(f.compute(grid, 2, &pool)) << side;
    ASSERT_EQ(f.rows(), m);
    f.keep_single_precision();
    Positions x = Positions::NullaryExpr(m, 3, [&] { return u(rng); });
    const Eigen::MatrixXd rhs = x;
    Vec4Array single(static_cast<std::size_t>(m));
    for (int i = 0; i < m; ++i) single[static_cast<std::size_t>(i)] = Vec4{rhs(i, 0), rhs(i, 1), rhs(i, 2), 0.0};
    f.solve_in_place(x, &pool);
    f.solve_single_in_place(single.data(), &pool);
    const Eigen::MatrixXd exact = x;
    EXPECT_LT((grid * exact - rhs).cwiseAbs().maxCoeff(), 1e-9 * rhs.cwiseAbs().maxCoeff()) << side;
    double error = 0.0;
    for (int i = 0; i < m; ++i)
      for (int c = 0; c < 3; ++c) error = std::max(error, std::abs(single[static_cast<std::size_t>(i)][c] - exact(i, c)));
    EXPECT_LT(error, 1e-4 * exact.cwiseAbs().maxCoeff()) << side;
  }
}

TEST(Factor, RejectsWhatIsNotPositiveDefiniteAndSolvesTheSmallest) {
  Eigen::SparseMatrix<double> one(1, 1);
  one.insert(0, 0) = 4.0;
  Factor f;
  ASSERT_TRUE(f.compute(one));
  Positions b(1, 3);
  b << 2.0, -4.0, 8.0;
  f.solve_in_place(b);
  EXPECT_DOUBLE_EQ(b(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(b(0, 2), 2.0);
  // A path graph's Laplacian plus a diagonal, then broken four ways.
  const int n = 50;
  Eigen::MatrixXd good = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) good(i, i) += 1, good(i + 1, i + 1) += 1, good(i, i + 1) = good(i + 1, i) = -1;
  good.diagonal().array() += 0.01;
  ASSERT_TRUE(f.compute(Eigen::SparseMatrix<double>(good.sparseView())));
  Eigen::MatrixXd negative = good, not_finite = good, singular = good;
  negative(n - 1, n - 1) = -0.5;  // fails in the last supernode, after all updates
  not_finite(10, 9) = not_finite(9, 10) = std::nan("");
  singular.diagonal().array() -= 0.01;  // a Laplacian: positive semi-definite only
  for (const Eigen::MatrixXd* m : {&negative, &not_finite, &singular})
    EXPECT_FALSE(f.compute(Eigen::SparseMatrix<double>(m->sparseView())));
  Eigen::SparseMatrix<double> empty_column = good.sparseView();
  empty_column.prune([](Eigen::Index r, Eigen::Index c, double) { return r != 7 && c != 7; });
  EXPECT_FALSE(f.compute(empty_column));
}

}  // namespace
}  // namespace arap
