#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/solver/intrinsic_energy.hpp"
#include "quadratic_system.hpp"

namespace intrinsic::solver {
namespace {

// A random image with a constant-shading stroke, so that strokes enter the system.
IntrinsicProblem random_problem(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.05f, 0.95f);
  IntrinsicProblem problem;
  problem.image = ImageF(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) problem.image(x, y, c) = u(rng);
  problem.strokes = strokes::StrokeMap(w, h);
  problem.strokes.constraints.push_back({io::StrokeType::kConstantShading, Eigen::Vector3f::Zero()});
  for (int y = 3; y < 11; ++y)
    for (int x = 5; x < 14; ++x) problem.strokes.id(x, y) = 1, problem.strokes.weight(x, y) = 0.5f;
  return problem;
}

// The largest difference between two solutions, relative to the largest value.
double relative_difference(const LogLayers& a, const LogLayers& b) {
  double difference = 0.0, scale = 0.0;
  auto compare = [&](const std::vector<float>& u, const std::vector<float>& v) {
    for (std::size_t k = 0; k < u.size(); ++k) {
      difference = std::max(difference, static_cast<double>(std::abs(u[k] - v[k])));
      scale = std::max(scale, static_cast<double>(std::abs(u[k])));
    }
  };
  for (int c = 0; c < 3; ++c) compare(a.r[c], b.r[c]);
  compare(a.s, b.s);
  return difference / scale;
}

// The tile solve runs on AVX2 or on the baseline. Each pixel's arithmetic is the same on both;
// only the CG's dot products add their lanes in another order (8 against 4), which changes the
// step lengths, and through them the iterates, by float rounding. Measured (GCC 12): 8e-8 of
// the largest unknown after 1 sweep, 2.4e-7 after 30, i.e. 1 to 2 float ulps; allowed 2e-6.
// Zero would mean that one path ran twice. Tiles of 8 on a 45 x 37 grid, shifted by 3 more at
// each sweep, give partial tiles and rows that are no multiple of either vector width.
TEST(SchwarzSweep, Avx2AndBaselinePathsAgreeToRounding) {
  if (!intrinsic::detail::use_avx2()) GTEST_SKIP() << "the AVX2 path is not taken on this machine";
  constexpr int kWidth = 45, kHeight = 37;
  const IntrinsicOptions options;
  const IntrinsicEnergy energy(random_problem(kWidth, kHeight, 7), options);
  LogLayers start(kWidth, kHeight);
  for (int c = 0; c < 3; ++c) start.r[c] = energy.log_image()[c];
  detail::QuadraticSystem system;
  detail::assemble(energy, start, energy.optimal_auxiliaries(start), system);
  auto sweep = [&](int sweeps) {
    detail::PaddedLayers unknowns;
    unknowns.load(start);
    for (int k = 0; k < sweeps; ++k) detail::schwarz_sweep(system, unknowns, 8, 7, 3 * k);
    LogLayers x;
    unknowns.store(x);
    return x;
  };
  for (const int sweeps : {1, 30}) {
    const LogLayers avx2 = sweep(sweeps);
    const LogLayers baseline = [&] {
      const intrinsic::detail::ScopedBaselineIsa scoped;
      return sweep(sweeps);
    }();
    const double difference = relative_difference(avx2, baseline);
    EXPECT_LT(difference, 2e-6) << sweeps << " sweeps";
    EXPECT_GT(difference, 0.0) << sweeps << " sweeps";
  }
}

}  // namespace
}  // namespace intrinsic::solver
