#include "intrinsic/video/intrinsic_video.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/strokes/projection.hpp"

namespace intrinsic::video {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// True where a 4-neighbour's depth differs from the pixel's by more than `ratio` of it, or is
// missing: the pixel lies on a depth discontinuity (or next to a hole).
bool on_discontinuity(const ImageF& depth, int x, int y, float ratio) {
  const float d = depth(x, y);
  const float limit = ratio * d;
  auto differs = [&](int u, int v) {
    if (!depth.contains(u, v)) return false;
    const float n = depth(u, v);
    return n <= 0.0f || std::abs(n - d) > limit;
  };
  return differs(x - 1, y) || differs(x + 1, y) || differs(x, y - 1) || differs(x, y + 1);
}

tracking::ReconstructionOptions with_attributes(tracking::ReconstructionOptions options) {
  options.volume.attributes = true;
  return options;
}

solver::IntrinsicOptions warm_options(const VideoOptions& options) {
  solver::IntrinsicOptions warm = options.solver;
  if (options.warm_levels > 0) warm.levels = options.warm_levels;
  return warm;
}

}  // namespace

void VideoOptions::validate() const {
  reconstruction.validate();
  solver.validate();
  require(warm_levels >= 0, "VideoOptions.warm_levels must be >= 0");
  require(std::isfinite(full_confidence_weight) && full_confidence_weight >= 1.0f,
          "VideoOptions.full_confidence_weight must be a finite number >= 1");
  require(std::isfinite(discontinuity) && discontinuity > 0.0f,
          "VideoOptions.discontinuity must be a finite number > 0");
  require(std::isfinite(foreground_distance) && foreground_distance > 0.0f,
          "VideoOptions.foreground_distance must be a finite number > 0");
  fill.validate();
}

std::string FrameResult::brief() const {
  std::size_t strokes_seen = 0;
  for (const std::size_t n : strokes.pixel_counts()) strokes_seen += n > 0;
  const std::string how = tracked ? "tracked " + tracking::to_string(tracking) : "placed";
  char text[256];
  std::snprintf(text, sizeof text, "frame %lld: %s, %s, %lld model px, %zu strokes seen, %lld fused px, %.1f ms",
                static_cast<long long>(index), how.c_str(), warm ? "warm" : "cold",
                static_cast<long long>(model_pixels), strokes_seen, static_cast<long long>(fused_pixels),
                1e3 * seconds.total);
  return text;
}

std::string StrokeResult::brief() const {
  std::string text = "stroke " + std::to_string(id) + ": " + brush.brief();
  if (fill) text += "; fill " + fill->brief();
  return text;
}

// Per-frame images kept between frames so that a stream allocates nothing after its first frame.
struct IntrinsicVideo::Workspace {
  volume::RaycastResult model;
  solver::IntrinsicProblem problem;
  ImageF fused_log_reflectance;
  ImageU8 foreground;
};

IntrinsicVideo::IntrinsicVideo(const PinholeCamera& camera, const VideoOptions& options,
                               const Rigid3f& first_world_from_camera)
    : options_(options),
      reconstruction_(camera, with_attributes(options.reconstruction), first_world_from_camera),
      cold_solver_(options.solver),
      warm_solver_(warm_options(options)),
      workspace_(std::make_unique<Workspace>()) {
  options_.reconstruction.volume.attributes = true;
  options_.validate();
}

IntrinsicVideo::~IntrinsicVideo() = default;
IntrinsicVideo::IntrinsicVideo(IntrinsicVideo&&) noexcept = default;
IntrinsicVideo& IntrinsicVideo::operator=(IntrinsicVideo&&) noexcept = default;

volume::RaycastResult IntrinsicVideo::render(const Rigid3f& world_from_camera) const {
  volume::RaycastOptions options = options_.reconstruction.raycast;
  options.attributes = true;
  return volume::raycast(volume(), camera(), world_from_camera, options);
}

volume::TriangleMesh IntrinsicVideo::mesh() const { return volume::extract_mesh(volume()); }

FrameResult IntrinsicVideo::add_frame(const ImageF& rgb, const ImageF& depth,
                                      const std::optional<Rigid3f>& world_from_camera) {
  const Clock::time_point start = Clock::now();
  const PinholeCamera& cam = camera();
  require(rgb.channels() == 3 && rgb.same_size(cam.width, cam.height),
          "IntrinsicVideo::add_frame: rgb must be a 3-channel image of the camera's size");
  require(depth.channels() == 1 && depth.same_size(cam.width, cam.height),
          "IntrinsicVideo::add_frame: depth must be a 1-channel image of the camera's size");
  Workspace& ws = *workspace_;
  FrameResult result;
  result.index = frames_++;

  // 1. Track.
  Clock::time_point stage = Clock::now();
  const bool first = reconstruction_.frames() == 0;
  const tracking::FrameResult pose =
      world_from_camera ? reconstruction_.place(*world_from_camera) : reconstruction_.track(depth);
  result.world_from_camera = pose.world_from_camera;
  result.tracked = pose.tracked;
  result.tracking = pose.icp.status;
  result.seconds.track = seconds_since(stage);

  // 2. The model seen from the frame's pose (nothing to see before the first integration).
  stage = Clock::now();
  const bool has_model = !first && !result.lost() && volume().block_count() > 0;
  if (has_model) {
    volume::RaycastOptions options = options_.reconstruction.raycast;
    options.attributes = true;
    volume::raycast(volume(), cam, result.world_from_camera, options, ws.model);
  }
  result.seconds.raycast = seconds_since(stage);

  // 3. Foreground, B(x) and the strokes this view sees.
  stage = Clock::now();
  const std::size_t pixels = depth.pixel_count();
  if (has_model) {
    if (pose.tracked) {
      ws.foreground = pose.icp.outlier_mask;
    } else {
      ws.foreground.reshape(cam.width, cam.height, 1);
      for (std::size_t k = 0; k < pixels; ++k) {
        const float observed = depth.data()[k], predicted = ws.model.depth.data()[k];
        ws.foreground.data()[k] = observed > 0.0f && predicted > 0.0f &&
                                  std::abs(observed - predicted) > options_.foreground_distance;
      }
    }
    result.foreground = ws.foreground;
  }
  const bool warm = has_model && options_.fusion;
  ImageF keep;  // 1 where the model may speak for the pixel (seen, background, no discontinuity)
  if (has_model) {
    keep = ImageF(cam.width, cam.height, 1, 0.0f);
    const ImageF& model_depth = ws.model.depth;
    parallel_for(cam.height, [&](std::int64_t y0, std::int64_t y1) {
      for (int y = static_cast<int>(y0); y < y1; ++y)
        for (int x = 0; x < cam.width; ++x) {
          const std::size_t k = static_cast<std::size_t>(y) * cam.width + x;
          keep.data()[k] = model_depth.data()[k] > 0.0f && ws.foreground.data()[k] == 0 &&
                           !on_discontinuity(model_depth, x, y, options_.discontinuity);
        }
    });
  }
  ws.problem.reflectance_model = ImageF();
  ws.problem.model_confidence = ImageF();
  if (warm) {
    ImageF confidence(cam.width, cam.height, 1, 0.0f);
    const float ramp = 1.0f / options_.full_confidence_weight;
    for (std::size_t k = 0; k < pixels; ++k) {
      const float b = keep.data()[k] * std::min(1.0f, ws.model.reflectance_weight.data()[k] * ramp);
      confidence.data()[k] = b;
      result.model_pixels += b > 0.0f;
    }
    result.warm = result.model_pixels > 0;
    if (result.warm) {
      ws.problem.reflectance_model = ws.model.log_reflectance;
      ws.problem.model_confidence = confidence;
      result.confidence = std::move(confidence);
    }
  }
  ws.problem.strokes = strokes::StrokeMap();
  if (has_model && options_.strokes && !table_.empty())
    ws.problem.strokes = strokes::project_strokes(ws.model.stroke_id, table_, keep);
  result.seconds.stroke_map = seconds_since(stage);

  // 4. Decompose (eq. 3-8), from the fused reflectance where B > 0 (section 7).
  stage = Clock::now();
  ws.problem.image = rgb;
  solver::IntrinsicSolver& solver = result.warm ? warm_solver_ : cold_solver_;
  solver.solve(ws.problem, result.decomposition);
  result.strokes = std::move(ws.problem.strokes);
  result.seconds.decompose = seconds_since(stage);

  // 5. Fuse the frame's log-reflectance where it describes the static surface, and the geometry.
  stage = Clock::now();
  if (!result.lost()) {
    ws.fused_log_reflectance.reshape(cam.width, cam.height, 3);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const solver::LogLayers& log = result.decomposition.log;
    std::int64_t fused = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * cam.width + x;
        const bool usable = depth.data()[k] > 0.0f && (ws.foreground.empty() || !has_model || ws.foreground.data()[k] == 0) &&
                            !on_discontinuity(depth, x, y, options_.discontinuity);
        fused += usable;
        for (int c = 0; c < 3; ++c) ws.fused_log_reflectance.data()[3 * k + c] = usable ? log.r[c][k] : nan;
      }
    result.fused_pixels = fused;
    volume::FrameAttributes attributes;
    attributes.log_reflectance = &ws.fused_log_reflectance;
    attributes.fuse_geometry = !geometry_frozen_;
    reconstruction_.integrate(depth, result.world_from_camera, attributes);
    result.integrated = true;
  }
  result.seconds.fuse = seconds_since(stage);
  result.seconds.total = seconds_since(start);
  return result;
}

StrokeResult IntrinsicVideo::add_stroke(const io::Stroke& stroke, const Rigid3f& world_from_camera) {
  require(!table_.full(), "IntrinsicVideo::add_stroke: the stroke table is full (" +
                              std::to_string(strokes::kMaxStrokes) + " strokes, ids are one byte)");
  require(stroke.radius_px > 0.0f && std::isfinite(stroke.radius_px),
          "IntrinsicVideo::add_stroke: radius_px must be a finite number > 0");
  require(!stroke.points.empty() || !stroke.pixels.empty(), "IntrinsicVideo::add_stroke: the stroke has no point");
  StrokeResult result;
  result.id = static_cast<std::uint8_t>(table_.size() + 1);
  volume::RaycastOptions options = options_.reconstruction.raycast;
  options.attributes = false;
  const volume::RaycastResult view = volume::raycast(volume(), camera(), world_from_camera, options);
  result.brush = strokes::paint_stroke(reconstruction_.volume(), stroke, result.id, view.depth, camera(),
                                       world_from_camera);
  if (stroke.fill) result.fill = strokes::flood_fill(reconstruction_.volume(), result.id, options_.fill);
  table_.add({stroke.type, stroke.color});
  return result;
}

}  // namespace intrinsic::video
