#include "intrinsic/core/pyramid.hpp"

#include <gtest/gtest.h>

#include "intrinsic/core/camera.hpp"

namespace intrinsic {
namespace {

ImageF ramp(int w, int h) {
  ImageF image(w, h, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      image(x, y, 0) = static_cast<float>(x);
      image(x, y, 1) = 2.0f * y + 1.0f;
    }
  return image;
}

TEST(Downsample, BoxAveragesTwoByTwo) {
  const ImageF half = downsample(ramp(6, 4), PyramidFilter::kBox);
  ASSERT_EQ(half.width(), 3);
  ASSERT_EQ(half.height(), 2);
  // Coarse pixel x covers fine pixels 2x and 2x+1: mean x = 2x + 0.5.
  EXPECT_FLOAT_EQ(half(1, 0, 0), 2.5f);
  EXPECT_FLOAT_EQ(half(0, 1, 1), 2.0f * 2.5f + 1.0f);
}

TEST(Downsample, GaussianKeepsALinearRampAlignedInTheInterior) {
  const ImageF half = downsample(ramp(16, 16), PyramidFilter::kGaussian);
  for (int x = 2; x < 6; ++x) EXPECT_NEAR(half(x, 4, 0), 2.0f * x + 0.5f, 1e-5);
}

TEST(Downsample, GaussianPreservesAConstant) {
  ImageF image(9, 7, 1, 0.7f);
  const ImageF half = downsample(image, PyramidFilter::kGaussian);
  for (float v : half.values()) EXPECT_NEAR(v, 0.7f, 1e-6);
}

TEST(Downsample, MatchesTheCameraConvention) {
  // A coarse pixel's centre is the mean of its fine pixel centres, as PinholeCamera::resized has it.
  const PinholeCamera fine{8, 8, 10.0f, 10.0f, 3.5f, 3.5f};
  const ImageF half = downsample(ramp(8, 8), PyramidFilter::kBox);
  const Eigen::Vector3f p = fine.unproject(half(1, 1, 0), 0.0f, 1.0f);
  EXPECT_NEAR(fine.downsampled().project(p).x(), 1.0f, 1e-5);
}

TEST(BuildPyramid, StopsAtMinSide) {
  const auto pyramid = build_pyramid(ImageF(64, 40, 1), 5, PyramidFilter::kBox, 8);
  ASSERT_EQ(pyramid.size(), 3u);  // 64x40, 32x20, 16x10 (8x5 would be below 8)
  EXPECT_EQ(pyramid[2].width(), 16);
  EXPECT_EQ(pyramid[2].height(), 10);
}

TEST(ResizeBilinear, InterpolatesARampExactly) {
  const ImageF image = ramp(8, 8);
  const ImageF big = resize_bilinear(image, 16, 16);
  // Fine x maps to coarse (x + 0.5) / 2 - 0.5.
  for (int x = 1; x < 15; ++x) EXPECT_NEAR(big(x, 5, 0), (x + 0.5f) / 2.0f - 0.5f, 1e-5);
}

TEST(ResizeArea, AveragesCoveredPixels) {
  ImageF image(3, 1, 1);
  image(0, 0) = 0.0f;
  image(1, 0) = 3.0f;
  image(2, 0) = 6.0f;
  const ImageF out = resize_area(image, 2, 1);
  EXPECT_NEAR(out(0, 0), (0.0f + 0.5f * 3.0f) / 1.5f, 1e-6);
  EXPECT_NEAR(out(1, 0), (0.5f * 3.0f + 6.0f) / 1.5f, 1e-6);
  const ImageF same = resize_area(image, 3, 1);
  EXPECT_FLOAT_EQ(same(1, 0), 3.0f);
}

}  // namespace
}  // namespace intrinsic
