// The per-photo illumination solve's grid-stencil product (lib/collection/grid_stencil.hpp), the
// operator that CG and its preconditioner apply on every iteration, at 640x480 on one thread:
// its AVX2 path against its baseline (SSE2) path. Run with --benchmark_repetitions=9
// --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true for
// medians that the machine's slow phases touch alike.
#include <benchmark/benchmark.h>

#include <optional>
#include <random>
#include <vector>

#include "grid_stencil.hpp"
#include "intrinsic/core/lanes.hpp"

namespace {

using intrinsic::collection::detail::GridStencil;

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
  state.counters["pixels/s"] = benchmark::Counter(static_cast<double>(stencil.pixels()), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_StencilProduct<float, 3>)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StencilProduct<double, 3>)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StencilProduct<float, 1>)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
