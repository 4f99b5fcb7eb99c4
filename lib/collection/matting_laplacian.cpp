#include "intrinsic/collection/matting_laplacian.hpp"

#include <array>

#include <Eigen/Dense>

#include "intrinsic/core/error.hpp"

namespace intrinsic::collection {

namespace {

// A pixel's lower-triangle neighbours (larger index) within a 5x5 block: (dy, dx) for dy = 0,
// dx = 0..2, and dy = 1, 2, dx = -2..2. Two pixels of one 3x3 window are always among them.
constexpr int kSlots = 13;
constexpr int slot_of(int dy, int dx) { return dy == 0 ? dx : 3 + (dy - 1) * 5 + (dx + 2); }

}  // namespace

Eigen::SparseMatrix<double> matting_laplacian(const ImageF& guide, double epsilon) {
  require(guide.channels() == 3, "matting_laplacian: the guide must have 3 channels");
  require(epsilon >= 0.0, "matting_laplacian: epsilon must be >= 0");
  const int width = guide.width();
  const int height = guide.height();
  const std::size_t n = guide.pixel_count();
  std::vector<std::array<double, kSlots>> values(n);
  for (auto& v : values) v.fill(0.0);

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
          values[index[b]][slot_of(dy, dx)] += value;
        }
    }

  Eigen::SparseMatrix<double> laplacian(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  laplacian.reserve(Eigen::VectorXi::Constant(static_cast<Eigen::Index>(n), kSlots));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const int column = x + y * width;
      for (int dy = 0; dy <= 2; ++dy)
        for (int dx = dy == 0 ? 0 : -2; dx <= 2; ++dx) {
          if (x + dx < 0 || x + dx >= width || y + dy >= height) continue;
          laplacian.insert(column + dx + dy * width, column) = values[column][slot_of(dy, dx)];
        }
    }
  laplacian.makeCompressed();
  return laplacian;
}

}  // namespace intrinsic::collection
