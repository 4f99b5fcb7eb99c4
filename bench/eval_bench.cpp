// Timings of the eval metrics at VGA size: bench_eval [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>

#include "intrinsic/core/parallel.hpp"
#include "intrinsic/eval/lmse.hpp"
#include "intrinsic/eval/temporal_stability.hpp"

namespace {

using namespace intrinsic;

ImageF pattern(int width, int height, int channels, float phase) {
  ImageF image(width, height, channels);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < channels; ++c)
        image(x, y, c) = 0.5f + 0.4f * std::sin(0.05f * x + 0.07f * y + phase + static_cast<float>(c));
  return image;
}

void BM_MitScore(benchmark::State& state) {
  const ImageF albedo = pattern(640, 480, 3, 0.0f), shading = pattern(640, 480, 1, 1.0f);
  const ImageF predicted_albedo = pattern(640, 480, 3, 0.2f), predicted_shading = pattern(640, 480, 3, 1.3f);
  for (auto _ : state)
    benchmark::DoNotOptimize(eval::mit_score(albedo, shading, predicted_albedo, predicted_shading));
}
BENCHMARK(BM_MitScore)->Unit(benchmark::kMillisecond);

// One frame pair: a camera sliding 2 cm along a plane 2 m away.
void BM_TemporalStabilityPair(benchmark::State& state) {
  const ScopedThreadCount threads(static_cast<int>(state.range(0)));
  const PinholeCamera camera{640, 480, 525.0f, 525.0f, 319.5f, 239.5f};
  std::vector<eval::SequenceFrame> frames(2);
  for (int f = 0; f < 2; ++f) {
    frames[f].albedo = pattern(640, 480, 3, 0.1f * f);
    frames[f].depth = ImageF(640, 480, 1, 2.0f);
    frames[f].world_from_camera = Rigid3f(Eigen::Translation3f(0.02f * f, 0.0f, 0.0f));
  }
  for (auto _ : state) benchmark::DoNotOptimize(eval::temporal_stability(frames, camera));
}
BENCHMARK(BM_TemporalStabilityPair)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace
