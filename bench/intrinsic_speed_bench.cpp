// Speed of the single-image solver: median time per frame over the rendered room's frames at
// 320x240 and 640x480 with 1 and 2 threads, and the final energy reached by the default
// schedule and by cheaper ones (energy against time).
//
//   bench_intrinsic_speed --data DIR [--frames N] [--sizes 320x240,640x480] [--threads 1,2]
//                         [--schedules]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "bench_data.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/pyramid.hpp"
#include "intrinsic/core/statistics.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"

namespace fs = std::filesystem;
using namespace intrinsic;

namespace {

struct Run {
  double median_ms = 0.0;
  double median_energy = 0.0;
};

Run run(const std::vector<ImageF>& frames, const solver::IntrinsicOptions& options) {
  solver::IntrinsicSolver solver(options);
  std::vector<double> ms, energy;
  solver::IntrinsicProblem problem;
  solver::IntrinsicResult result;
  problem.image = frames.front();
  solver.solve(problem, result);  // warm-up: thread pool, page faults of the first allocations
  for (const ImageF& frame : frames) {
    problem.image = frame;
    solver.solve(problem, result);
    ms.push_back(1000.0 * result.summary.total_seconds);
    energy.push_back(result.summary.final_energy.total);
  }
  return {median(ms), median(energy)};
}

}  // namespace

int main(int argc, char** argv) {
  fs::path data;
  constexpr const char* kUsage =
      "usage: bench_intrinsic_speed --data DIR [--frames N] [--sizes 320x240,640x480] [--threads 1,2]\n"
      "                             [--schedules]\n"
      "--data DIR: a data folder holding synth-room/rgb/<t>.png (the rendered room's 640x480 frames).\n";
  int frame_count = 20;
  std::vector<std::string> sizes = {"320x240", "640x480"}, threads = {"1", "2"};
  bool schedules = false;
  solver::IntrinsicOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--data" && i + 1 < argc) data = argv[++i];
    else if (arg == "--help" || arg == "-h") return print_usage(kUsage);
    else if (arg == "--frames" && i + 1 < argc) frame_count = std::atoi(argv[++i]);
    else if (arg == "--sizes" && i + 1 < argc) sizes = split_commas(argv[++i]);
    else if (arg == "--threads" && i + 1 < argc) threads = split_commas(argv[++i]);
    else if (arg == "--schedules") schedules = true;
    else {
      std::fprintf(stderr, "bench_intrinsic_speed: unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  if (!check_data_folder("bench_intrinsic_speed", data, {"synth-room/rgb"})) return 2;
  std::vector<fs::path> paths;
  for (const auto& entry : fs::directory_iterator(data / "synth-room" / "rgb")) paths.push_back(entry.path());
  std::sort(paths.begin(), paths.end());
  if (static_cast<int>(paths.size()) > frame_count) paths.resize(static_cast<std::size_t>(frame_count));
  std::vector<ImageF> full;
  for (const fs::path& p : paths) full.push_back(io::read_rgb(p));

  std::printf("solver options: %s\n%zu frames of synth-room\n\n", options.to_string().c_str(), full.size());
  std::printf("| size | threads | median ms/frame | median final energy |\n|---|---|---|---|\n");
  for (const std::string& size : sizes) {
    const int w = std::atoi(size.c_str()), h = std::atoi(size.substr(size.find('x') + 1).c_str());
    std::vector<ImageF> frames;
    for (const ImageF& f : full) frames.push_back(f.width() == w ? f : resize_area(f, w, h));
    for (const std::string& t : threads) {
      set_thread_count(std::atoi(t.c_str()));
      const Run r = run(frames, options);
      std::printf("| %s | %s | %.1f | %.6g |\n", size.c_str(), t.c_str(), r.median_ms, r.median_energy);
      std::fflush(stdout);
    }
    if (!schedules) continue;
    std::printf("\nenergy against time at %s, %s threads (tile 256: few large sub-domains, close to one "
                "global PCG as in the paper):\n\n| levels | IRLS | PCG | tile | median ms | median final energy |\n"
                "|---|---|---|---|---|---|\n",
                size.c_str(), threads.back().c_str());
    struct Schedule { int levels, irls, pcg, tile; };
    for (const Schedule s : {Schedule{5, 1, 7, 32}, Schedule{5, 2, 7, 32}, Schedule{5, 3, 7, 32}, Schedule{5, 5, 7, 32},
                             Schedule{5, 7, 7, 32}, Schedule{5, 7, 3, 32}, Schedule{5, 3, 3, 32}, Schedule{3, 7, 7, 32},
                             Schedule{5, 14, 7, 32}, Schedule{5, 7, 14, 32}, Schedule{5, 30, 30, 32},
                             Schedule{5, 7, 7, 256}, Schedule{5, 7, 14, 256}, Schedule{5, 30, 30, 256}}) {
      solver::IntrinsicOptions o = options;
      o.levels = s.levels;
      o.irls_iterations = s.irls;
      o.pcg_iterations = s.pcg;
      o.tile_size = s.tile;
      const Run r = run(frames, o);
      std::printf("| %d | %d | %d | %d | %.1f | %.6g |\n", s.levels, s.irls, s.pcg, s.tile, r.median_ms, r.median_energy);
      std::fflush(stdout);
    }
  }
  return 0;
}
