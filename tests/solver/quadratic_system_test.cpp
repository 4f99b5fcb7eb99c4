#include "quadratic_system.hpp"

#include <gtest/gtest.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <random>

#include "intrinsic/core/lanes.hpp"
#include "intrinsic/core/parallel.hpp"

#include "intrinsic/solver/intrinsic_energy.hpp"

namespace intrinsic::solver {
namespace {

// A small random problem: two-colour blocks under a smooth ramp, with a shading stroke.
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
  for (int y = 2; y < 6; ++y)
    for (int x = 2; x < 6; ++x) problem.strokes.id(x, y) = 1, problem.strokes.weight(x, y) = 0.5f;
  return problem;
}

// The system as an explicit sparse matrix, unknown order (pixel, channel).
Eigen::SparseMatrix<double> to_sparse(const detail::QuadraticSystem& sys, Eigen::VectorXd& b) {
  const int w = sys.grid.width, h = sys.grid.height;
  const int n = w * h;
  // Coefficients at pixel k = x + y w, unpadded.
  struct Unpadded {
    const detail::QuadraticSystem& sys;
    int w;
    float operator()(const std::vector<float>& plane, int k) const { return plane[sys.grid.index(k % w, k / w)]; }
  } at{sys, w};
  std::vector<Eigen::Triplet<double>> t;
  b.resize(4 * n);
  for (int k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) {
      for (int d = 0; d < 3; ++d) t.emplace_back(4 * k + c, 4 * k + d, at(sys.beta, k) * ((c == d ? 1.0 : 0.0) - 1.0 / 3.0));
      t.emplace_back(4 * k + c, 4 * k + c, at(sys.alpha, k));
      t.emplace_back(4 * k + c, 4 * k + 3, at(sys.m, k));
      t.emplace_back(4 * k + 3, 4 * k + c, at(sys.m, k));
    }
    t.emplace_back(4 * k + 3, 4 * k + 3, at(sys.gamma, k));
    for (int c = 0; c < 4; ++c) b[4 * k + c] = at(sys.rhs[c], k);
    const int x = k % w, y = k / w;
    auto edge = [&](int j, double ar, double as) {
      for (int c = 0; c < 3; ++c) t.emplace_back(4 * k + c, 4 * j + c, -ar), t.emplace_back(4 * j + c, 4 * k + c, -ar);
      t.emplace_back(4 * k + 3, 4 * j + 3, -as);
      t.emplace_back(4 * j + 3, 4 * k + 3, -as);
    };
    if (x + 1 < w) edge(k + 1, at(sys.ar_right, k), at(sys.as_right, k));
    if (y + 1 < h) edge(k + w, at(sys.ar_down, k), at(sys.as_down, k));
  }
  Eigen::SparseMatrix<double> a(4 * n, 4 * n);
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

TEST(SchwarzSweep, LowersTheQuadraticAndConvergesToTheDirectSolution) {
  IntrinsicOptions options;
  const IntrinsicProblem problem = random_problem(23, 17, 3);
  const IntrinsicEnergy energy(problem, options);
  LogLayers x(23, 17);
  for (int c = 0; c < 3; ++c) x.r[c] = energy.log_image()[c];
  detail::QuadraticSystem system;
  detail::assemble(energy, x, energy.optimal_auxiliaries(x), system);

  Eigen::VectorXd b;
  const Eigen::SparseMatrix<double> a = to_sparse(system, b);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> direct(a);
  ASSERT_EQ(direct.info(), Eigen::Success);
  const Eigen::VectorXd exact = direct.solve(b);
  const double minimum = 0.5 * exact.dot(a * exact) - b.dot(exact);

  detail::PaddedLayers unknowns;
  unknowns.load(x);
  double previous = detail::quadratic_value(system, unknowns);
  for (int sweep = 0; sweep < 200; ++sweep) {
    detail::schwarz_sweep(system, unknowns, 8, 7, sweep % 3);
    const double value = detail::quadratic_value(system, unknowns);
    EXPECT_LE(value, previous + 1e-6 * std::abs(previous)) << "sweep " << sweep;
    previous = value;
  }
  EXPECT_NEAR(previous, minimum, 1e-5 * std::abs(minimum));
  unknowns.store(x);
  double worst = 0.0;
  for (int k = 0; k < 23 * 17; ++k) {
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(x.r[c][k] - exact[4 * k + c]));
    worst = std::max(worst, std::abs(x.s[k] - exact[4 * k + 3]));
  }
  EXPECT_LT(worst, 1e-3);
}

TEST(SchwarzSweep, IsIndependentOfTheThreadCount) {
  IntrinsicOptions options;
  const IntrinsicProblem problem = random_problem(40, 30, 5);
  const IntrinsicEnergy energy(problem, options);
  auto run = [&](int threads) {
    ScopedThreadCount scope(threads);
    LogLayers x(40, 30);
    detail::QuadraticSystem system;
    detail::assemble(energy, x, energy.optimal_auxiliaries(x), system);
    detail::PaddedLayers unknowns;
    unknowns.load(x);
    detail::schwarz_sweep(system, unknowns, 8, 5);
    unknowns.store(x);
    return x;
  };
  const LogLayers one = run(1), two = run(2);
  EXPECT_EQ(one.s, two.s);
  EXPECT_EQ(one.r[1], two.r[1]);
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
// the largest unknown after 1 sweep, 1.6e-7 after 30, i.e. 1 to 2 float ulps; allowed 2e-6.
// Zero is possible too: Clang under AddressSanitizer vectorises neither path. Tiles of 8 on a 45 x 37 grid, shifted by 3 more at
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
      EXPECT_FALSE(intrinsic::detail::use_avx2()) << "the baseline path is not taken";
      return sweep(sweeps);
    }();
    EXPECT_LT(relative_difference(avx2, baseline), 2e-6) << sweeps << " sweeps";
  }
}

}  // namespace
}  // namespace intrinsic::solver
