#include "intrinsic/eval/mse.hpp"

#include <gtest/gtest.h>

#include "eval/fixtures.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

using test::expect_error;
using test::image_from;

TEST(Mse, KnownOffsetGivesItsSquare) {
  const ImageF truth = image_from(4, 3, 3, [](int x, int y, int c) { return 0.1 * x + 0.2 * y + 0.05 * c; });
  const ImageF prediction = image_from(4, 3, 3, [&](int x, int y, int c) { return truth(x, y, c) + 0.1; });
  EXPECT_NEAR(mse(truth, prediction), 0.01, 1e-8);
  EXPECT_EQ(mse(truth, truth), 0.0);
}

TEST(Mse, MaskSelectsThePixels) {
  const ImageF truth(2, 2, 1, 0.0f);
  const ImageF prediction = image_from(2, 2, 1, [](int x, int y, int) { return 1 + x + 2 * y; });  // 1 2 / 3 4
  const ImageF mask = image_from(2, 2, 1, [](int x, int, int) { return x == 0 ? 1.0 : 0.0; });
  // Pixels (0,0) and (0,1): (1² + 3²) / 2.
  EXPECT_DOUBLE_EQ(mse(truth, prediction, mask), 5.0);
  EXPECT_DOUBLE_EQ(mse(truth, prediction), (1.0 + 4.0 + 9.0 + 16.0) / 4.0);
}

TEST(ScaleInvariantMse, ScaledTruthScoresZero) {
  const ImageF truth = image_from(5, 4, 3, [](int x, int y, int c) { return 0.1 + 0.03 * x * (c + 1) + 0.02 * y; });
  const ImageF prediction = image_from(5, 4, 3, [&](int x, int y, int c) { return truth(x, y, c) * (c + 2.5); });
  EXPECT_NEAR(scale_invariant_mse(truth, prediction), 0.0, 1e-12);
  // One shared scale cannot undo different scales per channel.
  EXPECT_GT(scale_invariant_mse(truth, prediction, ImageF(), ScaleFit::kShared), 1e-3);
}

TEST(ScaleInvariantMse, HandComputedValues) {
  // truth (1, 2), prediction (1, 1): α = 3/2, residuals ±1/2, mean 1/4.
  const ImageF truth = image_from(2, 1, 1, [](int x, int, int) { return 1 + x; });
  const ImageF flat(2, 1, 1, 1.0f);
  EXPECT_DOUBLE_EQ(scale_invariant_mse(truth, flat), 0.25);

  // Two pixels of truth (1, 1, 1) and prediction (2, 1, 1): per channel α = (1/2, 1, 1) fits
  // exactly; a shared α = Σtx/Σx² = 8/12 leaves residuals -1/3 (red) and 1/3 (green, blue), so
  // si-MSE = (6 · 1/9) / 6.
  const ImageF ones(2, 1, 3, 1.0f);
  const ImageF red = image_from(2, 1, 3, [](int, int, int c) { return c == 0 ? 2.0 : 1.0; });
  EXPECT_NEAR(scale_invariant_mse(ones, red), 0.0, 1e-15);
  EXPECT_NEAR(scale_invariant_mse(ones, red, ImageF(), ScaleFit::kShared), 1.0 / 9.0, 1e-12);
}

TEST(ScaleInvariantMse, ZeroPredictionScoresTheTruthEnergy) {
  const ImageF truth = image_from(2, 1, 1, [](int x, int, int) { return 1 + x; });
  EXPECT_DOUBLE_EQ(scale_invariant_mse(truth, ImageF(2, 1, 1, 0.0f)), (1.0 + 4.0) / 2.0);
}

TEST(Mse, GreyTruthIsComparedWithEveryChannel) {
  const ImageF grey = image_from(3, 2, 1, [](int x, int y, int) { return 0.2 + 0.1 * x + 0.3 * y; });
  const ImageF rgb = image_from(3, 2, 3, [&](int x, int y, int c) { return grey(x, y) * (1 + c); });
  EXPECT_NEAR(scale_invariant_mse(grey, rgb), 0.0, 1e-12);
  // Channel c differs from the truth by c·grey: MSE = mean over pixels of grey²·(0 + 1 + 4)/3.
  double expected = 0.0;
  for (float g : grey.values()) expected += g * g * 5.0 / 3.0;
  EXPECT_NEAR(mse(grey, rgb), expected / 6.0, 1e-7);
  EXPECT_NEAR(mse(rgb, grey), expected / 6.0, 1e-7);
}

TEST(Mse, MismatchesAreClearErrors) {
  const ImageF truth(4, 2, 1, 1.0f);
  expect_error<InvalidArgument>([&] { mse(truth, ImageF(3, 2, 1)); }, {"mse", "prediction is 3x2x1", "truth is 4x2x1"});
  expect_error<InvalidArgument>([&] { mse(ImageF(4, 2, 3), ImageF(4, 2, 2)); }, {"2 channels", "truth has 3"});
  expect_error<InvalidArgument>([&] { mse(truth, truth, ImageF(4, 2, 3)); }, {"mask is 4x2x3", "4x2x1"});
  expect_error<InvalidArgument>([&] { scale_invariant_mse(truth, truth, ImageF(4, 2, 1, 0.0f)); },
                                {"scale_invariant_mse", "selects no pixel"});
  expect_error<InvalidArgument>([&] { mse(ImageF(), ImageF()); }, {"empty"});
}

}  // namespace
}  // namespace intrinsic::eval
