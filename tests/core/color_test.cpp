#include "intrinsic/core/color.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "intrinsic/core/error.hpp"

namespace intrinsic {
namespace {

TEST(Srgb, KnownValues) {
  // Values from the IEC 61966-2-1 definition.
  EXPECT_FLOAT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(1.0f), 1.0f);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.214041f, 1e-6);
  EXPECT_NEAR(srgb_to_linear(0.04045f), 0.04045f / 12.92f, 1e-7);
  EXPECT_NEAR(linear_to_srgb(0.0031308f), 0.0031308f * 12.92f, 1e-6);
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.461356f, 1e-5);
}

TEST(Srgb, RoundTripsEvery8BitLevel) {
  for (int level = 0; level <= 255; ++level) {
    const float encoded = level / 255.0f;
    EXPECT_NEAR(linear_to_srgb(srgb_to_linear(encoded)) * 255.0f, level, 1e-3) << level;
  }
}

TEST(Srgb, ClampsOutOfRange) {
  EXPECT_FLOAT_EQ(srgb_to_linear(-0.5f), 0.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(2.0f), 1.0f);
  EXPECT_FLOAT_EQ(linear_to_srgb(5.0f), 1.0f);
}

TEST(Gamma, PowerLaw) {
  EXPECT_NEAR(gamma_to_linear(0.5f, 2.2f), std::pow(0.5, 2.2), 1e-6);
  EXPECT_NEAR(linear_to_gamma(gamma_to_linear(0.3f, 2.2f), 2.2f), 0.3f, 1e-6);
}

TEST(DecodeToLinear, LeavesAlphaAlone) {
  ImageF image(1, 1, 4);
  image(0, 0, 0) = 0.5f;
  image(0, 0, 3) = 0.5f;
  decode_to_linear(image, ColorEncoding::kSrgb);
  EXPECT_NEAR(image(0, 0, 0), 0.214041f, 1e-6);
  EXPECT_FLOAT_EQ(image(0, 0, 3), 0.5f);
  encode_from_linear(image, ColorEncoding::kSrgb);
  EXPECT_NEAR(image(0, 0, 0), 0.5f, 1e-6);
}

TEST(SafeLog, FloorsAtEpsilon) {
  EXPECT_FLOAT_EQ(safe_log(0.0f), std::log(kLogEpsilon));
  EXPECT_FLOAT_EQ(safe_log(-1.0f), std::log(kLogEpsilon));
  EXPECT_FLOAT_EQ(safe_log(2.0f), std::log(2.0f));
  // The darkest non-zero 8-bit level is above the floor.
  EXPECT_GT(srgb_to_linear(1.0f / 255.0f), kLogEpsilon);
}

TEST(LogImage, ExpInvertsLogAboveTheFloor) {
  ImageF image(2, 1, 3);
  for (std::size_t i = 0; i < image.size(); ++i) image.data()[i] = 0.01f * (i + 1);
  const ImageF back = exp_image(log_image(image));
  for (std::size_t i = 0; i < image.size(); ++i) EXPECT_NEAR(back.data()[i], image.data()[i], 1e-7);
}

TEST(Chromaticity, DividesOutIntensity) {
  const Eigen::Vector3f c = chromaticity({0.2f, 0.4f, 0.2f});
  EXPECT_NEAR(c.x(), 0.25f, 1e-7);
  EXPECT_NEAR(c.y(), 0.5f, 1e-7);
  EXPECT_NEAR(c.sum(), 1.0f, 1e-7);
  EXPECT_TRUE(chromaticity({0.2f, 0.4f, 0.2f}).isApprox(chromaticity({0.6f, 1.2f, 0.6f})));
  EXPECT_TRUE(chromaticity({0.0f, 0.0f, 0.0f}).isApproxToConstant(1.0f / 3.0f));
}

TEST(Luminance, WhiteIsOne) { EXPECT_NEAR(luminance({1.0f, 1.0f, 1.0f}), 1.0f, 1e-6); }

TEST(ChannelMean, AveragesChannels) {
  ImageF image(1, 1, 3);
  image(0, 0, 0) = 1.0f;
  image(0, 0, 1) = 2.0f;
  image(0, 0, 2) = 6.0f;
  EXPECT_FLOAT_EQ(channel_mean(image)(0, 0), 3.0f);
}

TEST(ColorEncoding, NamesRoundTrip) {
  EXPECT_EQ(to_string(ColorEncoding::kLinear), "linear");
  EXPECT_EQ(to_string(ColorEncoding::kSrgb), "srgb");
  EXPECT_EQ(to_string(ColorEncoding::kGamma22), "gamma2.2");
  for (const ColorEncoding e : {ColorEncoding::kLinear, ColorEncoding::kSrgb, ColorEncoding::kGamma22})
    EXPECT_EQ(parse_color_encoding(to_string(e)), e);
  EXPECT_THROW(parse_color_encoding("auto"), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic
