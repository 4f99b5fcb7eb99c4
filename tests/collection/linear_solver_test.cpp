// The preconditioner's coarse Galerkin matrix against its definition, Πᵀ A Π with Π built
// explicitly (lib/collection internals).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <Eigen/Dense>

#include "grid_stencil.hpp"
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

void expect_galerkin_matches_definition(int width, int height, int spacing) {
  std::mt19937 random(17);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  ImageF guide(width, height, 3);
  for (float& v : guide.values()) v = static_cast<float>(0.5 + 0.5 * uniform(random));
  GridStencil<double> stencil(width, height);
  for (int s = 0; s < GridStencil<double>::kSlots; ++s)
    for (std::int64_t i = 0; i < stencil.pixels(); ++i) stencil.coefficient(s, i) = uniform(random);
  // A few long-range couplings and diagonal entries, as the coherence links give.
  const Eigen::Index n = static_cast<Eigen::Index>(guide.pixel_count());
  std::vector<Eigen::Triplet<double>> triplets;
  std::uniform_int_distribution<Eigen::Index> pixel(0, n - 1);
  for (int k = 0; k < 40; ++k) {
    const Eigen::Index a = pixel(random), b = pixel(random);
    triplets.emplace_back(std::max(a, b), std::min(a, b), uniform(random));
  }
  SparseLower extra(n, n);
  extra.setFromTriplets(triplets.begin(), triplets.end());

  const Eigen::MatrixXd lower = Eigen::MatrixXd(stencil.to_sparse_lower()) + Eigen::MatrixXd(extra);
  const Eigen::MatrixXd a = lower + lower.transpose() - Eigen::MatrixXd(lower.diagonal().asDiagonal());
  const Eigen::MatrixXd p = interpolation(guide, spacing);
  const Eigen::MatrixXd expected = p.transpose() * a * p;
  const Eigen::MatrixXd computed = Eigen::MatrixXd(galerkin_coarse_matrix(stencil, extra, guide, spacing));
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

}  // namespace
}  // namespace intrinsic::collection::detail
