// Two kernels of the per-photo illumination solve that CG's every iteration runs, on one thread:
// - the grid-stencil product (lib/collection/grid_stencil.hpp) at 640x480, its AVX2 path against
//   its baseline (SSE2) path;
// - the preconditioner's coarse-grid solve (SinglePrecisionFactor, lib/collection/spd_solve.hpp)
//   on the coarse grid of a 640x480 photo, its three channels together against one at a time.
// Run with --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true
// --benchmark_report_aggregates_only=true for medians that the machine's slow phases touch alike.
#include <benchmark/benchmark.h>

#include <array>
#include <optional>
#include <random>
#include <vector>

#include "grid_stencil.hpp"
#include "intrinsic/core/lanes.hpp"
#include "spd_solve.hpp"

namespace {

using intrinsic::collection::detail::CholeskyFactor;
using intrinsic::collection::detail::galerkin_coarse_matrix;
using intrinsic::collection::detail::GridStencil;
using intrinsic::collection::detail::matting_laplacian_stencil;
using intrinsic::collection::detail::SinglePrecisionFactor;
using intrinsic::collection::detail::SparseLower;

// Args: 1 for the AVX2 path (where the CPU has it), 0 for the baseline.
template <typename Scalar, int K>
void BM_StencilProduct(benchmark::State& state) {
  const bool avx2 = state.range(0) != 0;
  if (avx2 && !intrinsic::detail::use_avx2()) {
    state.SkipWithError("the AVX2 path is not taken on this machine");
    return;
  }
  std::optional<intrinsic::detail::ScopedBaselineIsa> baseline;
  if (!avx2) baseline.emplace();
  constexpr int kWidth = 640, kHeight = 480;
  GridStencil<Scalar> stencil(kWidth, kHeight);
  std::mt19937 random(1);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int s = 0; s < GridStencil<Scalar>::kSlots; ++s)
    for (std::int64_t i = 0; i < stencil.pixels(); ++i) stencil.coefficient(s, i) = static_cast<Scalar>(uniform(random));
  std::vector<double> x(static_cast<std::size_t>(stencil.pixels()) * K), y(x.size());
  for (double& v : x) v = uniform(random);
  for (auto _ : state) {
    stencil.template multiply_rows<K>(x.data(), y.data(), 0, kHeight, false);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["pixels/s"] =
      benchmark::Counter(static_cast<double>(stencil.pixels()), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_StencilProduct<double, 3>)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The coarse-grid matrix of a 640x480 photo's preconditioner (nodes every 8 pixels, 4
// unknowns per node): the Galerkin product of the matting Laplacian of a random RGB guide plus
// the grey term's diagonal (weight 10⁻³).
SparseLower coarse_grid_matrix() {
  constexpr int kWidth = 640, kHeight = 480, kSpacing = 8;
  std::mt19937 random(5);
  std::uniform_real_distribution<float> uniform(0.1f, 0.9f);
  intrinsic::ImageF guide(kWidth, kHeight, 3);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      for (int c = 0; c < 3; ++c) guide(x, y, c) = uniform(random);
  GridStencil<double> stencil = matting_laplacian_stencil(guide, 1e-6);
  stencil.add_to_diagonal(1e-3);
  return galerkin_coarse_matrix(stencil, guide, kSpacing);
}

// Args: 1 to solve the three right-hand sides together, 0 one at a time.
void BM_CoarseSolve(benchmark::State& state) {
  const bool together = state.range(0) != 0;
  const SparseLower lower = coarse_grid_matrix();
  CholeskyFactor factor(CholeskyFactor::Ordering::kNestedDissection);
  factor.factorize(lower);
  const SinglePrecisionFactor single(factor);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const Eigen::MatrixXd b = Eigen::MatrixXd::NullaryExpr(lower.rows(), 3, [&] { return uniform(random); });
  Eigen::MatrixXd x;
  std::array<Eigen::MatrixXd, 3> columns;
  for (auto _ : state) {
    if (together) {
      x = b;
      single.solve(x);
      benchmark::DoNotOptimize(x.data());
    } else {
      for (int c = 0; c < 3; ++c) {
        columns[static_cast<std::size_t>(c)] = b.col(c);
        single.solve(columns[static_cast<std::size_t>(c)]);
        benchmark::DoNotOptimize(columns[static_cast<std::size_t>(c)].data());
      }
    }
  }
}

BENCHMARK(BM_CoarseSolve)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
