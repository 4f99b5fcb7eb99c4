#include "intrinsic/solver/baselines.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace intrinsic::solver {
namespace {

TEST(ConstantShading, AlbedoIsTheImage) {
  IntrinsicProblem problem;
  problem.image = ImageF(4, 3, 3, 0.25f);
  problem.image(1, 1, 0) = 0.5f;
  const IntrinsicResult r = constant_shading(problem);
  // The brightest channel maps to 1 (the normalisation), so albedo = image / 0.5 or / 0.25.
  const float scale = r.albedo(0, 0, 0) / 0.25f;
  for (std::size_t k = 0; k < problem.image.size(); ++k) EXPECT_NEAR(r.albedo.data()[k], scale * problem.image.data()[k], 1e-6);
  for (std::size_t k = 0; k < r.shading.size(); ++k) EXPECT_NEAR(r.shading.data()[k], 1.0f / scale, 1e-6);
}

// A sharp albedo step under a gentle light gradient: every shading gradient is below the
// thresholds and the step above them. Retinex gives the whole gradient across the step to
// reflectance, so it recovers the shading up to scale except for the one light step (0.01 in
// log) that coincides with the albedo step.
TEST(ColorRetinex, SplitsASharpStepFromAGentleGradient) {
  const int w = 40, h = 10;
  IntrinsicProblem problem;
  problem.image = ImageF(w, h, 3);
  ImageF truth_shading(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float albedo = x < 20 ? 0.3f : 0.9f;
      const float light = std::exp(0.01f * x);  // log gradient 0.01 per pixel
      truth_shading(x, y) = light;
      for (int c = 0; c < 3; ++c) problem.image(x, y, c) = albedo * light * 0.5f;
    }
  const IntrinsicResult r = color_retinex(problem);
  const float ratio = truth_shading(0, 0) / r.shading(0, 0);
  for (int x = 0; x < w; ++x) {
    const float expected = std::exp(0.01f * static_cast<float>(x < 20 ? x : x - 1));
    EXPECT_NEAR(r.shading(x, 5) * ratio, expected, 1e-4f * expected) << x;
  }
  EXPECT_NEAR(r.albedo(30, 5, 0) / r.albedo(5, 5, 0), 3.0f * std::exp(0.01f), 1e-3f);
}

TEST(ColorRetinex, ChromaticityEdgesAreReflectanceEvenWhenFaint) {
  // A red/green edge of equal grey value: only the chromaticity test catches it.
  const int w = 20, h = 4;
  IntrinsicProblem problem;
  problem.image = ImageF(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      problem.image(x, y, 0) = x < 10 ? 0.6f : 0.3f;
      problem.image(x, y, 1) = x < 10 ? 0.3f : 0.6f;
      problem.image(x, y, 2) = 0.3f;
    }
  const IntrinsicResult r = color_retinex(problem);
  for (int x = 0; x < w; ++x) EXPECT_NEAR(r.shading(x, 1), r.shading(0, 1), 1e-5f);
}

TEST(ColorRetinex, RespectsTheMask) {
  IntrinsicProblem problem;
  problem.image = ImageF(8, 8, 3, 0.4f);
  problem.mask = ImageF(8, 8, 1, 1.0f);
  problem.mask(7, 7) = 0.0f;
  const IntrinsicResult r = color_retinex(problem);
  EXPECT_EQ(r.shading(7, 7), 1.0f);
  EXPECT_EQ(r.albedo(7, 7, 0), 0.4f);
}

}  // namespace
}  // namespace intrinsic::solver
