// The albedo normalisation's percentile (lib/solver internals), shared by the solver and the
// baselines.
#include "albedo_normalisation.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace intrinsic::solver::detail {
namespace {

TEST(AlbedoNormalisation, TakesTheValueOfRankFloorPercentileTimesNMinusOne) {
  std::vector<float> max_log = {0.7f, -0.3f, 1.0f, 0.0f, 0.5f, 0.1f, 0.9f, 0.2f, 0.8f, 0.4f, 0.6f};
  EXPECT_EQ(albedo_percentile_log(max_log, 0.99f), 0.9f);  // rank floor(0.99f · 10) = 9 of 11
  EXPECT_EQ(albedo_percentile_log(max_log, 1.0f), 1.0f);
  EXPECT_EQ(albedo_percentile_log(max_log, 0.5f), 0.5f);  // rank 5
  std::vector<float> one = {-2.0f};
  EXPECT_EQ(albedo_percentile_log(one, 0.99f), -2.0f);
}

}  // namespace
}  // namespace intrinsic::solver::detail
