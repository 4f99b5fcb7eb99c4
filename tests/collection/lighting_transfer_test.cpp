#include "intrinsic/collection/lighting_transfer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "collection/scene_fixture.hpp"

namespace intrinsic::collection {
namespace {

TEST(LightingTransfer, RelightsATargetWithTheSourceIllumination) {
  // Away from the box and its shadow the ground has one illumination per photo (sun and ambient
  // on a plane), so the source's true illumination carried over the points there and multiplied
  // with the target's true reflectance must show the target as the source's lighting would.
  const auto rendered = test::render_collection({.photos = 4, .width = 48, .height = 36, .focal = 40.0f});
  const PhotoCollection collection = rendered.collection({0, 2});
  std::vector<int> points;
  for (std::size_t i = 0; i < collection.points.size(); ++i)
    if (collection.points[i].head<2>().norm() > 2.2f) points.push_back(static_cast<int>(i));
  ASSERT_GT(points.size(), 20u);
  const TransferResult result =
      transfer_lighting(collection, 0, rendered.true_illumination[0], 2, rendered.true_albedo[2], points);
  EXPECT_GT(result.shared_points, 20u);
  // Compare on target pixels whose ground point lies far from the box.
  const CollectionPhoto& target = collection.photos[2];
  const Eigen::Vector3d expected = rendered.suns[0].ambient +
                                   std::max(0.0, rendered.suns[0].direction.z()) * rendered.suns[0].colour;
  int compared = 0;
  for (int y = 0; y < target.camera.height; ++y)
    for (int x = 0; x < target.camera.width; ++x) {
      const Eigen::Vector3d ray = target.world_from_camera.linear() * target.camera.ray(x, y).cast<double>();
      const Eigen::Vector3d origin = target.world_from_camera.translation();
      if (ray.z() >= 0.0) continue;
      const Eigen::Vector3d ground = origin - origin.z() / ray.z() * ray;
      if (ground.head<2>().norm() < 2.8) continue;
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(result.illumination(x, y, c), expected[c], 0.01 * expected[c]) << x << "," << y;
        EXPECT_NEAR(result.relit(x, y, c), rendered.true_albedo[2](x, y, c) * expected[c], 0.01 * expected[c]);
      }
      ++compared;
    }
  EXPECT_GT(compared, 200);
  EXPECT_EQ(result.termination.type, TerminationType::kConvergence);
}

TEST(LightingTransfer, AnIterationLimitKeepsTheLastIterateAndSaysSo) {
  const auto rendered = test::render_collection({.photos = 3, .width = 48, .height = 36, .focal = 40.0f});
  const PhotoCollection collection = rendered.collection({0, 2});
  TransferOptions options;
  options.linear_solver.kind = LinearSolverKind::kConjugateGradient;
  options.linear_solver.cg_max_iterations = 1;
  options.linear_solver.cg_tolerance = 1e-12;
  const TransferResult result =
      transfer_lighting(collection, 0, rendered.true_illumination[0], 2, rendered.true_albedo[2], {}, options);
  EXPECT_EQ(result.termination.type, TerminationType::kNoConvergence);
  EXPECT_NE(result.termination.message.find("reached the iteration limit (1)"), std::string::npos) << result.termination.message;
  ASSERT_EQ(result.illumination.pixel_count(), collection.photos[2].radiance.pixel_count());
  for (const float v : result.illumination.values()) ASSERT_TRUE(std::isfinite(v));
}

TEST(LightingTransfer, PhotosWithoutSharedPointsAreAnError) {
  const auto rendered = test::render_collection({.photos = 3, .width = 32, .height = 24, .focal = 27.0f});
  const PhotoCollection collection = rendered.collection({0, 1});
  std::vector<int> unshared;
  for (std::size_t i = 0; i < collection.points.size(); ++i) {
    bool in_0 = false, in_1 = false;
    for (const PointObservation& o : collection.observations[i]) {
      in_0 = in_0 || o.photo == 0;
      in_1 = in_1 || o.photo == 1;
    }
    if (!(in_0 && in_1)) unshared.push_back(static_cast<int>(i));
  }
  ASSERT_FALSE(unshared.empty());
  EXPECT_THROW(transfer_lighting(collection, 0, rendered.true_illumination[0], 1, rendered.true_albedo[1], unshared),
               InvalidArgument);
  EXPECT_THROW(transfer_lighting(collection, 0, ImageF(3, 3, 3), 1, rendered.true_albedo[1]), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::collection
