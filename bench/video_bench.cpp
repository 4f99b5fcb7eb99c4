// Intrinsic video benchmark on the rendered room (ground-truth albedo, shading, depth, poses):
// the two-pass loop of intrinsic-rgbd with reflectance fusion against every frame decomposed on
// its own (--no-fusion), scored by temporal reflectance stability, albedo errors against the
// truth, the fused mesh's vertex albedo, a constant-shading stroke drawn on one frame over the
// colour chart (a textured surface) and the time of every stage.
//
//   video_bench --data DIR/synth-room [--frames 40] [--width 640] [--threads 2]
//               [--poses groundtruth|track] [--json out.json]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "bench_data.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/statistics.hpp"
#include "intrinsic/core/pyramid.hpp"
#include "intrinsic/eval/decomposition_errors.hpp"
#include "intrinsic/eval/temporal_stability.hpp"
#include "intrinsic/io/image_io.hpp"
#include "intrinsic/io/rgbd_sequence.hpp"
#include "intrinsic/video/intrinsic_video.hpp"
#include "intrinsic/video/offline.hpp"
#include "intrinsic/video/video_summary.hpp"

namespace {

using namespace intrinsic;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

struct Frames {
  PinholeCamera camera;
  std::vector<ImageF> color, depth, albedo, shading;
  std::vector<Rigid3f> truth;
};

// Half size: colour, albedo, shading by 2x2 means; depth by the mean of four valid samples
// within 3% of each other, else 0 (no mixed depths across edges).
ImageF half_depth(const ImageF& depth) {
  ImageF out(depth.width() / 2, depth.height() / 2, 1, 0.0f);
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      const float d[4] = {depth(2 * x, 2 * y), depth(2 * x + 1, 2 * y), depth(2 * x, 2 * y + 1), depth(2 * x + 1, 2 * y + 1)};
      const float low = *std::min_element(d, d + 4), high = *std::max_element(d, d + 4);
      if (low > 0.0f && high - low <= 0.03f * low) out(x, y) = 0.25f * (d[0] + d[1] + d[2] + d[3]);
    }
  return out;
}

Frames load(const fs::path& folder, int count, int width) {
  const io::RgbdSequence sequence = io::RgbdSequence::open(folder);
  Frames out;
  out.camera = sequence.camera();
  const int halvings = width >= out.camera.width ? 0 : width * 2 >= out.camera.width ? 1 : 2;
  for (int h = 0; h < halvings; ++h) out.camera = out.camera.downsampled();
  const auto n = std::min<std::size_t>(static_cast<std::size_t>(count), sequence.size());
  for (std::size_t i = 0; i < n; ++i) {
    const io::RgbdFrameInfo& info = sequence.frames()[i];
    io::RgbdFrame frame = sequence.load(i);
    // The truth is kept for every 5th frame only (TRIMMED.md): empty images elsewhere.
    const fs::path albedo_path = folder / "albedo" / (info.name + ".exr");
    ImageF albedo, shading;
    if (fs::exists(albedo_path)) {
      albedo = io::read_rgb(albedo_path);
      shading = io::read_rgb(folder / "shading" / (info.name + ".exr"));
    }
    for (int h = 0; h < halvings; ++h) {
      frame.color = downsample(frame.color, PyramidFilter::kBox);
      frame.depth = half_depth(frame.depth);
      if (!albedo.empty()) albedo = downsample(albedo, PyramidFilter::kBox);
      if (!shading.empty()) shading = downsample(shading, PyramidFilter::kBox);
    }
    out.color.push_back(std::move(frame.color));
    out.depth.push_back(std::move(frame.depth));
    out.albedo.push_back(std::move(albedo));
    out.shading.push_back(std::move(shading));
    out.truth.push_back(info.world_from_camera.value().cast<float>());
  }
  return out;
}

struct Run {
  std::vector<video::FrameResult> frames;  // the last pass
  std::vector<video::FrameResult> first_pass_timing;  // pass 1, images dropped
  volume::TriangleMesh mesh;
  std::vector<video::StrokeResult> strokes;
  // The fused model's albedo seen from the frames with truth (exp of the ray-cast
  // log-reflectance; the frame's own albedo where the model has none).
  std::vector<ImageF> model_albedo;
};

video::FrameResult without_images(video::FrameResult frame) {
  frame.decomposition.albedo = ImageF();
  frame.decomposition.shading = ImageF();
  frame.decomposition.log = {};
  frame.confidence = ImageF();
  return frame;
}

