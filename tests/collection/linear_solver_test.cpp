// The CG preconditioner's parts (lib/collection internals): the coarse Galerkin matrix and the
// cells' correction against their definitions, Πᵀ A Π with Π built explicitly; the stencil
// product against the dense matrix (and its AVX2 path against the baseline's);
// the incomplete Cholesky factor against hand elimination; CHOLMOD's factor on two threads at once
// against the same factor on one.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include <Eigen/Dense>

#include "grid_stencil.hpp"
#include "intrinsic/collection/linear_solver.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/lanes.hpp"
#include "spd_solve.hpp"

namespace intrinsic::collection::detail {
namespace {

// Π: per pixel, the four bilinear hat weights of the surrounding nodes times (1, guide).
Eigen::MatrixXd interpolation(const ImageF& guide, int spacing) {
  const int nodes_x = (guide.width() - 1 + spacing - 1) / spacing + 1;
  const int nodes_y = (guide.height() - 1 + spacing - 1) / spacing + 1;
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(guide.pixel_count()), 4 * nodes_x * nodes_y);
  for (int y = 0; y < guide.height(); ++y)
    for (int x = 0; x < guide.width(); ++x) {
      const int i = x / spacing, j = y / spacing;
      const double fx = static_cast<double>(x - i * spacing) / spacing, fy = static_cast<double>(y - j * spacing) / spacing;
      const double weights[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
      const int nodes[4][2] = {{i, j}, {i + 1, j}, {i, j + 1}, {i + 1, j + 1}};
      for (int n = 0; n < 4; ++n) {
        if (weights[n] == 0.0) continue;
        const int column = 4 * (nodes[n][0] + nodes[n][1] * nodes_x);
        const int row = x + y * guide.width();
        p(row, column) += weights[n];
        for (int c = 0; c < 3; ++c) p(row, column + 1 + c) += weights[n] * guide(x, y, c);
      }
    }
  return p;
}

// A random guide in [0.5, 1] and a random stencil on it, with the stencil's dense matrix.
struct RandomGrid {
  ImageF guide;
  GridStencil<double> stencil;
  Eigen::MatrixXd a;
};

RandomGrid random_grid(int width, int height, std::mt19937& random) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  RandomGrid grid{ImageF(width, height, 3), GridStencil<double>(width, height), {}};
  for (float& v : grid.guide.values()) v = static_cast<float>(0.5 + 0.5 * uniform(random));
  for (int s = 0; s < GridStencil<double>::kSlots; ++s)
    for (std::int64_t i = 0; i < grid.stencil.pixels(); ++i) grid.stencil.coefficient(s, i) = uniform(random);
  const Eigen::MatrixXd lower = Eigen::MatrixXd(grid.stencil.to_sparse_lower());
  grid.a = lower + lower.transpose() - Eigen::MatrixXd(lower.diagonal().asDiagonal());
  return grid;
}

void expect_galerkin_matches_definition(int width, int height, int spacing) {
  std::mt19937 random(17);
  const auto [guide, stencil, a] = random_grid(width, height, random);
  const Eigen::MatrixXd p = interpolation(guide, spacing);
  const Eigen::MatrixXd expected = p.transpose() * a * p;
  const Eigen::MatrixXd computed = Eigen::MatrixXd(galerkin_coarse_matrix(stencil, guide, spacing));
  ASSERT_EQ(computed.rows(), expected.rows());
  const Eigen::MatrixXd expected_lower = expected.triangularView<Eigen::Lower>();
  EXPECT_LT((computed - expected_lower).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff())
      << width << "x" << height << ", spacing " << spacing;
}

TEST(GalerkinCoarseMatrix, MatchesTheExplicitProduct) {
  expect_galerkin_matches_definition(23, 17, 4);  // last nodes past the image
  expect_galerkin_matches_definition(25, 17, 4);  // last nodes on the last pixel
  expect_galerkin_matches_definition(19, 14, 3);
  expect_galerkin_matches_definition(9, 7, 2);
  expect_galerkin_matches_definition(7, 6, 1);  // every pixel a node
}

// Π of the cells: per pixel, (1, guide) in the four unknowns of its cell, written out.
Eigen::MatrixXd cell_interpolation(const ImageF& guide, int spacing) {
  const int cells_x = (guide.width() + spacing - 1) / spacing, cells_y = (guide.height() + spacing - 1) / spacing;
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(guide.pixel_count()), 4 * cells_x * cells_y);
  for (int y = 0; y < guide.height(); ++y)
    for (int x = 0; x < guide.width(); ++x) {
      const int column = 4 * (x / spacing + (y / spacing) * cells_x), row = x + y * guide.width();
      p(row, column) = 1.0;
      for (int c = 0; c < 3; ++c) p(row, column + 1 + c) = guide(x, y, c);
    }
  return p;
}

