#include "intrinsic/collection/pair_sampling.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <random>

#include "intrinsic/core/error.hpp"

namespace intrinsic::collection {
namespace {

// Points on two planes (a floor and a wall), normals exact.
struct Cloud {
  std::vector<Eigen::Vector3f> positions, normals;
  std::vector<int> all;
};

Cloud make_cloud(int per_plane) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 10.0f);
  Cloud cloud;
  for (int i = 0; i < per_plane; ++i) {
    cloud.positions.emplace_back(u(rng), u(rng), 0.0f);
    cloud.normals.emplace_back(0.0f, 0.0f, 1.0f);
    cloud.positions.emplace_back(u(rng), 0.0f, u(rng));
    cloud.normals.emplace_back(0.0f, -1.0f, 0.0f);
  }
  cloud.all.resize(cloud.positions.size());
  std::iota(cloud.all.begin(), cloud.all.end(), 0);
  return cloud;
}

TEST(KernelDensity, MatchesTheExactGaussianEstimate) {
  std::mt19937 rng(1);
  std::normal_distribution<double> normal(2.0, 0.5);
  std::vector<double> samples(2000);
  for (double& s : samples) s = normal(rng);
  const KernelDensity density(samples, 256);
  const double h = density.bandwidth();
  for (const double x : {1.0, 1.7, 2.0, 2.6, 3.1}) {
    double exact = 0.0;
    for (const double s : samples) exact += std::exp(-0.5 * (x - s) * (x - s) / (h * h));
    exact /= samples.size() * h * std::sqrt(2.0 * std::numbers::pi);
    EXPECT_NEAR(density(x), exact, 0.02 * exact) << x;
  }
  // Silverman's rule on the standard deviation.
  EXPECT_NEAR(h, 0.5 * std::pow(4.0 / (3.0 * 2000), 0.2), 0.05 * h);
}

TEST(PairSampling, IsDeterministicForASeedAndDistinctSorted) {
  const Cloud cloud = make_cloud(1500);
  PairSamplingOptions options;
  const PairSamplingResult a = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all, options);
  const PairSamplingResult b = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all, options);
  EXPECT_EQ(a.pairs, b.pairs);
  options.seed = 99;
  const PairSamplingResult c = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all, options);
  EXPECT_NE(a.pairs, c.pairs);
  for (std::size_t i = 0; i < a.pairs.size(); ++i) {
    EXPECT_LT(a.pairs[i].p, a.pairs[i].q);
    if (i > 0) {
      EXPECT_TRUE(a.pairs[i - 1].p < a.pairs[i].p || (a.pairs[i - 1].p == a.pairs[i].p && a.pairs[i - 1].q < a.pairs[i].q));
    }
  }
  // About 30 draws per point, some repeated.
  EXPECT_GT(a.pairs.size(), cloud.all.size() * 10);
  EXPECT_LE(a.pairs.size(), cloud.all.size() * 30);
}

TEST(PairSampling, GridHasAboutTheTargetNumberOfCells) {
  const Cloud cloud = make_cloud(3000);
  const PairSamplingResult result = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all);
  EXPECT_GT(result.grid_cells, 700);
  EXPECT_LE(result.grid_cells, 1000);
  EXPECT_NEAR(result.scene_extent, std::sqrt(3.0) * 9.8, 0.3);
}

TEST(PairSampling, FavoursNearPairsButKeepsSomeFarOnes) {
  const Cloud cloud = make_cloud(1500);
  const PairSamplingResult result = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all);
  std::size_t near = 0, far = 0;
  const double sigma = 0.2 * result.scene_extent;
  for (const PointPair& pair : result.pairs) {
    const double d = (cloud.positions[pair.p] - cloud.positions[pair.q]).norm();
    if (d < sigma) ++near;
    if (d > 2.0 * sigma) ++far;
  }
  const double n = static_cast<double>(result.pairs.size());
  // d_3D is half-normal with σ_3D once the density of distances is divided out: ~68% below σ,
  // ~5% beyond 2σ (cell quantisation and the cloud's edges shift this somewhat).
  EXPECT_GT(near / n, 0.5);
  EXPECT_GT(far / n, 0.005);
  EXPECT_LT(far / n, 0.15);
}

TEST(PairSampling, WithinACellPrefersPartnersWithTheSameNormal) {
  // One plane whose points alternate between two normals 90 degrees apart, so every cell holds
  // both kinds equally: d_n = 1 = 3.3 σ_n makes a cross-normal partner ~300 times less likely.
  // Few cells, so that each holds dozens of points (as the paper's ~200 per cell).
  Cloud cloud = make_cloud(1500);
  for (std::size_t i = 0; i < cloud.positions.size(); ++i) {
    cloud.positions[i].z() = 0.0f;
    cloud.positions[i].y() = static_cast<float>((i * 7919) % 1000) / 100.0f;
    cloud.normals[i] = i % 2 ? Eigen::Vector3f(0.0f, 0.0f, 1.0f) : Eigen::Vector3f(1.0f, 0.0f, 0.0f);
  }
  PairSamplingOptions options;
  options.target_cells = 50;
  const PairSamplingResult result = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all, options);
  std::size_t same = 0;
  for (const PointPair& pair : result.pairs)
    if (cloud.normals[pair.p].dot(cloud.normals[pair.q]) > 0.5f) ++same;
  EXPECT_GT(static_cast<double>(same) / static_cast<double>(result.pairs.size()), 0.97);
}

TEST(PairSampling, CapsTheNumberOfPairs) {
  const Cloud cloud = make_cloud(1000);
  PairSamplingOptions options;
  options.max_pairs = 5000;
  const PairSamplingResult result = sample_candidate_pairs(cloud.positions, cloud.normals, cloud.all, options);
  EXPECT_LE(result.pairs.size(), 5000u);
  EXPECT_GT(result.pairs.size(), 4000u);
}

TEST(PairSampling, RejectsBadOptions) {
  PairSamplingOptions options;
  options.sigma_normal = 0.0;
  EXPECT_THROW(options.validate(), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::collection
