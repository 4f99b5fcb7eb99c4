#include "intrinsic/core/camera.hpp"

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic {
namespace {

PinholeCamera kinect() { return {640, 480, 525.0f, 525.0f, 319.5f, 239.5f}; }

TEST(PinholeCamera, ProjectInvertsUnproject) {
  const PinholeCamera camera = kinect();
  for (float u : {0.0f, 100.25f, 639.0f})
    for (float v : {0.0f, 240.5f, 479.0f}) {
      const Eigen::Vector3f p = camera.unproject(u, v, 2.5f);
      EXPECT_FLOAT_EQ(p.z(), 2.5f);
      const Eigen::Vector2f back = camera.project(p);
      EXPECT_NEAR(back.x(), u, 1e-4);
      EXPECT_NEAR(back.y(), v, 1e-4);
    }
}

TEST(PinholeCamera, PrincipalPointProjectsTheOpticalAxis) {
  const Eigen::Vector2f pixel = kinect().project({0.0f, 0.0f, 3.0f});
  EXPECT_FLOAT_EQ(pixel.x(), 319.5f);
  EXPECT_FLOAT_EQ(pixel.y(), 239.5f);
}

TEST(PinholeCamera, DownsampledKeepsTheImageCentreAndFieldOfView) {
  const PinholeCamera half = kinect().downsampled();
  EXPECT_EQ(half.width, 320);
  EXPECT_EQ(half.height, 240);
  EXPECT_FLOAT_EQ(half.fx, 262.5f);
  // The centre of a 640-pixel row, 319.5, is the centre of a 320-pixel row, 159.5.
  EXPECT_FLOAT_EQ(half.cx, 159.5f);
  EXPECT_FLOAT_EQ(half.cy, 119.5f);
  // A point seen at a fine pixel edge is seen at the matching coarse pixel edge.
  const Eigen::Vector3f p = kinect().unproject(-0.5f, -0.5f, 1.0f);
  EXPECT_NEAR(half.project(p).x(), -0.5f, 1e-5);
}

TEST(PinholeCamera, ValidateNamesTheBadField) {
  PinholeCamera camera = kinect();
  EXPECT_NO_THROW(camera.validate());
  camera.fy = -1.0f;
  try {
    camera.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("fy"), std::string::npos);
  }
}

TEST(PinholeCamera, ContainsUsesPixelEdges) {
  const PinholeCamera camera = kinect();
  EXPECT_TRUE(camera.contains({-0.49f, 0.0f}));
  EXPECT_FALSE(camera.contains({-0.51f, 0.0f}));
  EXPECT_TRUE(camera.contains({639.49f, 479.49f}));
  EXPECT_FALSE(camera.contains({639.51f, 0.0f}));
}

}  // namespace
}  // namespace intrinsic