// The cells' Galerkin matrix against Πᵀ A Π, and the correction against Π (ΠᵀAΠ)⁻¹ Πᵀ r per
// channel, A a different definite matrix per channel; cells cut at the right and bottom edges.
TEST(CellCorrection, MatchesTheExplicitProducts) {
  std::mt19937 random(19);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (const auto& [width, height, spacing] : {std::array{23, 17, 5}, std::array{12, 8, 4}}) {
    const auto [guide, stencil, a] = random_grid(width, height, random);
    const Eigen::MatrixXd p = cell_interpolation(guide, spacing);
    CellCorrection cells(guide, spacing);
    ASSERT_EQ(cells.unknowns(), p.cols());
    const Eigen::MatrixXd galerkin = cell_galerkin_matrix(stencil, cells);
    const Eigen::MatrixXd expected = p.transpose() * a * p;
    EXPECT_LT((galerkin - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff())
        << width << "x" << height << ", spacing " << spacing;

    const Eigen::Index n = static_cast<Eigen::Index>(guide.pixel_count());
    std::array<Eigen::MatrixXd, 3> definite;
    for (int c = 0; c < 3; ++c) {
      const Eigen::MatrixXd b = Eigen::MatrixXd::Random(n, n);
      definite[c] = p.transpose() * (b * b.transpose() + (c + 1.0) * Eigen::MatrixXd::Identity(n, n)) * p;
    }
    ASSERT_TRUE(cells.factorize(definite));
    std::vector<double> r(3 * n), z(3 * n);
    for (double& v : r) v = uniform(random);
    for (double& v : z) v = uniform(random);
    const std::vector<double> before = z;
    cells.add(r.data(), z.data());
    for (int c = 0; c < 3; ++c) {
      Eigen::VectorXd rc(n);
      for (Eigen::Index i = 0; i < n; ++i) rc[i] = r[3 * i + c];
      // With the ridge the factorisation adds (1e-9 of the largest diagonal entry).
      Eigen::MatrixXd ridged = definite[c];
      ridged.diagonal().array() += 1e-9 * definite[c].diagonal().cwiseAbs().maxCoeff();
      const Eigen::VectorXd correction = p * ridged.ldlt().solve(p.transpose() * rc);
      for (Eigen::Index i = 0; i < n; ++i)
        EXPECT_NEAR(z[3 * i + c] - before[3 * i + c], correction[i], 1e-8 * correction.cwiseAbs().maxCoeff())
            << "pixel " << i << " channel " << c;
    }
  }
}

// M = L Lᵀ of a factor, read back through its solve: M⁻¹ column by column.
Eigen::MatrixXd preconditioner_matrix(const IncompleteFactor& factor, Eigen::Index n) {
  Eigen::MatrixXd inverse(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::VectorXd unit = Eigen::VectorXd::Unit(n, j);
    factor.solve<1>(unit.data(), inverse.col(j).data());
  }
  return inverse.inverse();
}

SparseLower sparse_lower(const Eigen::MatrixXd& dense) {
  return dense.triangularView<Eigen::Lower>().toDenseMatrix().sparseView();
}

TEST(IncompleteCholesky, IsTheExactFactorWhenTheEliminationMakesNoFill) {
  // A banded matrix with its whole band stored fills nothing outside it; rows scaled over eight
  // orders of magnitude check that the factor's own diagonal scaling is undone.
  constexpr int kSize = 40, kBand = 3;
  std::mt19937 random(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(kSize, kSize);
  for (int i = 0; i < kSize; ++i)
    for (int j = std::max(0, i - kBand); j < i; ++j) b(i, j) = b(j, i) = uniform(random);
  for (int i = 0; i < kSize; ++i) b(i, i) = 2.0 * kBand + 1.0;
  Eigen::VectorXd d(kSize);
  for (int i = 0; i < kSize; ++i) d[i] = std::pow(10.0, i % 5 - 2);
  const Eigen::MatrixXd a = d.asDiagonal() * b * d.asDiagonal();
  IncompleteFactor factor;
  factor.compute(sparse_lower(a));
  const Eigen::VectorXd rhs = Eigen::VectorXd::NullaryExpr(kSize, [&] { return uniform(random); });
  Eigen::VectorXd x(kSize);
  factor.solve<1>(rhs.data(), x.data());
  const Eigen::VectorXd exact = a.llt().solve(rhs);
  // L is stored in single precision.
  EXPECT_LT(((x - exact).array() / exact.array()).abs().maxCoeff(), 1e-4);
}

TEST(IncompleteCholesky, KeepsTheLargestEntriesOfEachColumnFillIncluded) {
  // A 4-cycle whose columns all have the norm √17.01, so that the factor's scaling is uniform
  // and cancels. Eliminating column 0 fills (2,1) with −a10·a20/a00 = −0.258; column 1 keeps one
  // entry, and that fill outweighs its own (3,1) = 0.1, which is dropped. By hand:
  const double a00 = std::sqrt(15.01), a33 = std::sqrt(16.99);
  Eigen::Matrix4d a;
  a << a00, 1, 1, 0,  //
      1, 4, 0, 0.1,   //
      1, 0, 4, 0.1,   //
      0, 0.1, 0.1, a33;
  Eigen::Matrix4d l = Eigen::Matrix4d::Zero();
  l(0, 0) = std::sqrt(a00);
  l(1, 0) = l(2, 0) = 1.0 / l(0, 0);
  double d1 = 4 - l(1, 0) * l(1, 0), d2 = 4 - l(2, 0) * l(2, 0), d3 = a33;
  l(1, 1) = std::sqrt(d1);
  l(2, 1) = -l(2, 0) * l(1, 0) / l(1, 1);  // the fill, kept
  const double dropped = 0.1 / l(1, 1);
  d2 -= l(2, 1) * l(2, 1);
  d3 -= dropped * dropped;  // the diagonal sees every computed entry, dropped ones too
  l(2, 2) = std::sqrt(d2);
  l(3, 2) = 0.1 / l(2, 2);  // column 1 no longer reaches row 3
  d3 -= l(3, 2) * l(3, 2);
  l(3, 3) = std::sqrt(d3);
  IncompleteFactor factor;
  factor.compute(sparse_lower(a));
  const Eigen::Matrix4d expected = l * l.transpose();
  EXPECT_LT((preconditioner_matrix(factor, 4) - expected).cwiseAbs().maxCoeff(), 1e-5 * expected.cwiseAbs().maxCoeff())
      << preconditioner_matrix(factor, 4) << "\n\n" << expected;
}

// y (+)= S x over K interleaved channels against the dense symmetric matrix, on grids with and
// without interior pixels (multiply_rows has a separate loop for them).
template <typename Scalar, int K>
void expect_product_matches_dense(int width, int height, bool accumulate) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  GridStencil<Scalar> stencil(width, height);
  for (int s = 0; s < GridStencil<Scalar>::kSlots; ++s)
    for (std::int64_t i = 0; i < stencil.pixels(); ++i) stencil.coefficient(s, i) = static_cast<Scalar>(uniform(random));
  const Eigen::MatrixXd lower = Eigen::MatrixXd(stencil.to_sparse_lower());
  const Eigen::MatrixXd a = lower + lower.transpose() - Eigen::MatrixXd(lower.diagonal().asDiagonal());
  const auto n = static_cast<Eigen::Index>(stencil.pixels());
  Eigen::MatrixXd x(K, n), y(K, n);  // column i: pixel i's K channels, as interleaved in memory
  for (double& v : x.reshaped()) v = uniform(random);
  for (double& v : y.reshaped()) v = uniform(random);
  const Eigen::MatrixXd expected = (accumulate ? y : Eigen::MatrixXd::Zero(K, n)) + x * a.transpose();
  stencil.template multiply<K>(x.data(), y.data(), accumulate);
  EXPECT_LT((y - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff())
      << width << "x" << height << ", K " << K << (accumulate ? ", accumulating" : "");
}

TEST(GridStencil, ProductMatchesTheDenseMatrix) {
  for (const bool accumulate : {false, true})
    for (const auto& [width, height] : {std::pair{23, 17}, std::pair{9, 6}, std::pair{4, 4}, std::pair{1, 7}}) {
      expect_product_matches_dense<double, 1>(width, height, accumulate);
      expect_product_matches_dense<double, 3>(width, height, accumulate);
    }
}

// The interior pixels run in vector lanes, 4 with AVX2 and 2 on the baseline, each pixel's sum
// in the same order: both paths give the same bits. Widths leave remainders on both paths.
template <typename Scalar, int K>
void expect_paths_give_the_same_bits(int width, int height) {
  std::mt19937 random(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  GridStencil<Scalar> stencil(width, height);
  for (int s = 0; s < GridStencil<Scalar>::kSlots; ++s)
    for (std::int64_t i = 0; i < stencil.pixels(); ++i) stencil.coefficient(s, i) = static_cast<Scalar>(uniform(random));
  std::vector<double> x(static_cast<std::size_t>(stencil.pixels()) * K), y0(x.size());
  for (double& v : x) v = uniform(random);
  for (double& v : y0) v = uniform(random);
  for (const bool accumulate : {false, true}) {
    std::vector<double> avx2 = y0, baseline = y0;
    stencil.template multiply<K>(x.data(), avx2.data(), accumulate);
    {
      const intrinsic::detail::ScopedBaselineIsa scoped;
      stencil.template multiply<K>(x.data(), baseline.data(), accumulate);
    }
    EXPECT_EQ(0, std::memcmp(avx2.data(), baseline.data(), avx2.size() * sizeof(double)))
        << width << "x" << height << ", K " << K << (accumulate ? ", accumulating" : "");
  }
}

TEST(GridStencil, Avx2AndBaselinePathsGiveTheSameBits) {
  if (!intrinsic::detail::use_avx2()) GTEST_SKIP() << "the AVX2 path is not taken on this machine";
  for (const auto& [width, height] : {std::pair{23, 17}, std::pair{70, 9}, std::pair{7, 5}}) {
    expect_paths_give_the_same_bits<double, 1>(width, height);
    expect_paths_give_the_same_bits<double, 3>(width, height);
  }
}

TEST(GridStencil, SparseLowerWithExtraEntriesIsTheSum) {
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (const auto& [width, height] : {std::pair{6, 5}, std::pair{3, 4}, std::pair{1, 3}}) {
    GridStencil<double> stencil(width, height);
    for (int s = 0; s < GridStencil<double>::kSlots; ++s)
      for (std::int64_t i = 0; i < stencil.pixels(); ++i) stencil.coefficient(s, i) = uniform(random);
    const Eigen::Index n = stencil.pixels();
    std::vector<Eigen::Triplet<double>> triplets;
    std::uniform_int_distribution<Eigen::Index> pixel(0, n - 1);
    for (int k = 0; k < 12; ++k) {  // entries on and off the stencil's pattern, the diagonal too
      const Eigen::Index a = pixel(random), b = k % 4 == 0 ? a : pixel(random);
      triplets.emplace_back(std::max(a, b), std::min(a, b), uniform(random));
    }
    SparseLower extra(n, n);
    extra.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::MatrixXd expected = Eigen::MatrixXd(stencil.to_sparse_lower()) + Eigen::MatrixXd(extra);
    const SparseLower sum = stencil.to_sparse_lower(extra);
    EXPECT_TRUE(sum.isCompressed());
    EXPECT_EQ((Eigen::MatrixXd(sum) - expected).cwiseAbs().maxCoeff(), 0.0) << width << "x" << height;
  }
}

// The preconditioner's coarse solve: the single-precision copy of a supernodal factor against
// CHOLMOD's own double-precision solve, on a 2-D 4-unknown-per-node system like the coarse grid's.
TEST(SinglePrecisionFactor, SolvesLikeCholmodToSinglePrecision) {
  constexpr int kSide = 40, kUnknowns = 4;
  std::mt19937 random(5);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  // B Bᵀ-like couplings between the unknowns of neighbouring nodes, made definite by the diagonal.
  const Eigen::Index n = kSide * kSide * kUnknowns;
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(n);
  for (int y = 0; y < kSide; ++y)
    for (int x = 0; x < kSide; ++x)
      for (int dy = 0; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          if ((dy == 0 && dx < 0) || x + dx < 0 || x + dx >= kSide || y + dy >= kSide) continue;
          for (int a = 0; a < kUnknowns; ++a)
            for (int b = 0; b < kUnknowns; ++b) {
              const Eigen::Index i = (x + y * kSide) * kUnknowns + a, j = (x + dx + (y + dy) * kSide) * kUnknowns + b;
              if (j <= i) continue;
              const double v = uniform(random);
              triplets.emplace_back(j, i, v);
              row_sum[i] += std::abs(v);
              row_sum[j] += std::abs(v);
            }
        }
  for (Eigen::Index i = 0; i < n; ++i) triplets.emplace_back(i, i, row_sum[i] + 0.1);
  SparseLower lower(n, n);
  lower.setFromTriplets(triplets.begin(), triplets.end());
  CholeskyFactor factor(CholeskyFactor::Ordering::kNestedDissection);
  factor.factorize(lower);
  const SinglePrecisionFactor single(factor);
  Eigen::MatrixXd b(n, 3);
  for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = uniform(random);
  Eigen::MatrixXd expected(n, 3);
  for (int c = 0; c < 3; ++c) expected.col(c) = factor.solve(Eigen::VectorXd(b.col(c)));
  Eigen::MatrixXd computed = b;
  single.solve(computed);
  for (int c = 0; c < 3; ++c)
    EXPECT_LT((computed.col(c) - expected.col(c)).norm(), 1e-5 * expected.col(c).norm()) << "column " << c;
  // Three columns are solved together, any other count one at a time: the same bits.
  for (int c = 0; c < 3; ++c) {
    Eigen::MatrixXd alone = b.col(c);
    single.solve(alone);
    EXPECT_EQ(0, std::memcmp(alone.data(), computed.col(c).data(), static_cast<std::size_t>(n) * sizeof(double)))
        << "column " << c;
  }
  Eigen::MatrixXd four(n, 4);
  four << b, b.col(1);
  single.solve(four);
  EXPECT_EQ(0, std::memcmp(four.data(), computed.data(), static_cast<std::size_t>(3 * n) * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(four.col(3).data(), computed.col(1).data(), static_cast<std::size_t>(n) * sizeof(double)));
}

// A 2-D grid Laplacian plus a diagonal: large enough for CHOLMOD's supernodes, and so BLAS.
SparseLower grid_matrix(int side, double diagonal) {
  std::vector<Eigen::Triplet<double>> triplets;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int i = x + y * side;
      triplets.emplace_back(i, i, 4.0 + diagonal);
      if (x + 1 < side) triplets.emplace_back(i + 1, i, -1.0);
      if (y + 1 < side) triplets.emplace_back(i + side, i, -1.0);
    }
  SparseLower lower(side * side, side * side);
  lower.setFromTriplets(triplets.begin(), triplets.end());
  return lower;
}

// The photos' threads factorise and solve at once. A BLAS that is not safe for concurrent calls
// (single-threaded OpenBLAS) gave other results there, or no factor; ctest also runs this test
// against each BLAS library it finds installed (tests/collection/CMakeLists.txt).
TEST(CholeskyFactor, TwoThreadsAtOnceGiveTheOneThreadResults) {
  const std::array<SparseLower, 2> matrices = {grid_matrix(90, 0.01), grid_matrix(90, 0.5)};
  const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(matrices[0].rows(), -1.0, 1.0);
  std::array<Eigen::VectorXd, 2> expected;
  for (int k = 0; k < 2; ++k) {
    CholeskyFactor factor;
    factor.factorize(matrices[k]);
    expected[k] = factor.solve(rhs);
  }
  std::array<double, 2> worst{};
  std::array<bool, 2> failed{};
  std::array<std::thread, 2> threads;
  for (int k = 0; k < 2; ++k)
    threads[k] = std::thread([&, k] {
      try {
        for (int round = 0; round < 20; ++round) {
          CholeskyFactor factor;
          factor.factorize(matrices[k]);
          worst[k] = std::max(worst[k], (factor.solve(rhs) - expected[k]).cwiseAbs().maxCoeff());
        }
      } catch (const std::exception&) {
        failed[k] = true;
      }
    });
  for (std::thread& thread : threads) thread.join();
  for (int k = 0; k < 2; ++k) {
    EXPECT_FALSE(failed[k]) << "matrix " << k;
    EXPECT_LT(worst[k], 1e-12 * expected[k].cwiseAbs().maxCoeff()) << "matrix " << k;
  }
}

// The nested-dissection ordering runs METIS, whose random numbers come from the C library's one
// rand() state: two photos ordered at once drew from each other's sequence, and got another
// ordering (and so other rounding) than alone, now and then (1 of 11 runs of the facade benchmark
// ended with other CG counts). The orderings take turns, so that the factor of a matrix is the
// same, bit for bit, on any thread at any time.
TEST(CholeskyFactor, NestedDissectionGivesTheSameBitsOnTwoThreadsAtOnce) {
  const SparseLower matrix = grid_matrix(60, 0.1);
  const Eigen::VectorXd rhs = Eigen::VectorXd::LinSpaced(matrix.rows(), -1.0, 1.0);
  const auto solve = [&] {
    CholeskyFactor factor(CholeskyFactor::Ordering::kNestedDissection);
    factor.factorize(matrix);
    return factor.solve(rhs);
  };
  const Eigen::VectorXd expected = solve();
  std::array<int, 2> differing{};
  std::array<std::thread, 2> threads;
  for (int k = 0; k < 2; ++k)
    threads[k] = std::thread([&, k] {
      for (int round = 0; round < 40; ++round)
        if (std::memcmp(solve().data(), expected.data(), sizeof(double) * static_cast<std::size_t>(expected.size())) != 0)
          ++differing[k];
    });
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(differing[0], 0);
  EXPECT_EQ(differing[1], 0);
}

TEST(LinearSolverKind, ParsesTheToolsNames) {
  EXPECT_EQ(parse_linear_solver_kind("auto"), LinearSolverKind::kAuto);
  EXPECT_EQ(parse_linear_solver_kind("cholmod"), LinearSolverKind::kCholmod);
  EXPECT_EQ(parse_linear_solver_kind("cg"), LinearSolverKind::kConjugateGradient);
  EXPECT_THROW(parse_linear_solver_kind("pcg"), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::collection::detail
