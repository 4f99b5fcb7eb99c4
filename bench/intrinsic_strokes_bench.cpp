// Effect of a constant-shading stroke (Meka et al. 2017, Fig. 6): on the rendered room's first
// frame, a stroke covering the textured poster on the back wall (under smooth light) should
// flatten the shading there (standard deviation of log-shading inside the stroke) without
// worsening the albedo elsewhere (si-MSE and LMSE of albedo outside the stroke).
//
//   bench_intrinsic_strokes --data DIR [--inset F]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "bench_data.hpp"
#include "intrinsic/core/camera.hpp"
#include "intrinsic/eval/decomposition_errors.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/solver/intrinsic_solver.hpp"
#include "intrinsic/strokes/rasterize.hpp"

namespace fs = std::filesystem;
using namespace intrinsic;

namespace {

// Standard deviation of log(shading) over the pixels where `where` is non-zero.
double log_std(const ImageF& shading, const ImageF& where, int channel = 0) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::size_t k = 0; k < where.pixel_count(); ++k) {
    if (where.data()[k] <= 0.0f) continue;
    const double v = std::log(std::max(1e-6f, shading.data()[k * shading.channels() + channel]));
    sum += v;
    sum2 += v * v;
    ++n;
  }
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

}  // namespace

int main(int argc, char** argv) {
  fs::path data;
  constexpr const char* kUsage =
      "usage: bench_intrinsic_strokes --data DIR [--inset F]\n"
      "--data DIR: a data folder holding synth-room/ (the rendered room in TUM layout: rgb/, depth/,\n"
      "  groundtruth.txt, camera.json; albedo/<t>.exr and shading/<t>.exr for frame 0).\n";
  double inset = 0.1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--data" && i + 1 < argc) data = argv[++i];
    else if (arg == "--help" || arg == "-h") return print_usage(kUsage);
    else if (arg == "--inset" && i + 1 < argc) inset = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "bench_intrinsic_strokes: unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  if (!check_data_folder("bench_intrinsic_strokes", data, {"synth-room"})) return 2;
  const fs::path room = data / "synth-room";
  const io::RgbdSequence sequence = io::RgbdSequence::open(room);
  const io::RgbdFrameInfo& frame = sequence.frames().front();
  const PinholeCamera& camera = sequence.camera();

  // The poster (scene_info.json): the plane y = 2.39, x in [-1.6, 0], z in [0.95, 2.05]; the
  // stroke covers it shrunk by `inset` of its size on every side.
  const double x0 = -1.6 + 1.6 * inset, x1 = 0.0 - 1.6 * inset;
  const double z0 = 0.95 + 1.1 * inset, z1 = 2.05 - 1.1 * inset;
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantShading;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      // Intersect the pixel's ray with the poster plane.
      const Eigen::Vector3d ray_world = frame.world_from_camera->rotation() * camera.ray(static_cast<float>(u), static_cast<float>(v)).cast<double>();
      const Eigen::Vector3d origin = frame.world_from_camera->translation();
      const double t = (2.39 - origin.y()) / ray_world.y();
      if (t <= 0) continue;
      const Eigen::Vector3d p = origin + t * ray_world;
      if (p.x() > x0 && p.x() < x1 && p.z() > z0 && p.z() < z1) stroke.pixels.emplace_back(u, v);
    }

  const ImageF image = io::read_rgb(frame.color_path);
  const ImageF truth_albedo = io::read_rgb(room / "albedo" / (frame.name + ".exr"));
  const ImageF truth_shading = io::read_rgb(room / "shading" / (frame.name + ".exr"));
  solver::IntrinsicOptions options;
  solver::IntrinsicProblem plain;
  plain.image = image;
  solver::IntrinsicProblem guided = plain;
  guided.strokes = strokes::rasterize({stroke}, image.width(), image.height());

  ImageF inside(image.width(), image.height(), 1, 0.0f), outside(image.width(), image.height(), 1, 1.0f);
  for (std::size_t k = 0; k < inside.pixel_count(); ++k)
    if (guided.strokes.id.data()[k] > 0) inside.data()[k] = 1.0f, outside.data()[k] = 0.0f;

  std::printf("stroke: %zu pixels on the poster (inset %.2f)\nsolver options: %s\n\n", stroke.pixels.size(), inset,
              options.to_string().c_str());
  std::printf("| | std log-shading in stroke | albedo si-MSE outside | albedo LMSE outside | %s |\n|---|---|---|---|---|\n", "ms");
  std::printf("| ground truth | %.4f | | | |\n", log_std(truth_shading, inside, 1));
  for (const bool with_stroke : {false, true}) {
    const solver::IntrinsicResult r = solver::decompose(with_stroke ? guided : plain, options);
    const eval::DecompositionErrors e = eval::evaluate_decomposition(truth_albedo, truth_shading, r.albedo, r.shading, outside);
    std::printf("| %s | %.4f | %.5f | %.4f | %.0f |\n", with_stroke ? "with stroke" : "without stroke", log_std(r.shading, inside),
                e.albedo_si_mse, e.lmse.albedo_lmse, 1000.0 * r.summary.total_seconds);
  }
  return 0;
}
