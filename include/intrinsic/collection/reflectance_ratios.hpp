#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "intrinsic/collection/pair_sampling.hpp"
#include "intrinsic/collection/photo_collection.hpp"

namespace intrinsic::collection {

// Reflectance ratios of candidate pairs and the photometric test (Laffont et al. 2012, Sec. 4.1
// eq. 3, 4 and Sec. 4.2 eq. 6).
struct RatioOptions {
  double max_log_deviation = 0.15;  // eq. 6: an observation is far when a channel deviates more
  double min_inlier_fraction = 0.5;  // reliable: at least this fraction of observations is near
  int min_observations = 5;          // reliable: seen together in at least this many photos
  // An observation where a channel of either point is below this (linear) is not used: dark,
  // noisy pixels have no reliable ratio.
  float min_radiance = 1e-3f;

  void validate() const;  // throws InvalidArgument naming the bad field
};

struct PairRatio {
  int p = 0;
  int q = 0;
  // log(R(q)/R(p)) per channel: the median over the photos that see both of log(I(q)/I(p))
  // (eq. 3), plus log(α(p)/α(q)) with the ambient-occlusion correction (eq. 4).
  Eigen::Vector3f log_ratio = Eigen::Vector3f::Zero();
  int observations = 0;
  // Of the observations, the share within max_log_deviation of the median (eq. 6); it weights
  // the pair in the illumination solve (IlluminationOptions::pair_inlier_exponent), so a ratio
  // given by hand counts as fully consistent unless said otherwise.
  float inlier_fraction = 1.0f;
};

struct RatioResult {
  std::vector<PairRatio> reliable;
  std::size_t rejected_too_few = 0;  // fewer than min_observations usable photos
  std::size_t rejected_spread = 0;   // fewer than min_inlier_fraction near the median
};

// `ambient_occlusion`: α per point (empty: no correction).
RatioResult estimate_reflectance_ratios(const PhotoCollection& collection, std::span<const PointPair> pairs,
                                        std::span<const float> ambient_occlusion = {},
                                        const RatioOptions& options = {});

}  // namespace intrinsic::collection
