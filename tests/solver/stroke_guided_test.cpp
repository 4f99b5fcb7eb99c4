#include "intrinsic/solver/stroke_guided.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/strokes/rasterize.hpp"

namespace intrinsic::solver {
namespace {

constexpr int kWidth = 48, kHeight = 32;

bool in_left_region(int x) { return x < kWidth / 2; }

// Two reflectance regions (left warm, right cool) under grey shading that rises diagonally and
// ripples along x.
ImageF two_regions_under_shading() {
  ImageF image(kWidth, kHeight, 3);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      const float shading = 0.3f + 0.5f * static_cast<float>(x + y) / static_cast<float>(kWidth + kHeight - 2) +
                            0.1f * std::sin(static_cast<float>(x) / 3.0f);
      const Eigen::Vector3f albedo = in_left_region(x) ? Eigen::Vector3f(0.7f, 0.3f, 0.2f) : Eigen::Vector3f(0.25f, 0.5f, 0.6f);
      for (int c = 0; c < 3; ++c) image(x, y, c) = albedo[c] * shading;
    }
  return image;
}

io::Stroke reflectance_dot(bool fill) {
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantReflectance;
  stroke.points = {{10.0f, 16.0f}};
  stroke.radius_px = 2.5f;
  stroke.fill = fill;
  return stroke;
}

// Spread of the left region's albedo: the largest standard deviation of a log channel.
double left_spread(const ImageF& albedo) {
  double worst = 0.0;
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0, sum2 = 0.0, n = 0.0;
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x)
        if (in_left_region(x)) {
          const double v = std::log(static_cast<double>(albedo(x, y, c)));
          sum += v;
          sum2 += v * v;
          n += 1.0;
        }
    worst = std::max(worst, std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n))));
  }
  return worst;
}

TEST(DecomposeWithStrokes, FillExtendsTheStrokeOverItsRegionAndFlattensItsAlbedo) {
  IntrinsicProblem problem;
  problem.image = two_regions_under_shading();
  const StrokeGuidedResult plain = decompose_with_strokes(problem, {reflectance_dot(false)});
  const StrokeGuidedResult filled = decompose_with_strokes(problem, {reflectance_dot(true)});

  EXPECT_TRUE(plain.fills.empty());
  ASSERT_EQ(filled.fills.size(), 1u);
  // The dot: pixels within 2.5 px of (10, 16), 21 of them.
  EXPECT_EQ(plain.strokes.pixel_counts(), (std::vector<std::size_t>{21}));
  EXPECT_EQ(filled.fills[0].seeds, 21);
  std::size_t left = 0, right = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (filled.strokes.id(x, y) != 1) continue;
      EXPECT_GT(filled.strokes.weight(x, y), 0.0f);
      ++(in_left_region(x) ? left : right);
    }
  const std::size_t region = static_cast<std::size_t>(kWidth / 2) * kHeight;
  EXPECT_EQ(right, 0u);
  EXPECT_GE(left, region * 95 / 100) << filled.brief();
  EXPECT_EQ(static_cast<std::size_t>(filled.fills[0].seeds + filled.fills[0].filled), left);
  // Inside the grown region the weights follow the region's fall-off: 1 two pixels in.
  EXPECT_FLOAT_EQ(filled.strokes.weight(5, 5), 1.0f);

  const double spread_plain = left_spread(plain.result.albedo), spread_filled = left_spread(filled.result.albedo);
  EXPECT_LT(spread_filled, spread_plain) << "fill " << spread_filled << ", without " << spread_plain;
  EXPECT_NE(filled.brief().find("; fill: 21 seeds + "), std::string::npos) << filled.brief();
}

TEST(DecomposeWithStrokes, WithoutFillItIsOneSolveOfTheRasterisedStrokes) {
  IntrinsicProblem problem;
  problem.image = two_regions_under_shading();
  const StrokeGuidedResult guided = decompose_with_strokes(problem, {reflectance_dot(false)});
  problem.strokes = strokes::rasterize({reflectance_dot(false)}, kWidth, kHeight);
  const IntrinsicResult direct = decompose(problem);
  ASSERT_TRUE(guided.result.albedo.same_shape(direct.albedo));
  for (std::size_t i = 0; i < direct.albedo.size(); ++i)
    ASSERT_EQ(guided.result.albedo.data()[i], direct.albedo.data()[i]);
}

TEST(DecomposeWithStrokes, MaskedOutPixelsAreNeverFilled) {
  IntrinsicProblem problem;
  problem.image = two_regions_under_shading();
  problem.mask = ImageF(kWidth, kHeight, 1, 1.0f);
  for (int y = 0; y < kHeight; ++y) problem.mask(16, y) = 0.0f;  // a column not solved
  const StrokeGuidedResult filled = decompose_with_strokes(problem, {reflectance_dot(true)});
  for (int y = 0; y < kHeight; ++y)
    for (int x = 16; x < kWidth; ++x) EXPECT_EQ(filled.strokes.id(x, y), 0) << x << "," << y;
  EXPECT_EQ(filled.strokes.id(5, 5), 1);
}

TEST(DecomposeWithStrokes, RejectsABadFillEpsilon) {
  IntrinsicProblem problem;
  problem.image = two_regions_under_shading();
  strokes::FloodFillOptions fill;
  fill.epsilon = std::nanf("");
  EXPECT_THROW(decompose_with_strokes(problem, {reflectance_dot(true)}, {}, fill), InvalidArgument);
}

}  // namespace
}  // namespace intrinsic::solver
