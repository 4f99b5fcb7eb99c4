#include "intrinsic/tracking/reconstruction.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "room_scene.hpp"

namespace intrinsic::tracking {
namespace {

constexpr double kDegree = 3.14159265358979 / 180.0;

// Frame k of a slow pan and dolly: 1 cm and 0.6 degrees a frame.
Rigid3f trajectory(int k) {
  const float s = static_cast<float>(k);
  return test_scene::first_pose() *
         rigid_from_rotation_vector({0.002 * s, 0.01 * s, 0.003 * s}, {0.008 * s, -0.003 * s, 0.005 * s}).cast<float>();
}

double translation_error(const Rigid3f& a, const Rigid3f& b) {
  return translation_norm(a.cast<double>().inverse() * b.cast<double>());
}
double rotation_error(const Rigid3f& a, const Rigid3f& b) { return rotation_angle(a.cast<double>().inverse() * b.cast<double>()); }

class ReconstructionTest : public ::testing::Test {
 protected:
  test::AnalyticScene scene = test_scene::room();
  PinholeCamera camera = test::small_camera();
  ImageF depth(int k) const { return scene.render_depth(camera, trajectory(k)); }
};

TEST_F(ReconstructionTest, TracksFrameToModel) {
  Reconstruction reconstruction(camera, {}, trajectory(0));
  for (int k = 0; k < 6; ++k) {
    const FrameResult result = reconstruction.add_frame(depth(k));
    EXPECT_EQ(result.tracked, k > 0);
    ASSERT_FALSE(result.lost()) << "frame " << k << ": " << result.brief();
    EXPECT_TRUE(result.integrated);
    EXPECT_GT(result.integration.updated_voxels, 0);
    if (k > 0) {
      EXPECT_GT(result.raycast_seconds, 0.0);
    }
    EXPECT_LT(translation_error(result.world_from_camera, trajectory(k)), 1e-3) << "frame " << k;
    EXPECT_LT(rotation_error(result.world_from_camera, trajectory(k)), 0.1 * kDegree) << "frame " << k;
  }
  EXPECT_EQ(reconstruction.frames(), 6);
  EXPECT_EQ(reconstruction.lost_frames(), 0);
}

TEST_F(ReconstructionTest, LostFrameIsNotFusedAndDoesNotMoveThePose) {
  Reconstruction reconstruction(camera, {}, trajectory(0));
  reconstruction.add_frame(depth(0));
  reconstruction.add_frame(depth(1));
  const std::int64_t blocks = reconstruction.volume().block_count();
  const Rigid3f before = reconstruction.current_pose();
  // Something held right in front of the lens.
  test::AnalyticScene cover;
  cover.add_sphere(trajectory(2) * Eigen::Vector3f(0.0f, 0.0f, 0.5f), 0.45f);
  const FrameResult lost = reconstruction.add_frame(cover.render_depth(camera, trajectory(2)));
  EXPECT_TRUE(lost.lost()) << lost.brief();
  EXPECT_FALSE(lost.integrated);
  EXPECT_NE(lost.brief().find("tracking lost"), std::string::npos);
  EXPECT_EQ(reconstruction.volume().block_count(), blocks);
  EXPECT_TRUE(reconstruction.current_pose().isApprox(before));
  EXPECT_EQ(reconstruction.lost_frames(), 1);
  // The next frame is tracked from the last good pose against the same model.
  const FrameResult next = reconstruction.add_frame(depth(3));
  ASSERT_FALSE(next.lost()) << next.brief();
  EXPECT_EQ(next.raycast_seconds, 0.0);
  EXPECT_LT(translation_error(next.world_from_camera, trajectory(3)), 1e-3);
}

TEST_F(ReconstructionTest, GivenPosesAreUsedAsTheyAre) {
  Reconstruction reconstruction(camera);
  for (int k = 0; k < 3; ++k) {
    const FrameResult result = reconstruction.add_frame(depth(k), trajectory(k));
    EXPECT_FALSE(result.tracked);
    EXPECT_TRUE(result.integrated);
    EXPECT_TRUE(result.world_from_camera.isApprox(trajectory(k)));
    EXPECT_EQ(result.raycast_seconds, 0.0);
  }
  EXPECT_TRUE(reconstruction.current_pose().isApprox(trajectory(2)));
}

TEST_F(ReconstructionTest, TrackAndIntegrateSeparately) {
  Reconstruction reconstruction(camera, {}, trajectory(0));
  const FrameResult first = reconstruction.track(depth(0));
  EXPECT_FALSE(first.tracked);
  reconstruction.integrate(depth(0), first.world_from_camera);
  const FrameResult second = reconstruction.track(depth(1));
  ASSERT_TRUE(second.tracked);
  ASSERT_TRUE(second.icp.ok()) << second.brief();
  EXPECT_FALSE(second.integrated);
  EXPECT_LT(translation_error(second.world_from_camera, trajectory(1)), 1e-3);
}

}  // namespace
}  // namespace intrinsic::tracking
