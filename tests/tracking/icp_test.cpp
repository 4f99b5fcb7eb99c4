#include "intrinsic/tracking/icp.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "intrinsic/core/parallel.hpp"
#include "room_scene.hpp"

namespace intrinsic::tracking {
namespace {

using test::AnalyticScene;

constexpr double kDegree = 3.14159265358979 / 180.0;

// The exact vertex and normal maps of a view, as a ray-cast of a perfect model would give.
volume::RaycastResult exact_model(const AnalyticScene& scene, const PinholeCamera& camera, const Rigid3f& pose) {
  volume::RaycastResult model;
  scene.render_maps(camera, pose, model.depth, model.vertices, model.normals);
  return model;
}

// A motion of 1.6 degrees and 2.7 cm in the camera frame.
Rigid3f moved(const Rigid3f& pose) {
  return pose * rigid_from_rotation_vector({0.012, -0.018, 0.021}, {0.02, -0.012, 0.013}).cast<float>();
}

// Pixels whose exact normal is shared by every pixel within `radius`: away from creases and
// silhouettes, where the tracker's quarter-resolution normals (which see 8 pixels around) blend
// two surfaces and may reject a correct pair.
std::vector<bool> interior_pixels(const ImageF& normals, int radius = 8) {
  std::vector<bool> out(normals.pixel_count(), false);
  for (int y = radius; y + radius < normals.height(); ++y)
    for (int x = radius; x + radius < normals.width(); ++x) {
      const Eigen::Map<const Eigen::Vector3f> n(normals.pixel(x, y));
      bool same = n.squaredNorm() > 0.5f;
      for (int dy = -radius; dy <= radius && same; ++dy)
        for (int dx = -radius; dx <= radius && same; ++dx)
          same = n.dot(Eigen::Map<const Eigen::Vector3f>(normals.pixel(x + dx, y + dy))) > 0.999f;
      out[static_cast<std::size_t>(y) * normals.width() + x] = same;
    }
  return out;
}

void expect_close(const Rigid3f& estimate, const Rigid3f& truth, double metres, double degrees) {
  const Rigid3d error = truth.cast<double>().inverse() * estimate.cast<double>();
  EXPECT_LT(translation_norm(error), metres);
  EXPECT_LT(rotation_angle(error), degrees * kDegree);
}

class IcpTest : public ::testing::Test {
 protected:
  AnalyticScene scene = test_scene::room();
  PinholeCamera camera = test::small_camera();
  Rigid3f model_pose = test_scene::first_pose();
  volume::RaycastResult model = exact_model(scene, camera, model_pose);
};

TEST_F(IcpTest, RecoversAKnownRigidMotion) {
  const Rigid3f truth = moved(model_pose);
  const IcpSummary summary = track_icp(scene.render_depth(camera, truth), camera, model, camera, model_pose, model_pose);
  ASSERT_TRUE(summary.ok()) << summary.brief();
  EXPECT_TRUE(summary.message.empty()) << summary.message;
  expect_close(summary.world_from_camera, truth, 1e-3, 0.1);
  // The others: pixels the motion brings outside the model view, and pixels next to edges,
  // which have no quarter-resolution normal to compare.
  EXPECT_GT(summary.inlier_ratio, 0.8f);
  EXPECT_LT(summary.rms_residual, 1e-3f);
  EXPECT_GT(summary.iterations, 3);
  EXPECT_EQ(summary.valid_pixels, summary.inliers + summary.outliers + summary.unmatched);
  // Without foreground nothing is rejected away from creases and silhouettes.
  ImageF depth, vertices, normals;
  scene.render_maps(camera, truth, depth, vertices, normals);
  const std::vector<bool> interior = interior_pixels(normals);
  std::int64_t count = 0, foreground = 0;
  for (std::size_t i = 0; i < interior.size(); ++i) {
    if (!interior[i]) continue;
    ++count;
    foreground += summary.outlier_mask.data()[i] == kForeground;
  }
  ASSERT_GT(count, 20000);
  EXPECT_EQ(foreground, 0);
}

TEST_F(IcpTest, MasksForegroundAsOutliersAndStillTracks) {
  const Rigid3f truth = moved(model_pose);
  // A hand-sized ball 45 cm in front of the camera, absent from the model.
  AnalyticScene with_hand = scene;
  with_hand.add_sphere(truth * Eigen::Vector3f(0.08f, 0.03f, 0.45f), 0.09f);
  ImageF depth, vertices, normals;
  with_hand.render_maps(camera, truth, depth, vertices, normals);
  const ImageF background = scene.render_depth(camera, truth);
  const IcpSummary summary = track_icp(depth, camera, model, camera, model_pose, model_pose);
  ASSERT_TRUE(summary.ok()) << summary.brief();
  expect_close(summary.world_from_camera, truth, 1e-3, 0.1);
  const std::vector<bool> interior = interior_pixels(normals);
  std::int64_t hand = 0, hand_masked = 0, rest = 0, rest_masked = 0;
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      const bool masked = summary.outlier_mask(x, y) == kForeground;
      if (depth(x, y) < background(x, y) - 0.01f) {
        ++hand;
        hand_masked += masked;  // the whole hand, its rim included
      } else if (interior[static_cast<std::size_t>(y) * camera.width + x]) {
        ++rest;
        rest_masked += masked;
      }
    }
  ASSERT_GT(hand, 2000);
  EXPECT_EQ(hand_masked, hand);
  ASSERT_GT(rest, 20000);
  EXPECT_EQ(rest_masked, 0);
}

TEST_F(IcpTest, LossIsDetectedAndThePoseKept) {
  // A wall 40 cm in front of the camera: nothing like the model.
  AnalyticScene wall;
  wall.add_plane(model_pose.linear().col(2), model_pose.linear().col(2).dot(model_pose * Eigen::Vector3f(0, 0, 0.4f)));
  const IcpSummary summary = track_icp(wall.render_depth(camera, model_pose), camera, model, camera, model_pose, model_pose);
  EXPECT_EQ(summary.status, TrackingStatus::kTooFewInliers) << summary.brief();
  EXPECT_TRUE(summary.world_from_camera.isApprox(model_pose));
  EXPECT_NE(summary.brief().find("too few inliers"), std::string::npos);
  EXPECT_NE(summary.message.find("below min_inliers 1000"), std::string::npos) << summary.message;
}

TEST_F(IcpTest, LargeJumpIsDetectedAndThePoseKept) {
  IcpOptions options;
  options.max_translation = 0.01f;  // the true motion is 2.7 cm
  const IcpSummary summary =
      track_icp(scene.render_depth(camera, moved(model_pose)), camera, model, camera, model_pose, model_pose, options);
  EXPECT_EQ(summary.status, TrackingStatus::kLargeJump) << summary.brief();
  EXPECT_TRUE(summary.world_from_camera.isApprox(model_pose));
  EXPECT_NE(summary.message.find("limits 0.010 m"), std::string::npos) << summary.message;
}

TEST_F(IcpTest, SameEstimateForAnyThreadCount) {
  const ImageF depth = scene.render_depth(camera, moved(model_pose));
  auto run = [&](int threads) {
    ScopedThreadCount scoped(threads);
    return track_icp(depth, camera, model, camera, model_pose, model_pose);
  };
  const IcpSummary one = run(1), two = run(2);
  EXPECT_EQ(one.world_from_camera.matrix(), two.world_from_camera.matrix());
  EXPECT_EQ(one.inliers, two.inliers);
}

TEST(IcpOptions, ValidateNamesTheField) {
  IcpOptions options;
  options.max_normal_angle_deg = -1.0f;
  try {
    options.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_normal_angle_deg"), std::string::npos);
  }
  options = {};
  options.iterations.clear();
  EXPECT_THROW(options.validate(), InvalidArgument);
  EXPECT_EQ(IcpOptions{}.max_distance, 0.15f);
  EXPECT_EQ(IcpOptions{}.max_normal_angle_deg, 14.0f);
}

}  // namespace
}  // namespace intrinsic::tracking
