#include "intrinsic/eval/lmse.hpp"

#include <gtest/gtest.h>

#include "eval/fixtures.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

using test::expect_error;
using test::image_from;

// 1 on the left half (x < 10), 2 on the right half of one 20 x 20 window.
ImageF halves(int channels = 1) {
  return image_from(20, 20, channels, [](int x, int, int) { return x < 10 ? 1.0 : 2.0; });
}

TEST(Lmse, ScaledTruthScoresZero) {
  const ImageF truth = image_from(47, 33, 3, [](int x, int y, int c) { return 0.1 + 0.01 * ((x * 7 + y * 3 + c) % 11); });
  const ImageF prediction = image_from(47, 33, 3, [&](int x, int y, int c) { return 3.0 * truth(x, y, c); });
  for (double v : lmse_per_channel(truth, prediction)) EXPECT_NEAR(v, 0.0, 1e-12);
  EXPECT_NEAR(lmse_grey(truth, prediction), 0.0, 1e-12);
}

TEST(Lmse, LocalScalesAreFree) {
  // Scale 1 on the left 20 columns and 4 on the right: with windows at shift 20 each window sees
  // one scale, which its own α removes; at the default shift 10 the window at x = 10 straddles
  // both.
  const ImageF truth = image_from(40, 20, 1, [](int x, int y, int) { return 0.2 + 0.01 * ((x + 2 * y) % 7); });
  const ImageF prediction = image_from(40, 20, 1, [&](int x, int y, int) { return truth(x, y) * (x < 20 ? 1.0 : 4.0); });
  EXPECT_NEAR(lmse_grey(truth, prediction, ImageF(), {.window = 20, .shift = 20}), 0.0, 1e-12);
  EXPECT_GT(lmse_grey(truth, prediction), 1e-3);
}

TEST(Lmse, OneWindowHandComputed) {
  // Prediction 1 everywhere: α = (200·1 + 200·2) / 400 = 1.5, SSE = 400 · 0.25 = 100,
  // energy = 200·1 + 200·4 = 1000.
  const ImageF flat(20, 20, 1, 1.0f);
  EXPECT_DOUBLE_EQ(lmse_grey(halves(), flat), 0.1);
}

TEST(Lmse, MaskedOneWindowHandComputed) {
  // Mask keeps x < 5 (100 px of truth 1) and x >= 10 (200 px of truth 2): α = 500/300 = 5/3,
  // SSE = 100·(2/3)² + 200·(1/3)² = 600/9, energy = 100 + 800 = 900.
  const ImageF mask = image_from(20, 20, 1, [](int x, int, int) { return x < 5 || x >= 10 ? 1.0 : 0.0; });
  EXPECT_NEAR(lmse_grey(halves(), ImageF(20, 20, 1, 1.0f), mask), 600.0 / 9.0 / 900.0, 1e-14);
}

TEST(Lmse, WindowsStopAtTheImageEdge) {
  // 25 pixels wide: only the window at x = 0 fits (10 + 20 > 25), so columns 20..24 are never
  // evaluated, whatever they hold.
  const ImageF truth(25, 20, 1, 1.0f);
  const ImageF prediction = image_from(25, 20, 1, [](int x, int, int) { return x < 20 ? 2.0 : 7.0 + x; });
  EXPECT_NEAR(lmse_grey(truth, prediction), 0.0, 1e-15);

  // 30 pixels wide: windows at x = 0 and x = 10. Prediction 1 on x < 20, 2 beyond. Window 0 fits
  // exactly; window 1 has α = (200 + 400) / (200 + 800) = 0.6, SSE = 200·0.4² + 200·0.2² = 40.
  // Each window has energy 400.
  const ImageF wide(30, 20, 1, 1.0f);
  const ImageF step = image_from(30, 20, 1, [](int x, int, int) { return x < 20 ? 1.0 : 2.0; });
  EXPECT_NEAR(lmse_grey(wide, step), 40.0 / 800.0, 1e-14);
  // The same transposed: two rows of windows, each window's energy in the denominator.
  const ImageF tall(20, 30, 1, 1.0f);
  const ImageF tall_step = image_from(20, 30, 1, [](int, int y, int) { return y < 20 ? 1.0 : 2.0; });
  EXPECT_NEAR(lmse_grey(tall, tall_step), 40.0 / 800.0, 1e-14);
}

TEST(Lmse, NearlyBlackWindowsGetNoScale) {
  // Σx² = 400·1e-8 is below the reference code's 1e-5, so α = 0 and SSE = energy.
  const ImageF truth(20, 20, 1, 1.0f);
  const ImageF dark(20, 20, 1, 1e-4f);
  EXPECT_DOUBLE_EQ(lmse_grey(truth, dark), 1.0);
  EXPECT_NEAR(lmse_grey(truth, dark, ImageF(), {.min_prediction_energy = 0.0}), 0.0, 1e-12);
}

TEST(Lmse, GreyAndPerChannelDiffer) {
  // Red: the halves pattern; green: its mirror (2 left, 1 right); blue: 1.5. The grey truth is
  // 1.5 everywhere, which a flat prediction fits; per channel, red and green score 0.1 each.
  const ImageF truth = image_from(20, 20, 3, [](int x, int, int c) {
    if (c == 2) return 1.5;
    return (x < 10) == (c == 0) ? 1.0 : 2.0;
  });
  const ImageF flat(20, 20, 3, 1.0f);
  EXPECT_NEAR(lmse_grey(truth, flat), 0.0, 1e-14);
  const std::vector<double> per_channel = lmse_per_channel(truth, flat);
  ASSERT_EQ(per_channel.size(), 3u);
  EXPECT_DOUBLE_EQ(per_channel[0], 0.1);
  EXPECT_DOUBLE_EQ(per_channel[1], 0.1);
  EXPECT_NEAR(per_channel[2], 0.0, 1e-14);
}

TEST(MitScore, AveragesAlbedoAndShading) {
  const ImageF truth_albedo = image_from(20, 20, 3, [](int x, int, int c) {
    if (c == 2) return 1.5;
    return (x < 10) == (c == 0) ? 1.0 : 2.0;
  });
  const ImageF truth_shading = halves(1);  // grey
  const ImageF flat(20, 20, 3, 1.0f);
  const MitScore score = mit_score(truth_albedo, truth_shading, flat, flat);
  EXPECT_NEAR(score.albedo_lmse, 0.0, 1e-14);
  EXPECT_DOUBLE_EQ(score.shading_lmse, 0.1);
  EXPECT_DOUBLE_EQ(score.lmse, 0.05);
  ASSERT_EQ(score.shading_lmse_per_channel.size(), 3u);  // grey truth against each channel
  for (double v : score.shading_lmse_per_channel) EXPECT_DOUBLE_EQ(v, 0.1);
  // mean of 0.5·(0.1, 0.1, 0) + 0.5·(0.1, 0.1, 0.1).
  EXPECT_NEAR(score.lmse_per_channel, (0.1 + 0.1 + 0.05) / 3.0, 1e-14);
  EXPECT_NE(score.brief().find("LMSE 0.05000"), std::string::npos) << score.brief();
}

TEST(Lmse, MisuseIsAClearError) {
  const ImageF small(19, 40, 1, 1.0f);
  expect_error<InvalidArgument>([&] { lmse_grey(small, small); }, {"lmse_grey", "19x40", "smaller than one 20 px window"});
  const ImageF black(20, 20, 1, 0.0f);
  expect_error<InvalidArgument>([&] { lmse_per_channel(black, ImageF(20, 20, 1, 1.0f)); }, {"zero in every evaluated window"});
  expect_error<InvalidArgument>([&] { lmse_grey(halves(), halves(), ImageF(), {.shift = 0}); }, {"LmseOptions.shift"});
  expect_error<InvalidArgument>([&] { lmse_grey(halves(), ImageF(20, 21, 1)); }, {"prediction is 20x21x1"});
}

}  // namespace
}  // namespace intrinsic::eval
