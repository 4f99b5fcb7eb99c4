#pragma once

#include <vector>

#include <Eigen/Core>

#include "intrinsic/collection/photo_collection.hpp"

namespace intrinsic::collection {

struct NormalOptions {
  int neighbours = 16;  // k of the k-nearest-neighbour PCA (the point itself included)

  void validate() const;  // throws InvalidArgument naming the bad field
};

// Normals by PCA over each point's k nearest neighbours (Hoppe et al. 1992; FLANN k-d tree,
// exact search): the eigenvector of the smallest eigenvalue of the neighbourhood covariance,
// oriented toward the cameras that see the point (the sum of the directions to their centres).
// A point with fewer than 3 neighbours gets the mean direction to its cameras.
std::vector<Eigen::Vector3f> estimate_normals(const PhotoCollection& collection, const NormalOptions& options = {});

// The k nearest neighbours (exact, FLANN k-d tree) of every point among `points`, itself
// first; fewer when there are fewer points. Used by the normals and the ambient-occlusion proxy.
std::vector<std::vector<int>> nearest_neighbours(const std::vector<Eigen::Vector3f>& points, int k);

}  // namespace intrinsic::collection
