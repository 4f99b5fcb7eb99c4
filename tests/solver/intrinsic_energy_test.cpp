#include "intrinsic/solver/intrinsic_energy.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "intrinsic/core/color.hpp"

namespace intrinsic::solver {
namespace {

// Two pixels side by side; every term computed by hand below.
IntrinsicProblem two_pixels() {
  IntrinsicProblem problem;
  problem.image = ImageF(2, 1, 3);
  const float rgb[2][3] = {{0.5f, 0.25f, 0.25f}, {0.2f, 0.2f, 0.4f}};
  for (int x = 0; x < 2; ++x)
    for (int c = 0; c < 3; ++c) problem.image(x, 0, c) = rgb[x][c];
  return problem;
}

TEST(IntrinsicEnergy, TermsMatchHandComputedValues) {
  IntrinsicOptions o;
  o.w_global = 0.0f;  // checked separately
  const IntrinsicEnergy energy(two_pixels(), o);
  LogLayers layers(2, 1);
  const float r[2][3] = {{-0.5f, -1.0f, -1.5f}, {-1.2f, -1.0f, -0.8f}};
  const float s[2] = {-0.3f, 0.1f};
  for (int x = 0; x < 2; ++x) {
    for (int c = 0; c < 3; ++c) layers.r[c][x] = r[x][c];
    layers.s[x] = s[x];
  }
  const float rgb[2][3] = {{0.5f, 0.25f, 0.25f}, {0.2f, 0.2f, 0.4f}};
  double fit = 0.0, chroma = 0.0, dr2 = 0.0;
  for (int x = 0; x < 2; ++x) {
    double mean = 0.0;
    double d[3];
    for (int c = 0; c < 3; ++c) {
      const double e = std::log(rgb[x][c]) - r[x][c] - s[x];
      fit += e * e;
      d[c] = r[x][c] - std::log(rgb[x][c]);
      mean += d[c] / 3.0;
    }
    for (int c = 0; c < 3; ++c) chroma += (d[c] - mean) * (d[c] - mean);
  }
  for (int c = 0; c < 3; ++c) dr2 += (r[0][c] - r[1][c]) * (r[0][c] - r[1][c]);
  // Chromaticities (0.5, 0.25, 0.25) and (0.25, 0.25, 0.5): distance sqrt(0.125).
  const double omega = std::exp(-o.chroma_sharpness * std::sqrt(0.125));
  const double d2 = o.delta * o.delta;
  const double sparsity = omega * (std::pow(dr2 + d2, o.p / 2) - std::pow(d2, o.p / 2));
  const double shading = ((1.0 - omega) + o.shading_floor) * (s[0] - s[1]) * (s[0] - s[1]);

  const EnergyTerms e = energy.evaluate(layers);
  EXPECT_NEAR(e.fit, fit, 1e-5);
  EXPECT_NEAR(e.chroma, chroma, 1e-5);
  EXPECT_NEAR(e.sparsity, sparsity, 1e-5);
  EXPECT_NEAR(e.shading, shading, 1e-5);
  EXPECT_EQ(e.global, 0.0);  // both pixels have bins of their own
  EXPECT_EQ(e.user, 0.0);
  EXPECT_EQ(e.stab, 0.0);
  EXPECT_NEAR(e.total, fit + o.w_sparsity * sparsity + o.w_shading * shading + o.w_chroma * chroma, 1e-5);
}

TEST(IntrinsicEnergy, GlobalPriorTiesPixelsOfOneChromaticityToTheirMean) {
  IntrinsicProblem problem;
  problem.image = ImageF(3, 1, 3);
  for (int x = 0; x < 3; ++x)  // one chromaticity, three intensities
    for (int c = 0; c < 3; ++c) problem.image(x, 0, c) = 0.1f * (x + 1) * (c + 1);
  const IntrinsicEnergy energy(problem, IntrinsicOptions{});
  EXPECT_EQ(energy.bin_count(), 1u);
  LogLayers layers(3, 1);
  for (int x = 0; x < 3; ++x)
    for (int c = 0; c < 3; ++c) layers.r[c][x] = static_cast<float>(x);  // mean 1 in every channel
  EXPECT_NEAR(energy.evaluate(layers).global, 3.0 * (1.0 + 0.0 + 1.0), 1e-6);
}

TEST(IntrinsicEnergy, UserTermUsesTheWeightedStrokeMean) {
  IntrinsicProblem problem;
  problem.image = ImageF(3, 1, 3, 0.5f);
  problem.strokes = strokes::StrokeMap(3, 1);
  problem.strokes.constraints = {{io::StrokeType::kConstantShading, Eigen::Vector3f::Zero()}};
  const float weight[3] = {1.0f, 0.5f, 0.0f};
  for (int x = 0; x < 3; ++x) problem.strokes.id(x, 0) = 1, problem.strokes.weight(x, 0) = weight[x];
  const IntrinsicEnergy energy(problem, IntrinsicOptions{});
  LogLayers layers(3, 1);
  layers.s = {0.0f, 0.3f, 5.0f};
  // Weighted mean of s over the stroke: (1 * 0 + 0.5 * 0.3) / 1.5 = 0.1.
  const IntrinsicEnergy::Auxiliaries aux = energy.optimal_auxiliaries(layers);
  EXPECT_NEAR(aux.stroke[0][3], 0.1f, 1e-6);
  EXPECT_NEAR(energy.evaluate(layers).user, 1.0 * 0.01 + 0.5 * 0.04, 1e-6);
}

TEST(IntrinsicEnergy, RecolourAndModelFixTheScale) {
  IntrinsicProblem problem;
  problem.image = ImageF(2, 2, 3, 0.3f);
  EXPECT_TRUE(IntrinsicEnergy(problem, IntrinsicOptions{}).scale_is_free());
  problem.reflectance_model = ImageF(2, 2, 3, -1.0f);
  problem.model_confidence = ImageF(2, 2, 1, 1.0f);
  const IntrinsicEnergy with_model(problem, IntrinsicOptions{});
  EXPECT_FALSE(with_model.scale_is_free());
  LogLayers layers(2, 2);
  for (auto& plane : layers.r) plane.assign(4, -0.5f);
  EXPECT_NEAR(with_model.evaluate(layers).stab, 4 * 3 * 0.25, 1e-6);
}

TEST(IntrinsicEnergy, MaskedPixelsContributeNothing) {
  IntrinsicProblem problem = two_pixels();
  problem.mask = ImageF(2, 1, 1, 1.0f);
  problem.mask(1, 0) = 0.0f;
  const IntrinsicEnergy energy(problem, IntrinsicOptions{});
  LogLayers layers(2, 1);
  layers.s = {0.0f, 100.0f};
  const EnergyTerms e = energy.evaluate(layers);
  EXPECT_EQ(e.shading, 0.0);
  EXPECT_EQ(e.sparsity, 0.0);
  double fit = 0.0;
  const float rgb[3] = {0.5f, 0.25f, 0.25f};
  for (float v : rgb) fit += std::log(v) * std::log(v);
  EXPECT_NEAR(e.fit, fit, 1e-5);
}

TEST(IntrinsicEnergy, IrlsWeightIsTheDerivativeOfTheCost) {
  const IntrinsicEnergy energy(two_pixels(), IntrinsicOptions{});
  for (float t : {0.0f, 1e-4f, 0.01f, 0.3f, 4.0f}) {
    const float h = std::max(1e-4f, 1e-3f * t);
    const double numeric = (energy.sparsity_cost(t + h) - energy.sparsity_cost(std::max(0.0f, t - h))) /
                           (t + h - std::max(0.0f, t - h));
    EXPECT_NEAR(energy.sparsity_weight(t), numeric, 2e-3 * numeric) << t;
  }
}

}  // namespace
}  // namespace intrinsic::solver