// intrinsic-rgbd's two passes (video::decompose_sequence), keeping pass 2's frames and pass 1's
// timings.
Run run_video(const Frames& frames, const video::VideoOptions& options, bool track,
              const std::vector<io::Stroke>& strokes) {
  Run run;
  video::IntrinsicVideo video(frames.camera, options, frames.truth.front());
  auto load = [&](std::size_t i) {
    return std::optional<video::RgbdInput>(video::RgbdInput{
        frames.color[i], frames.depth[i], track ? std::nullopt : std::optional<Rigid3f>(frames.truth[i])});
  };
  video::SequenceCallbacks callbacks;
  callbacks.frame_done = [&](int pass, std::size_t, const video::RgbdInput&, const video::FrameResult& result) {
    if (pass == 1)
      run.first_pass_timing.push_back(without_images(result));
    else
      run.frames.push_back(result);
  };
  const video::SequenceResult passes = video::decompose_sequence(video, frames.color.size(), load, strokes, callbacks);
  run.strokes = passes.strokes;
  const std::vector<std::optional<Rigid3f>>& poses = passes.poses;  // every frame is read
  run.mesh = video.mesh();
  for (std::size_t i = 0; i < frames.color.size(); ++i) {
    if (frames.albedo[i].empty()) {
      run.model_albedo.emplace_back();
      continue;
    }
    const volume::RaycastResult model = video.render(*poses[i]);
    ImageF albedo = run.frames[i].decomposition.albedo;
    for (std::size_t k = 0; k < albedo.pixel_count(); ++k)
      if (model.reflectance_weight.data()[k] > 0.0f)
        for (int c = 0; c < 3; ++c) albedo.data()[3 * k + c] = std::exp(model.log_reflectance.data()[3 * k + c]);
    run.model_albedo.push_back(std::move(albedo));
  }
  return run;
}

json stability(const Frames& frames, const Run& run) {
  std::vector<eval::SequenceFrame> sequence;
  for (std::size_t i = 0; i < frames.color.size(); ++i)
    sequence.push_back({run.frames[i].decomposition.albedo, frames.depth[i], frames.truth[i], {}});
  const eval::TemporalStability result = eval::temporal_stability(sequence, frames.camera);
  return {{"raw_mean", result.raw.mean}, {"raw_median", result.raw.median}, {"aligned_mean", result.scale_aligned.mean},
          {"aligned_median", result.scale_aligned.median}, {"correspondences", result.raw.count}};
}

json albedo_errors(const Frames& frames, const Run& run) {
  std::vector<double> lmse, si_mse;
  for (std::size_t i = 0; i < frames.color.size(); ++i) {
    if (frames.albedo[i].empty()) continue;
    const eval::DecompositionErrors e = eval::evaluate_decomposition(
        frames.albedo[i], frames.shading[i], run.frames[i].decomposition.albedo, run.frames[i].decomposition.shading);
    lmse.push_back(e.lmse.albedo_lmse);
    si_mse.push_back(e.albedo_si_mse);
  }
  std::vector<double> model_lmse;
  for (std::size_t i = 0; i < frames.color.size(); ++i) {
    if (frames.albedo[i].empty()) continue;
    model_lmse.push_back(eval::evaluate_decomposition(frames.albedo[i], frames.shading[i], run.model_albedo[i],
                                                      run.frames[i].decomposition.shading)
                             .lmse.albedo_lmse);
  }
  return {{"frames_with_truth", lmse.size()}, {"albedo_lmse_median", median(lmse)},
          {"albedo_si_mse_median", median(si_mse)}, {"model_albedo_lmse_median", median(model_lmse)}};
}

// The fused mesh's vertex albedo against the ground truth seen at the vertex in the first frame
// that sees it unoccluded: mean |log fused - log truth - offset_c| over vertices and channels,
// with one log offset per channel (albedo's global scale is free).
json mesh_albedo(const Frames& frames, const Run& run) {
  const volume::TriangleMesh& mesh = run.mesh;
  std::vector<std::array<double, 6>> pairs;  // fused log rgb, truth log rgb
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (mesh.reflectance_weight.empty() || mesh.reflectance_weight[v] <= 0.0f) continue;
    for (std::size_t i = 0; i < frames.color.size(); ++i) {
      if (frames.albedo[i].empty()) continue;
      const Eigen::Vector3f p = frames.truth[i].inverse() * mesh.positions[v];
      if (p.z() <= 0.0f) continue;
      const Eigen::Vector2f px = frames.camera.project(p);
      const int x = static_cast<int>(std::lround(px.x())), y = static_cast<int>(std::lround(px.y()));
      if (!frames.depth[i].contains(x, y)) continue;
      const float d = frames.depth[i](x, y);
      if (d <= 0.0f || std::abs(d - p.z()) > 0.01f) continue;
      std::array<double, 6> pair{};
      for (int c = 0; c < 3; ++c) {
        pair[static_cast<std::size_t>(c)] = mesh.log_reflectance[v][c];
        pair[static_cast<std::size_t>(3 + c)] = safe_log(frames.albedo[i](x, y, c));
      }
      pairs.push_back(pair);
      break;
    }
  }
  double offset[3] = {0, 0, 0};
  for (const auto& p : pairs)
    for (int c = 0; c < 3; ++c) offset[c] += p[static_cast<std::size_t>(3 + c)] - p[static_cast<std::size_t>(c)];
  for (double& o : offset) o /= std::max<std::size_t>(1, pairs.size());
  double error = 0.0;
  for (const auto& p : pairs)
    for (int c = 0; c < 3; ++c)
      error += std::abs(p[static_cast<std::size_t>(c)] + offset[c] - p[static_cast<std::size_t>(3 + c)]);
  return {{"vertices", mesh.positions.size()}, {"compared", pairs.size()},
          {"mean_abs_log_error", pairs.empty() ? 0.0 : error / (3.0 * static_cast<double>(pairs.size()))}};
}

