#include "intrinsic/solver/intrinsic_solver.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "intrinsic/core/parallel.hpp"
#include "intrinsic/solver/baselines.hpp"

namespace intrinsic::solver {
namespace {

struct Scene {
  ImageF image, albedo, shading;
};

// Four patches of distinct chromaticity under a smooth grey light: image = albedo x shading.
Scene patches(int w, int h) {
  const float colors[4][3] = {{0.7f, 0.2f, 0.1f}, {0.2f, 0.5f, 0.7f}, {0.3f, 0.6f, 0.2f}, {0.6f, 0.55f, 0.5f}};
  Scene s{ImageF(w, h, 3), ImageF(w, h, 3), ImageF(w, h, 1)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int patch = (x * 2 / w) + 2 * (y * 2 / h);
      const float light = 0.25f + 0.7f * std::exp(-((x - 0.3f * w) * (x - 0.3f * w) + (y - 0.6f * h) * (y - 0.6f * h)) /
                                                  (0.6f * w * w));
      s.shading(x, y) = light;
      for (int c = 0; c < 3; ++c) {
        s.albedo(x, y, c) = colors[patch][c];
        s.image(x, y, c) = colors[patch][c] * light;
      }
    }
  return s;
}

// Least-squares scale between a prediction and the truth per channel, then the mean squared
// error of log values (scale-invariant in the log domain).
double log_si_error(const ImageF& truth, const ImageF& prediction) {
  double total = 0.0;
  const int n = truth.channels();
  for (int c = 0; c < n; ++c) {
    double mean = 0.0;
    for (std::size_t k = 0; k < truth.pixel_count(); ++k)
      mean += std::log(prediction.data()[k * n + c]) - std::log(truth.data()[k * n + c]);
    mean /= static_cast<double>(truth.pixel_count());
    for (std::size_t k = 0; k < truth.pixel_count(); ++k) {
      const double d = std::log(prediction.data()[k * n + c]) - std::log(truth.data()[k * n + c]) - mean;
      total += d * d;
    }
  }
  return total / static_cast<double>(truth.size());
}

TEST(IntrinsicSolver, SeparatesColourPatchesFromSmoothLight) {
  const Scene scene = patches(96, 64);
  IntrinsicProblem problem;
  problem.image = scene.image;
  const IntrinsicResult result = decompose(problem);
  const IntrinsicResult constant = constant_shading(problem);
  const double solver_error = log_si_error(scene.albedo, result.albedo);
  const double baseline_error = log_si_error(scene.albedo, constant.albedo);
  EXPECT_LT(solver_error, 0.1 * baseline_error) << solver_error << " vs " << baseline_error;
  EXPECT_LT(log_si_error(scene.shading, result.shading), 0.1 * log_si_error(scene.shading, constant.shading));
  // image = albedo x shading holds up to the fit residual.
  double residual = 0.0;
  for (std::size_t k = 0; k < scene.image.pixel_count(); ++k)
    for (int c = 0; c < 3; ++c)
      residual += std::abs(result.albedo.data()[3 * k + c] * result.shading.data()[k] - scene.image.data()[3 * k + c]);
  EXPECT_LT(residual / static_cast<double>(scene.image.size()), 0.01);
}

TEST(IntrinsicSolver, EveryLevelLowersTheEnergy) {
  IntrinsicProblem problem;
  problem.image = patches(80, 60).image;
  IntrinsicOptions options;
  options.trace_energy = true;
  const IntrinsicResult result = decompose(problem, options);
  ASSERT_EQ(result.summary.levels.size(), 5u);
  for (const LevelSummary& level : result.summary.levels) EXPECT_LT(level.energy_after.total, level.energy_before.total);
  EXPECT_LT(result.summary.final_energy.total, result.summary.initial_energy.total);
  EXPECT_EQ(result.summary.levels.back().width, 80);
  EXPECT_EQ(result.summary.levels.front().width, 5);
}

TEST(IntrinsicSolver, IsBitIdenticalForAnyThreadCount) {
  IntrinsicProblem problem;
  problem.image = patches(130, 70).image;
  auto solve = [&](int threads) {
    ScopedThreadCount scope(threads);
    return decompose(problem);
  };
  const IntrinsicResult one = solve(1), two = solve(2), three = solve(3);
  EXPECT_TRUE(std::equal(one.albedo.values().begin(), one.albedo.values().end(), two.albedo.values().begin()));
  EXPECT_TRUE(std::equal(one.shading.values().begin(), one.shading.values().end(), three.shading.values().begin()));
}

TEST(IntrinsicSolver, BlackSaturatedAndMaskedPixelsStayFinite) {
  Scene scene = patches(64, 48);
  IntrinsicProblem problem;
  problem.image = scene.image;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) problem.image(x, y, c) = 0.0f;  // black band
  for (int y = 20; y < 24; ++y)
    for (int x = 0; x < 30; ++x) problem.image(x, y, 0) = 1.0f;  // clipped red
  problem.mask = ImageF(64, 48, 1, 1.0f);
  for (int y = 40; y < 48; ++y)
    for (int x = 0; x < 64; ++x) problem.mask(x, y) = 0.0f;
  const IntrinsicResult result = decompose(problem);
  for (float v : result.albedo.values()) ASSERT_TRUE(std::isfinite(v));
  for (float v : result.shading.values()) ASSERT_TRUE(std::isfinite(v) && v > 0.0f);
  for (int x = 0; x < 64; ++x) {
    EXPECT_EQ(result.shading(x, 45), 1.0f);
    EXPECT_EQ(result.albedo(x, 45, 1), problem.image(x, 45, 1));
  }
  EXPECT_TRUE(std::isfinite(result.summary.final_energy.total));
  EXPECT_EQ(result.summary.termination.type, TerminationType::kConvergence);
}

TEST(IntrinsicSolver, NonFiniteInputPixelsAreSolvedAsBlackOnes) {
  IntrinsicProblem problem;
  problem.image = patches(64, 48).image;
  for (int c = 0; c < 3; ++c) problem.image(30, 20, c) = 0.0f;
  const IntrinsicResult black = decompose(problem);
  for (const float bad : {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN()}) {
    problem.image(30, 20, 1) = bad;
    const IntrinsicResult result = decompose(problem);
    // Not the same bits: on the coarser levels the pixel's 2x2 means are non-finite too, so
    // black, where a black pixel's are not. (An infinite pixel once ended at 4700x the energy.)
    EXPECT_NEAR(result.summary.final_energy.total, black.summary.final_energy.total,
                0.01 * black.summary.final_energy.total) << bad;
    for (const float v : result.albedo.values()) ASSERT_TRUE(std::isfinite(v)) << bad;
    for (const float v : result.shading.values()) ASSERT_TRUE(std::isfinite(v)) << bad;
    EXPECT_EQ(result.summary.termination.type, TerminationType::kConvergence);
    EXPECT_EQ(result.summary.non_finite_pixels, 1) << bad;
    EXPECT_NE(result.summary.brief().find("1 non-finite pixels read as black"), std::string::npos);
  }
  EXPECT_EQ(black.summary.non_finite_pixels, 0);
}

TEST(IntrinsicSolver, NormalisesTheAlbedoPercentileToOne) {
  IntrinsicProblem problem;
  problem.image = patches(64, 48).image;
  const IntrinsicResult result = decompose(problem);
  std::vector<float> max_channel;
  for (std::size_t k = 0; k < result.albedo.pixel_count(); ++k)
    max_channel.push_back(std::max({result.albedo.data()[3 * k], result.albedo.data()[3 * k + 1], result.albedo.data()[3 * k + 2]}));
  std::sort(max_channel.begin(), max_channel.end());
  EXPECT_NEAR(max_channel[static_cast<std::size_t>(0.99 * (max_channel.size() - 1))], 1.0f, 1e-4);
}

// A grey texture (one chromaticity, varying intensity) under smooth light: without strokes the
// texture is partly taken for shading; a constant-shading stroke over it removes that.
TEST(IntrinsicSolver, ConstantShadingStrokeFlattensShadingUnderIt) {
  const int w = 64, h = 48;
  IntrinsicProblem problem;
  problem.image = ImageF(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float texture = ((x / 4 + y / 4) % 2) ? 0.8f : 0.4f;
      const float light = 0.5f + 0.3f * static_cast<float>(x) / w;
      for (int c = 0; c < 3; ++c) problem.image(x, y, c) = texture * light * (0.6f + 0.1f * c);
    }
  auto shading_spread = [&](const IntrinsicResult& r) {
    double sum = 0, sum2 = 0;
    int n = 0;
    for (int y = 12; y < 36; ++y)
      for (int x = 16; x < 48; ++x) {
        const double v = std::log(r.shading(x, y));
        sum += v, sum2 += v * v, ++n;
      }
    return std::sqrt(sum2 / n - (sum / n) * (sum / n));
  };
  const double without = shading_spread(decompose(problem));
  problem.strokes = strokes::StrokeMap(w, h);
  problem.strokes.constraints = {{io::StrokeType::kConstantShading, Eigen::Vector3f::Zero()}};
  for (int y = 10; y < 38; ++y)
    for (int x = 14; x < 50; ++x) problem.strokes.id(x, y) = 1, problem.strokes.weight(x, y) = 1.0f;
  const double with = shading_spread(decompose(problem));
  EXPECT_LT(with, 0.2 * without) << with << " vs " << without;
}

TEST(IntrinsicSolver, RecolourStrokeSetsTheReflectance) {
  IntrinsicProblem problem;
  problem.image = patches(64, 48).image;
  problem.strokes = strokes::StrokeMap(64, 48);
  const Eigen::Vector3f target(0.1f, 0.6f, 0.3f);
  problem.strokes.constraints = {{io::StrokeType::kRecolor, target}};
  for (int y = 4; y < 16; ++y)
    for (int x = 4; x < 20; ++x) problem.strokes.id(x, y) = 1, problem.strokes.weight(x, y) = 1.0f;
  const IntrinsicResult result = decompose(problem);
  EXPECT_EQ(result.summary.scale_shift, 0.0);  // the recolour target fixes the scale
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(result.albedo(10, 10, c), target[c], 0.02f * target[c] + 1e-3f);
}

TEST(IntrinsicSolver, StabilisationPullsTowardsTheModel) {
  const Scene scene = patches(64, 48);
  IntrinsicProblem problem;
  problem.image = scene.image;
  problem.reflectance_model = ImageF(64, 48, 3);
  for (std::size_t k = 0; k < scene.albedo.size(); ++k) problem.reflectance_model.data()[k] = std::log(scene.albedo.data()[k]);
  problem.model_confidence = ImageF(64, 48, 1, 1.0f);
  const IntrinsicResult result = decompose(problem);
  double worst = 0.0;
  for (std::size_t k = 0; k < scene.albedo.size(); ++k)
    worst = std::max(worst, static_cast<double>(std::abs(result.log.r[k % 3][k / 3] - problem.reflectance_model.data()[k])));
  EXPECT_LT(worst, 0.05);
}

TEST(IntrinsicSolver, RejectsBadInput) {
  IntrinsicProblem problem;
  problem.image = ImageF(8, 8, 1);
  EXPECT_THROW(decompose(problem), InvalidArgument);
  problem.image = ImageF(8, 8, 3, 0.5f);
  problem.mask = ImageF(4, 4, 1, 1.0f);
  EXPECT_THROW(decompose(problem), InvalidArgument);
  IntrinsicOptions options;
  options.p = 3.0f;
  try {
    options.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("IntrinsicOptions.p"), std::string::npos);
  }
}

}  // namespace
}  // namespace intrinsic::solver
