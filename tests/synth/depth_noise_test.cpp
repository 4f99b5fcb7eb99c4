#include "intrinsic/synth/depth_noise.hpp"

#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::synth {
namespace {

const PinholeCamera kCamera{320, 240, 262.5f, 262.5f, 159.5f, 119.5f};

// A slanted plane: depth from 1.5 m (left) to 2.5 m (right), no jumps.
ImageF ramp() {
  ImageF depth(kCamera.width, kCamera.height, 1);
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x) depth(x, y) = 1.5f + static_cast<float>(x) / static_cast<float>(depth.width());
  return depth;
}

double sigma(const DepthNoiseOptions& o, double z) { return o.sigma_a + o.sigma_b * (z - o.sigma_z0) * (z - o.sigma_z0); }

TEST(DepthNoise, ValuesAreDisparityLevelsNearTheTruth) {
  const DepthNoiseOptions options;
  const ImageF clean = ramp();
  const ImageF noisy = add_depth_noise(clean, kCamera, options, 1, 0);
  const double fb = kCamera.fx * options.baseline;
  double sum = 0.0;
  int valid = 0;
  for (std::size_t i = 0; i < clean.pixel_count(); ++i) {
    const double z = clean.data()[i], n = noisy.data()[i];
    if (n == 0.0) continue;
    ++valid;
    // fx b / z is a whole number of 1/8 px steps.
    const double steps = fb / n * options.subpixel;
    EXPECT_NEAR(steps, std::round(steps), 1e-3 * steps);
    // Within 5 sigma plus one quantisation step (z^2 / (8 fx b)).
    EXPECT_LT(std::abs(n - z), 5.0 * sigma(options, z) + z * z / (options.subpixel * fb));
    sum += n - z;
  }
  // Unbiased over many levels; almost every pixel valid (0.2% dropout plus a few small holes).
  EXPECT_LT(std::abs(sum / valid), 1e-3);
  EXPECT_GT(valid, static_cast<int>(0.95 * clean.pixel_count()));
  EXPECT_LT(valid, static_cast<int>(clean.pixel_count()));
}

TEST(DepthNoise, AxialSpreadFollowsSigmaOfZ) {
  // Without quantisation (tiny steps) and holes, the error's spread at 3 m is sigma(3).
  DepthNoiseOptions options;
  options.subpixel = 1e6;
  options.dropout_probability = 0.0;
  options.min_holes = options.max_holes = 0;
  ImageF flat(kCamera.width, kCamera.height, 1, 3.0f);
  const ImageF noisy = add_depth_noise(flat, kCamera, options, 4, 2);
  double sum = 0.0, sum_squares = 0.0;
  for (const float n : noisy.values()) {
    sum += n - 3.0;
    sum_squares += (n - 3.0) * (n - 3.0);
  }
  const double count = static_cast<double>(flat.pixel_count());
  const double mean = sum / count, spread = std::sqrt(sum_squares / count - mean * mean);
  const double expected = sigma(options, 3.0);  // 0.0012 + 0.0019 * 2.6^2 = 0.01404 m
  EXPECT_NEAR(spread, expected, 0.03 * expected);  // 76800 samples: the estimate's own error is 0.3%
  EXPECT_LT(std::abs(mean), 5.0 * expected / std::sqrt(count));
}

TEST(DepthNoise, OutOfRangeAndInvalidStayInvalid) {
  const DepthNoiseOptions options;
  ImageF depth(kCamera.width, kCamera.height, 1, 7.0f);  // beyond z_max
  depth(10, 10) = 0.2f;                                   // before z_min
  const ImageF out_of_range = add_depth_noise(depth, kCamera, options, 1, 0);
  for (const float n : out_of_range.values()) EXPECT_EQ(n, 0.0f);
  const ImageF none = add_depth_noise(ImageF(kCamera.width, kCamera.height, 1, 0.0f), kCamera, options, 1, 0);
  for (const float n : none.values()) EXPECT_EQ(n, 0.0f);
}

TEST(DepthNoise, DepthEdgesLosePixels) {
  DepthNoiseOptions options;
  options.min_holes = options.max_holes = 0;
  ImageF step(kCamera.width, kCamera.height, 1, 1.0f);
  for (int y = 0; y < step.height(); ++y)
    for (int x = step.width() / 2; x < step.width(); ++x) step(x, y) = 2.0f;
  const ImageF noisy = add_depth_noise(step, kCamera, options, 9, 0);
  // The two columns each side of the jump are within the 3x3 neighbourhood of it.
  int edge = 0, edge_dropped = 0, far = 0, far_dropped = 0;
  for (int y = 0; y < step.height(); ++y)
    for (int x = 0; x < step.width(); ++x) {
      const bool near_edge = std::abs(x - (step.width() / 2 - 0.5)) < 2.0;
      (near_edge ? edge : far) += 1;
      (near_edge ? edge_dropped : far_dropped) += noisy(x, y) == 0.0f;
    }
  // Binomial: 960 edge pixels at p = 0.6 + 0.4 * 0.002, the rest at p = 0.002.
  EXPECT_NEAR(static_cast<double>(edge_dropped) / edge, 0.6008, 0.06);
  EXPECT_LT(static_cast<double>(far_dropped) / far, 0.004);
  EXPECT_GT(far_dropped, 0);
}

TEST(DepthNoise, HolesAreEllipticalBlobs) {
  DepthNoiseOptions options;
  options.dropout_probability = 0.0;
  options.min_holes = options.max_holes = 3;
  options.min_hole_radius = options.max_hole_radius = 10.0;  // circles of radius 10
  ImageF flat(kCamera.width, kCamera.height, 1, 2.0f);
  int dropped = 0;
  const ImageF noisy = add_depth_noise(flat, kCamera, options, 2, 5);
  for (const float n : noisy.values()) dropped += n == 0.0f;
  // Three discs of ~pi 10^2 = 314 pixels, fewer where they overlap or leave the image.
  EXPECT_LE(dropped, 3 * 340);
  EXPECT_GE(dropped, 150);
}

TEST(DepthNoise, SeededAndThreadIndependent) {
  const DepthNoiseOptions options;
  const ImageF clean = ramp();
  ImageF one, two;
  {
    const ScopedThreadCount threads(1);
    one = add_depth_noise(clean, kCamera, options, 3, 7);
  }
  {
    const ScopedThreadCount threads(2);
    two = add_depth_noise(clean, kCamera, options, 3, 7);
  }
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(float)), 0);
  const ImageF other_frame = add_depth_noise(clean, kCamera, options, 3, 8);
  EXPECT_NE(std::memcmp(one.data(), other_frame.data(), one.size() * sizeof(float)), 0);
}

TEST(DepthNoise, ValidateNamesTheField) {
  DepthNoiseOptions options;
  options.max_holes = 1;
  try {
    options.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_holes"), std::string::npos);
  }
  EXPECT_THROW(add_depth_noise(ImageF(4, 4, 1), kCamera, DepthNoiseOptions{}, 0, 0), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::synth