// The same measure for the frames' own albedo (pixels with depth, frames with truth): what the
// mesh's error compares to.
double frame_albedo_log_error(const Frames& frames, const Run& run) {
  double offset[3] = {0, 0, 0}, error = 0.0;
  std::size_t n = 0;
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < frames.color.size(); ++i) {
      if (frames.albedo[i].empty()) continue;
      const ImageF& predicted = run.frames[i].decomposition.albedo;
      for (std::size_t k = 0; k < predicted.pixel_count(); ++k) {
        if (frames.depth[i].data()[k] <= 0.0f) continue;
        for (int c = 0; c < 3; ++c) {
          const double d = safe_log(frames.albedo[i].data()[3 * k + c]) - safe_log(predicted.data()[3 * k + c]);
          if (pass == 0) offset[c] += d;
          else error += std::abs(d - offset[c]);
        }
        n += pass == 0;
      }
    }
    if (pass == 0)
      for (double& o : offset) o /= static_cast<double>(std::max<std::size_t>(1, n));
  }
  return error / (3.0 * static_cast<double>(std::max<std::size_t>(1, n)));
}

// Standard deviation of log shading over a frame's pixels where `region` is set.
double log_spread(const ImageF& shading, const ImageU8& region) {
  double sum = 0.0, sq = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < region.pixel_count(); ++k) {
    if (!region.data()[k]) continue;
    const double s = safe_log(shading.data()[k]);
    sum += s, sq += s * s, ++n;
  }
  if (n < 2) return 0.0;
  const double mean = sum / static_cast<double>(n);
  return std::sqrt(std::max(0.0, sq / static_cast<double>(n) - mean * mean));
}

// In every frame whose projected stroke has at least `min_pixels` pixels: the log-shading spread
// there with the stroke against the run without strokes.
json stroke_effect(const Run& with, const Run& without, std::size_t min_pixels) {
  json per_frame = json::array();
  std::vector<double> ratios;
  for (std::size_t i = 0; i < with.frames.size(); ++i) {
    const strokes::StrokeMap& map = with.frames[i].strokes;
    if (map.empty()) continue;
    ImageU8 region(map.width(), map.height(), 1, 0);
    std::size_t n = 0;
    for (std::size_t k = 0; k < region.pixel_count(); ++k) n += region.data()[k] = map.id.data()[k] == 1 && map.weight.data()[k] >= 1.0f;
    if (n < min_pixels) continue;
    const double a = log_spread(with.frames[i].decomposition.shading, region);
    const double b = log_spread(without.frames[i].decomposition.shading, region);
    ratios.push_back(b / std::max(a, 1e-9));
    per_frame.push_back({{"frame", i}, {"pixels", n}, {"spread_with", a}, {"spread_without", b}});
  }
  const double worst = ratios.empty() ? 0.0 : *std::min_element(ratios.begin(), ratios.end());
  return {{"frames_seeing_it", ratios.size()}, {"median_ratio", median(ratios)}, {"worst_ratio", worst},
          {"per_frame", per_frame}};
}

json timings(const std::vector<video::FrameResult>& frames) {
  video::VideoSummary summary;
  for (const video::FrameResult& f : frames) summary.add(f);
  const video::StageSeconds m = summary.median();
  return {{"track", 1e3 * m.track}, {"raycast", 1e3 * m.raycast}, {"stroke_map", 1e3 * m.stroke_map},
          {"decompose", 1e3 * m.decompose}, {"decompose_warm", 1e3 * summary.median_warm_decompose()},
          {"decompose_cold", 1e3 * summary.median_cold_decompose()}, {"fuse", 1e3 * m.fuse}, {"total", 1e3 * m.total}};
}

