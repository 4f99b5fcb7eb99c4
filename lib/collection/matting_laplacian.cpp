#include "intrinsic/collection/matting_laplacian.hpp"

#include <array>

#include <Eigen/Dense>

#include "grid_stencil.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::collection {

namespace detail {

GridStencil<double> matting_laplacian_stencil(const ImageF& guide, double epsilon) {
  require(guide.channels() == 3, "matting_laplacian: the guide must have 3 channels");
  require(epsilon >= 0.0, "matting_laplacian: epsilon must be >= 0");
  using Stencil = GridStencil<double>;
  const int width = guide.width();
  const int height = guide.height();
  Stencil laplacian(width, height);

  std::array<Eigen::Vector3d, 9> colour;
  std::array<int, 9> index;
  for (int y = 1; y + 1 < height; ++y)
    for (int x = 1; x + 1 < width; ++x) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (int k = 0; k < 9; ++k) {
        const int px = x + k % 3 - 1, py = y + k / 3 - 1;
        index[k] = px + py * width;
        colour[k] = Eigen::Vector3d(guide(px, py, 0), guide(px, py, 1), guide(px, py, 2));
        mean += colour[k];
      }
      mean /= 9.0;
      Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
      for (const Eigen::Vector3d& c : colour) covariance += (c - mean) * (c - mean).transpose();
      covariance /= 9.0;
      const Eigen::Matrix3d inverse = (covariance + (epsilon / 9.0) * Eigen::Matrix3d::Identity()).inverse();
      std::array<Eigen::Vector3d, 9> projected;
      for (int k = 0; k < 9; ++k) projected[k] = inverse * (colour[k] - mean);
      for (int a = 0; a < 9; ++a)
        for (int b = 0; b < 9; ++b) {
          if (index[a] < index[b]) continue;  // lower triangle: row a >= column b
          const double value = (a == b ? 1.0 : 0.0) - (1.0 + (colour[a] - mean).dot(projected[b])) / 9.0;
          const int dy = a / 3 - b / 3, dx = a % 3 - b % 3;
          laplacian.coefficient(Stencil::slot_of(dy, dx), index[b]) += value;
        }
    }
  return laplacian;
}

}  // namespace detail

Eigen::SparseMatrix<double> matting_laplacian(const ImageF& guide, double epsilon) {
  return detail::matting_laplacian_stencil(guide, epsilon).to_sparse_lower();
}

}  // namespace intrinsic::collection
