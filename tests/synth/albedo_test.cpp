#include "intrinsic/synth/albedo.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"

namespace intrinsic::synth {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

const Vector3f kRed(0.9f, 0.1f, 0.1f), kBlue(0.1f, 0.2f, 0.8f);

TEST(Checker, CellsAlternate) {
  const CheckerAlbedo checker{kRed, kBlue, {0.5f, 0.25f}};
  EXPECT_EQ(evaluate(checker, {0.25f, 0.1f}), kRed);
  EXPECT_EQ(evaluate(checker, {0.75f, 0.1f}), kBlue);
  EXPECT_EQ(evaluate(checker, {0.25f, 0.35f}), kBlue);
  EXPECT_EQ(evaluate(checker, {0.75f, 0.35f}), kRed);
  EXPECT_EQ(evaluate(checker, {-0.25f, 0.1f}), kBlue);   // floor(-0.5) = -1
  EXPECT_EQ(evaluate(checker, {-0.25f, -0.1f}), kRed);
}

TEST(Stripes, PeriodDutyAndAngle) {
  const StripesAlbedo along_u{kRed, kBlue, 0.2f, 0.0f, 0.25f};
  EXPECT_EQ(evaluate(along_u, {0.01f, 5.0f}), kRed);
  EXPECT_EQ(evaluate(along_u, {0.06f, 5.0f}), kBlue);   // past the first quarter
  EXPECT_EQ(evaluate(along_u, {0.21f, -3.0f}), kRed);   // next period
  const StripesAlbedo along_v{kRed, kBlue, 0.2f, 0.5f * std::numbers::pi_v<float>, 0.5f};
  EXPECT_EQ(evaluate(along_v, {0.15f, 0.05f}), kRed);
  EXPECT_EQ(evaluate(along_v, {0.05f, 0.15f}), kBlue);
}

TEST(ValueNoise, OneOctaveInterpolatesTheLattice) {
  const NoiseAlbedo noise{Vector3f::Zero(), Vector3f::Ones(), 0.5f, 1, 7};
  const float a = value_noise(noise, {0.0f, 0.0f}), b = value_noise(noise, {0.5f, 0.0f});
  const float c = value_noise(noise, {0.0f, 0.5f}), d = value_noise(noise, {0.5f, 0.5f});
  // smoothstep(1/2) = 1/2: midway along an edge is the mean of its ends, the cell centre the
  // mean of its corners.
  EXPECT_NEAR(value_noise(noise, {0.25f, 0.0f}), 0.5f * (a + b), 1e-6f);
  EXPECT_NEAR(value_noise(noise, {0.0f, 0.25f}), 0.5f * (a + c), 1e-6f);
  EXPECT_NEAR(value_noise(noise, {0.25f, 0.25f}), 0.25f * (a + b + c + d), 1e-6f);
  // A colour pattern mixes its two colours by the noise value.
  const NoiseAlbedo coloured{kRed, kBlue, 0.5f, 1, 7};
  const Vector3f mixed = evaluate(coloured, {0.25f, 0.25f});
  const float w = value_noise(noise, {0.25f, 0.25f});
  EXPECT_LT((mixed - (kRed + w * (kBlue - kRed))).cwiseAbs().maxCoeff(), 1e-6f);
}

TEST(ValueNoise, ContinuousBoundedAndSeeded) {
  const NoiseAlbedo noise{Vector3f::Zero(), Vector3f::Ones(), 0.3f, 4, 11};
  float lo = 1.0f, hi = 0.0f;
  for (int i = 0; i < 2000; ++i) {
    const Vector2f uv(-3.0f + 0.0031f * static_cast<float>(i), 1.7f - 0.0017f * static_cast<float>(i));
    const float v = value_noise(noise, uv);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    // No jumps: across a lattice line the value moves by a small amount only.
    EXPECT_LT(std::abs(value_noise(noise, uv + Vector2f(1e-4f, 0)) - v), 0.01f);
  }
  EXPECT_GE(lo, 0.0f);
  EXPECT_LE(hi, 1.0f);
  EXPECT_GT(hi - lo, 0.3f);  // it varies
  NoiseAlbedo other = noise;
  other.seed = 12;
  EXPECT_NE(value_noise(noise, {0.1f, 0.2f}), value_noise(other, {0.1f, 0.2f}));
}

TEST(ColorChart, PatchesAtTheirPlaces) {
  const ColorChartAlbedo chart;  // 7 cm patches, 1 cm gaps
  EXPECT_NEAR(chart.size().x(), 0.49f, 1e-6f);
  EXPECT_NEAR(chart.size().y(), 0.33f, 1e-6f);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(chart.patch_at(chart.patch_centre(i)), i);
  EXPECT_EQ(chart.patch_at({0.015f, 0.015f}), 0);   // first patch starts after the gap
  EXPECT_EQ(chart.patch_at({0.005f, 0.05f}), std::nullopt);
  EXPECT_EQ(chart.patch_at({0.085f, 0.05f}), std::nullopt);  // the gap between patches 1 and 2
  EXPECT_EQ(chart.patch_at({0.095f, 0.05f}), 1);
  EXPECT_EQ(chart.patch_at({0.015f, 0.095f}), 6);   // second row starts with patch 7
  EXPECT_EQ(evaluate(chart, {0.005f, 0.05f}), chart.board);
}

TEST(ColorChart, LinearAlbedoOfKnownPatches) {
  // "dark skin" sRGB (115, 82, 68): ((115/255 + 0.055) / 1.055)^2.4 = 0.171441 etc., the values
  // listed for the same patch in the external data set's synth-room/scene_info.json.
  const ColorChartAlbedo chart;
  const Vector3f dark_skin = evaluate(chart, chart.patch_centre(0));
  EXPECT_NEAR(dark_skin.x(), 0.171441f, 1e-5f);
  EXPECT_NEAR(dark_skin.y(), 0.084376f, 1e-5f);
  EXPECT_NEAR(dark_skin.z(), 0.057805f, 1e-5f);
  const Vector3f black = evaluate(chart, chart.patch_centre(23));  // (52, 52, 52)
  EXPECT_NEAR(black.x(), 0.034340f, 1e-5f);
  EXPECT_EQ(std::string(color_chart_patches()[18].name), "white 9.5");
  EXPECT_THROW(color_chart_albedo(24), InvalidArgument);
}

TEST(Validate, RejectsBadPatterns) {
  EXPECT_THROW(validate(UniformAlbedo{{1.5f, 0.2f, 0.2f}}), InvalidArgument);
  EXPECT_THROW(validate(CheckerAlbedo{kRed, kBlue, {0.0f, 1.0f}}), InvalidArgument);
  EXPECT_THROW(validate(NoiseAlbedo{kRed, kBlue, 0.1f, 0, 0}), InvalidArgument);
  EXPECT_NO_THROW(validate(ColorChartAlbedo{}));
}

}  // namespace
}  // namespace intrinsic::synth