// A constant-shading stroke along the second row of the colour chart, drawn on frame 0.
io::Stroke chart_stroke(const fs::path& folder, const Frames& frames) {
  std::ifstream in(folder / "scene_info.json");
  const json info = json::parse(in);
  auto centre = [&](int index) {
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (const auto& corner : info["chart"]["patches"][static_cast<std::size_t>(index)]["corners_world"])
      c += Eigen::Vector3f(corner[0].get<float>(), corner[1].get<float>(), corner[2].get<float>()) / 4.0f;
    return c;
  };
  io::Stroke stroke;
  stroke.type = io::StrokeType::kConstantShading;
  stroke.frame = 0;
  const Rigid3f camera_from_world = frames.truth.front().inverse();
  const Eigen::Vector3f a = camera_from_world * centre(6), b = camera_from_world * centre(11);
  stroke.points = {frames.camera.project(a), frames.camera.project(b)};
  // Half a patch (7 cm) high.
  stroke.radius_px = 0.5f * 0.07f * frames.camera.fx / a.z();
  return stroke;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Intrinsic video benchmark on the rendered room");
  fs::path data;
  int count = 40, width = 640, threads = 2;
  std::string poses = "groundtruth";
  fs::path json_path;
  app.add_option("--data", data,
                 "The synth-room folder of a data folder: the rendered room in TUM layout (rgb/, depth/, groundtruth.txt, "
                 "camera.json) with ground-truth albedo/ and shading/ EXRs and scene_info.json")
      ->required()->check(CLI::ExistingDirectory);
  app.add_option("--frames", count, "Frames from the start");
  app.add_option("--width", width, "640, 320 or 160 (the frames are halved to it)");
  app.add_option("--threads", threads, "Threads");
  app.add_option("--poses", poses, "groundtruth or track")->check(CLI::IsMember({"groundtruth", "track"}));
  app.add_option("--json", json_path, "Also write the results here");
  bool with_stroke_run = true;
  app.add_flag("!--no-stroke", with_stroke_run, "Skip the run with the chart stroke");
  video::VideoOptions fused;
  app.add_option("--warm-levels", fused.warm_levels, "Pyramid levels of frames started from the model");
  app.add_option("--w-stab", fused.solver.w_stab, "Weight of the stabilisation term");
  app.add_option("--warm-irls", fused.warm_irls_iterations, "IRLS iterations per level of warm frames");
  float voxel_size = fused.reconstruction.volume.voxel_size;
  app.add_option("--voxel-size", voxel_size, "Voxel edge, metres (truncation: 4 voxels)");
  app.add_option("--attribute-band", fused.reconstruction.volume.attribute_band_voxels,
                 "Attributes are fused within this many voxels of the surface");
  app.add_option("--full-confidence-weight", fused.full_confidence_weight, "Fused frames for B = 1");
  CLI11_PARSE(app, argc, argv);
  if (!check_data_folder("video_bench", data, {"rgb", "depth", "albedo", "shading"})) return 2;
  set_thread_count(threads);
  fused.reconstruction.volume.voxel_size = voxel_size;
  fused.reconstruction.volume.truncation = 4.0f * voxel_size;

  const Frames frames = load(data, count, width);
  const bool track = poses == "track";
  video::VideoOptions alone = fused;
  alone.fusion = false;
  const io::Stroke stroke = with_stroke_run ? chart_stroke(data, frames) : io::Stroke{};

  const Run with_fusion = run_video(frames, fused, track, {});
  const Run without_fusion = run_video(frames, alone, track, {});
  const Run with_stroke = with_stroke_run ? run_video(frames, fused, track, {stroke}) : Run{};

  json report = {
      {"data", data.string()},
      {"frames", frames.color.size()},
      {"width", frames.camera.width},
      {"height", frames.camera.height},
      {"threads", thread_count()},
      {"poses", poses},
      {"stability", {{"fusion", stability(frames, with_fusion)}, {"no_fusion", stability(frames, without_fusion)}}},
      {"albedo", {{"fusion", albedo_errors(frames, with_fusion)}, {"no_fusion", albedo_errors(frames, without_fusion)}}},
      {"mesh_albedo", {{"fusion", mesh_albedo(frames, with_fusion)}, {"no_fusion", mesh_albedo(frames, without_fusion)}}},
      {"frame_albedo_mean_abs_log_error",
       {{"fusion", frame_albedo_log_error(frames, with_fusion)}, {"no_fusion", frame_albedo_log_error(frames, without_fusion)}}},
      {"stroke", with_stroke_run ? json{{"brush", with_stroke.strokes.front().brief()},
                                        {"against_fusion", stroke_effect(with_stroke, with_fusion, 20)}}
                                  : json()},
      {"ms", {{"pass1", timings(with_fusion.first_pass_timing)}, {"pass2", timings(with_fusion.frames)},
              {"no_fusion", timings(without_fusion.frames)}}},
  };
  std::cout << report.dump(1) << "\n";
  if (!json_path.empty()) std::ofstream(json_path) << report.dump(1) << "\n";
  return 0;
}
