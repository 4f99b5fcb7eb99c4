#include "intrinsic/core/pose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace intrinsic {
namespace {

TEST(TumPose, RoundTripsThroughRigid) {
  // A line of the rendered room's groundtruth.txt (tx ty tz qx qy qz qw).
  TumPose line;
  line.translation = {-0.940410380, -1.901622983, 1.444623041};
  line.rotation = Eigen::Quaterniond(0.607961237, -0.768190205, 0.164618269, -0.114751071);
  const Rigid3d world_from_camera = to_rigid(line);
  const TumPose back = to_tum(0.0, world_from_camera);
  EXPECT_TRUE(back.translation.isApprox(line.translation, 1e-12));
  EXPECT_NEAR(std::abs(back.rotation.dot(line.rotation.normalized())), 1.0, 1e-12);
  EXPECT_GE(back.rotation.w(), 0.0);
}

TEST(TumPose, QuaternionSignIsCanonical) {
  Rigid3d pose = Rigid3d::Identity();
  pose.linear() = Eigen::AngleAxisd(3.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_GE(to_tum(0.0, pose).rotation.w(), 0.0);
}

TEST(Interpolate, EndpointsAndMidpoint) {
  const Rigid3d a = Rigid3d::Identity();
  const Rigid3d b = rigid_from_rotation_vector({0.0, 0.0, 0.4}, {1.0, 2.0, 3.0});
  EXPECT_TRUE(interpolate(a, b, 0.0).isApprox(a, 1e-12));
  EXPECT_TRUE(interpolate(a, b, 1.0).isApprox(b, 1e-12));
  const Rigid3d mid = interpolate(a, b, 0.5);
  EXPECT_NEAR(rotation_angle(mid), 0.2, 1e-12);
  EXPECT_TRUE(mid.translation().isApprox(Eigen::Vector3d(0.5, 1.0, 1.5)));
}

TEST(RotationAngle, OfAxisAngle) {
  const Rigid3d r = rigid_from_rotation_vector({0.3, -0.4, 0.0}, {0.0, 0.0, 0.0});
  EXPECT_NEAR(rotation_angle(r), 0.5, 1e-12);
  EXPECT_NEAR(rotation_angle(Rigid3d::Identity()), 0.0, 1e-12);
  EXPECT_NEAR(translation_norm(rigid_from_rotation_vector({}, {3.0, 4.0, 0.0})), 5.0, 1e-12);
}

}  // namespace
}  // namespace intrinsic
