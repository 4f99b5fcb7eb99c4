#include "intrinsic/collection/matting_laplacian.hpp"

#include <gtest/gtest.h>

#include <random>

#include <Eigen/Dense>

namespace intrinsic::collection {
namespace {

ImageF random_image(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  ImageF image(width, height, 3);
  for (float& v : image.values()) v = u(rng);
  return image;
}

// Σ_w min_{a,b} Σ_{y∈w} (s(y) − aᵀI(y) − b)² + ε|a|², each window solved on its own.
double windowed_energy(const ImageF& guide, const Eigen::VectorXd& s, double epsilon) {
  double total = 0.0;
  for (int y = 1; y + 1 < guide.height(); ++y)
    for (int x = 1; x + 1 < guide.width(); ++x) {
      Eigen::MatrixXd design(12, 4);
      Eigen::VectorXd target(12);
      for (int k = 0; k < 9; ++k) {
        const int px = x + k % 3 - 1, py = y + k / 3 - 1;
        design.row(k) << guide(px, py, 0), guide(px, py, 1), guide(px, py, 2), 1.0;
        target[k] = s[px + py * guide.width()];
      }
      // The ε|a|² regulariser as three extra rows.
      design.bottomRows(3).setZero();
      design.bottomLeftCorner(3, 3) = std::sqrt(epsilon) * Eigen::Matrix3d::Identity();
      target.tail(3).setZero();
      const Eigen::VectorXd ab = design.colPivHouseholderQr().solve(target);
      total += (design * ab - target).squaredNorm();
    }
  return total;
}

TEST(MattingLaplacian, QuadraticFormEqualsTheWindowedAffineFitEnergy) {
  const ImageF guide = random_image(7, 6, 1);
  const double epsilon = 1e-2;
  const Eigen::SparseMatrix<double> lower = matting_laplacian(guide, epsilon);
  std::mt19937 rng(2);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::VectorXd s(lower.rows());
    for (Eigen::Index i = 0; i < s.size(); ++i) s[i] = normal(rng);
    const Eigen::VectorXd ls = lower.selfadjointView<Eigen::Lower>() * s;
    EXPECT_NEAR(s.dot(ls), windowed_energy(guide, s, epsilon), 1e-9 * s.squaredNorm());
  }
}

TEST(MattingLaplacian, AnnihilatesConstantsAndIsLowerTriangular) {
  const ImageF guide = random_image(9, 5, 3);
  const Eigen::SparseMatrix<double> lower = matting_laplacian(guide, 1e-6);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(lower.rows());
  const Eigen::VectorXd l1 = lower.selfadjointView<Eigen::Lower>() * ones;
  EXPECT_LT(l1.cwiseAbs().maxCoeff(), 1e-9);
  for (int col = 0; col < lower.outerSize(); ++col)
    for (Eigen::SparseMatrix<double>::InnerIterator it(lower, col); it; ++it) EXPECT_GE(it.row(), it.col());
}

TEST(MattingLaplacian, AffineFunctionsOfTheGuideCostOnlyTheRegulariser) {
  // s = aᵀI + b everywhere: each window's fit is exact, leaving ε|a|² per window at most.
  const ImageF guide = random_image(8, 8, 4);
  const Eigen::SparseMatrix<double> lower = matting_laplacian(guide, 1e-8);
  Eigen::VectorXd s(lower.rows());
  for (int i = 0; i < s.size(); ++i)
    s[i] = 0.3 * guide.data()[3 * i] - 0.7 * guide.data()[3 * i + 1] + 0.2 * guide.data()[3 * i + 2] + 0.5;
  const double energy = s.dot(lower.selfadjointView<Eigen::Lower>() * s);
  EXPECT_LT(energy, 36 * 1e-8 * (0.09 + 0.49 + 0.04) * 1.01);
}

}  // namespace
}  // namespace intrinsic::collection
