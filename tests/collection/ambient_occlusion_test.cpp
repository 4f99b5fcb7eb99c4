#include "intrinsic/collection/ambient_occlusion.hpp"

#include <gtest/gtest.h>

namespace intrinsic::collection {
namespace {

// A floor grid, optionally with four walls around its middle (an open-top box).
void add_floor(std::vector<Eigen::Vector3f>& p, std::vector<Eigen::Vector3f>& n) {
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      p.emplace_back(0.1f * i, 0.1f * j, 0.0f);
      n.emplace_back(0.0f, 0.0f, 1.0f);
    }
}

void add_walls(std::vector<Eigen::Vector3f>& p, std::vector<Eigen::Vector3f>& n) {
  for (int i = -5; i <= 5; ++i)
    for (int k = 1; k <= 10; ++k) {
      const float a = 0.1f * i, z = 0.1f * k;
      p.emplace_back(a, -0.5f, z);
      n.emplace_back(0.0f, 1.0f, 0.0f);
      p.emplace_back(a, 0.5f, z);
      n.emplace_back(0.0f, -1.0f, 0.0f);
      p.emplace_back(-0.5f, a, z);
      n.emplace_back(1.0f, 0.0f, 0.0f);
      p.emplace_back(0.5f, a, z);
      n.emplace_back(-1.0f, 0.0f, 0.0f);
    }
}

TEST(AmbientOcclusion, AnOpenPlaneIsUnoccludedAndAWalledPitIsDarker) {
  std::vector<Eigen::Vector3f> p, n;
  add_floor(p, n);
  const std::size_t centre = 20 * 41 + 20;
  const std::vector<float> open = ambient_occlusion(p, n);
  EXPECT_GT(open[centre], 0.97f);

  add_walls(p, n);
  const std::vector<float> pit = ambient_occlusion(p, n);
  // At the bottom of a 1 x 1 x 1 box open at the top, the cosine-weighted fraction of the sky
  // seen through the opening is 1/3 for a unit cube (the view factor of the top face).
  EXPECT_NEAR(pit[centre], 0.33f, 0.08f);
  // Far from the box the floor is open again.
  EXPECT_GT(pit[0], 0.9f);
}

TEST(AmbientOcclusion, IsDeterministic) {
  std::vector<Eigen::Vector3f> p, n;
  add_floor(p, n);
  add_walls(p, n);
  EXPECT_EQ(ambient_occlusion(p, n), ambient_occlusion(p, n));
}

}  // namespace
}  // namespace intrinsic::collection
