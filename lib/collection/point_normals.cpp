#include "intrinsic/collection/point_normals.hpp"

#include <algorithm>

#include <Eigen/Eigenvalues>
#include <flann/flann.hpp>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::collection {

void NormalOptions::validate() const { require(neighbours >= 3, "NormalOptions.neighbours must be >= 3"); }

std::vector<std::vector<int>> nearest_neighbours(const std::vector<Eigen::Vector3f>& points, int k) {
  require(k >= 1, "nearest_neighbours: k must be >= 1");
  const std::size_t n = points.size();
  std::vector<std::vector<int>> result(n);
  if (n == 0) return result;
  const int count = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(k), n));
  // FLANN reads the points in place (Vector3f is three packed floats).
  flann::Matrix<float> data(const_cast<float*>(points.front().data()), n, 3);
  flann::Index<flann::L2<float>> index(data, flann::KDTreeSingleIndexParams(10));
  index.buildIndex();
  std::vector<int> indices(n * count);
  std::vector<float> distances(n * count);
  flann::Matrix<int> index_matrix(indices.data(), n, count);
  flann::Matrix<float> distance_matrix(distances.data(), n, count);
  flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED);
  params.cores = 1;  // the caller's parallel_for owns the threads; results do not depend on them
  index.knnSearch(data, index_matrix, distance_matrix, count, params);
  for (std::size_t i = 0; i < n; ++i) {
    // Sorted by (distance, index), the point itself first even among duplicates, so the order
    // does not depend on FLANN's tie-breaking.
    std::vector<std::pair<float, int>> row;
    for (int j = 0; j < count; ++j) {
      const int other = indices[i * count + j];
      row.emplace_back(other == static_cast<int>(i) ? -1.0f : distances[i * count + j], other);
    }
    std::sort(row.begin(), row.end());
    for (const auto& entry : row) result[i].push_back(entry.second);
  }
  return result;
}

std::vector<Eigen::Vector3f> estimate_normals(const PhotoCollection& collection, const NormalOptions& options) {
  options.validate();
  const std::vector<std::vector<int>> neighbours = nearest_neighbours(collection.points, options.neighbours);
  std::vector<Eigen::Vector3f> normals(collection.points.size(), Eigen::Vector3f::UnitZ());
  parallel_for(static_cast<std::int64_t>(collection.points.size()), [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t i = first; i < last; ++i) {
      const Eigen::Vector3f& p = collection.points[i];
      Eigen::Vector3f toward_cameras = Eigen::Vector3f::Zero();
      for (const PointObservation& o : collection.observations[i])
        toward_cameras += (collection.photos[o.photo].centre() - p).normalized();
      Eigen::Vector3f normal = toward_cameras;
      if (neighbours[i].size() >= 3) {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (const int j : neighbours[i]) mean += collection.points[j].cast<double>();
        mean /= static_cast<double>(neighbours[i].size());
        Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
        for (const int j : neighbours[i]) {
          const Eigen::Vector3d d = collection.points[j].cast<double>() - mean;
          covariance += d * d.transpose();
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
        normal = eigen.eigenvectors().col(0).cast<float>();  // eigenvalues ascending
        if (normal.dot(toward_cameras) < 0.0f) normal = -normal;
      }
      normals[i] = normal.squaredNorm() > 0.0f ? normal.normalized() : Eigen::Vector3f::UnitZ();
    }
  });
  return normals;
}

}  // namespace intrinsic::collection
