// Rendering speed of the synth presets at 640x480 (target: under 0.5 s a frame on the 2-core
// development machine). Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// for medians.
#include <benchmark/benchmark.h>

#include "intrinsic/core/parallel.hpp"
#include "intrinsic/synth/presets.hpp"
#include "intrinsic/synth/render.hpp"

namespace {

using namespace intrinsic;
using namespace intrinsic::synth;

void report(benchmark::State& state, const PinholeCamera& camera) {
  state.counters["pixels/s"] =
      benchmark::Counter(static_cast<double>(camera.width) * camera.height, benchmark::Counter::kIsIterationInvariantRate);
}

// Args: threads.
void BM_RenderRoom(benchmark::State& state) {
  const ScopedThreadCount threads(static_cast<int>(state.range(0)));
  const Scene scene = room_scene();
  const Lighting lighting = room_lighting();
  const PinholeCamera camera = room_camera(640, 480);
  const Rigid3d pose = room_trajectory(1)[0];
  for (auto _ : state) benchmark::DoNotOptimize(render(scene, lighting, camera, pose));
  report(state, camera);
}

// Args: view (0-4: morning, noon, afternoon, sunset, overcast), threads.
void BM_RenderFacade(benchmark::State& state) {
  const ScopedThreadCount threads(static_cast<int>(state.range(1)));
  const Scene scene = facade_scene();
  const CollectionView view = facade_views(5)[static_cast<std::size_t>(state.range(0))];
  const PinholeCamera camera = facade_camera(640, 480);
  state.SetLabel(view.lighting_kind);
  for (auto _ : state) benchmark::DoNotOptimize(render(scene, view.lighting, camera, view.world_from_camera));
  report(state, camera);
}

BENCHMARK(BM_RenderRoom)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFacade)
    ->ArgNames({"view", "threads"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
