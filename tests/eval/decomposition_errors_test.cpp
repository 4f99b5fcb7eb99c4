#include "intrinsic/eval/decomposition_errors.hpp"

#include <gtest/gtest.h>

#include "eval/fixtures.hpp"

namespace intrinsic::eval {
namespace {

using test::image_from;

TEST(DecompositionErrors, HandComputedValues) {
  // Albedo truth: red 1 | 2 (left | right half), green 2 | 1, blue 1.5; grey shading truth 1 | 2.
  // Both predictions are 1 everywhere (RGB).
  const ImageF truth_albedo = image_from(20, 20, 3, [](int x, int, int c) {
    if (c == 2) return 1.5;
    return (x < 10) == (c == 0) ? 1.0 : 2.0;
  });
  const ImageF truth_shading = image_from(20, 20, 1, [](int x, int, int) { return x < 10 ? 1.0 : 2.0; });
  const ImageF flat(20, 20, 3, 1.0f);
  const ImageF mask = image_from(20, 20, 1, [](int, int y, int) { return y < 10 ? 1.0 : 0.0; });
  const DecompositionErrors e = evaluate_decomposition(truth_albedo, truth_shading, flat, flat, mask);
  EXPECT_EQ(e.evaluated_pixels, 200u);
  // Red and green err by 1 on half the pixels (0.5), blue by 0.5 everywhere (0.25).
  EXPECT_DOUBLE_EQ(e.albedo_mse, (0.5 + 0.5 + 0.25) / 3.0);
  // α = 1.5 leaves ±0.5 on red and green, and fits blue exactly.
  EXPECT_DOUBLE_EQ(e.albedo_si_mse, (0.25 + 0.25 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(e.shading_mse, 0.5);
  EXPECT_DOUBLE_EQ(e.shading_si_mse, 0.25);
  // The mask keeps the left and right halves of the top rows: in each window α = 1.5 again.
  EXPECT_DOUBLE_EQ(e.lmse.shading_lmse, 0.1);
  EXPECT_NEAR(e.lmse.albedo_lmse, 0.0, 1e-14);
  EXPECT_DOUBLE_EQ(e.lmse.lmse, 0.05);
}

}  // namespace
}  // namespace intrinsic::eval
