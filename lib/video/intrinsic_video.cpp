#include "intrinsic/video/intrinsic_video.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "intrinsic/core/timer.hpp"
#include "intrinsic/strokes/projection.hpp"

namespace intrinsic::video {
namespace {

using Clock = std::chrono::steady_clock;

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

// Foreground for a frame at a given pose (no ICP outlier mask): its depth and the model's
// differ by more than `distance`.
void depth_foreground(const ImageF& depth, const ImageF& model_depth, float distance, ImageU8& out) {
  out.reshape(depth.width(), depth.height(), 1);
  for (std::size_t k = 0; k < depth.pixel_count(); ++k) {
    const float observed = depth.data()[k], predicted = model_depth.data()[k];
    out.data()[k] = observed > 0.0f && predicted > 0.0f && std::abs(observed - predicted) > distance;
  }
}

// 1 where the model may speak for a pixel: it sees a surface there, the pixel is background and
// not on a discontinuity of the model's depth; else 0.
ImageF model_trust(const ImageF& model_depth, const ImageU8& foreground, float discontinuity) {
  ImageF trust(model_depth.width(), model_depth.height(), 1, 0.0f);
  parallel_for(model_depth.height(), [&](std::int64_t y0, std::int64_t y1) {
    for (int y = static_cast<int>(y0); y < y1; ++y)
      for (int x = 0; x < model_depth.width(); ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * model_depth.width() + x;
        trust.data()[k] = model_depth.data()[k] > 0.0f && foreground.data()[k] == 0 &&
                          !on_discontinuity(model_depth, x, y, discontinuity);
      }
  });
  return trust;
}

// B(x) of eq. 8: the trust, ramped by the fused reflectance weight; returns the pixels with B > 0.
std::int64_t confidence_of(const ImageF& trust, const ImageF& reflectance_weight, float full_weight, ImageF& out) {
  out = ImageF(trust.width(), trust.height(), 1, 0.0f);
  std::int64_t count = 0;
  for (std::size_t k = 0; k < trust.pixel_count(); ++k) {
    out.data()[k] = trust.data()[k] * std::min(1.0f, reflectance_weight.data()[k] / full_weight);
    count += out.data()[k] > 0.0f;
  }
  return count;
}

// The frame's log-reflectance where it describes the static surface (depth, background, no depth
// discontinuity), NaN elsewhere so that fusion skips it; returns the pixels kept.
std::int64_t fusable_log_reflectance(const solver::LogLayers& log, const ImageF& depth, const ImageU8* foreground,
                                     float discontinuity, ImageF& out) {
  out.reshape(depth.width(), depth.height(), 3);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return parallel_reduce(
      depth.height(), std::int64_t{0},
      [&](std::int64_t y0, std::int64_t y1) {
        std::int64_t kept = 0;
        for (int y = static_cast<int>(y0); y < y1; ++y)
          for (int x = 0; x < depth.width(); ++x) {
            const std::size_t k = static_cast<std::size_t>(y) * depth.width() + x;
            const bool usable = depth.data()[k] > 0.0f && (!foreground || foreground->data()[k] == 0) &&
                                !on_discontinuity(depth, x, y, discontinuity);
            kept += usable;
            for (int c = 0; c < 3; ++c) out.data()[3 * k + c] = usable ? log.r[c][k] : nan;
          }
        return kept;
      },
      [](std::int64_t a, std::int64_t b) { return a + b; });
}

tracking::ReconstructionOptions with_attributes(tracking::ReconstructionOptions options) {
  options.volume.attributes = true;
  return options;
}

solver::IntrinsicOptions warm_options(const VideoOptions& options) {
  solver::IntrinsicOptions warm = options.solver;
  if (options.warm_levels > 0) warm.levels = options.warm_levels;
  if (options.warm_irls_iterations > 0) warm.irls_iterations = options.warm_irls_iterations;
  return warm;
}

}  // namespace

void VideoOptions::validate() const {
  reconstruction.validate();
  solver.validate();
  require(warm_levels >= 0, "VideoOptions.warm_levels must be >= 0");
  require(warm_irls_iterations >= 0, "VideoOptions.warm_irls_iterations must be >= 0");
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
  result.index = reconstruction_.frames();

  // 1. Track.
  Clock::time_point stage = Clock::now();
  const bool first = result.index == 0;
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
  ws.problem.strokes = strokes::StrokeMap();
  if (has_model) {
    if (pose.tracked)
      ws.foreground = pose.icp.outlier_mask;
    else
      depth_foreground(depth, ws.model.depth, options_.foreground_distance, ws.foreground);
    result.foreground = ws.foreground;
    const ImageF trust = model_trust(ws.model.depth, ws.foreground, options_.discontinuity);
    if (options_.fusion) {
      result.model_pixels =
          confidence_of(trust, ws.model.reflectance_weight, options_.full_confidence_weight, result.confidence);
      result.warm = result.model_pixels > 0;
      if (!result.warm) result.confidence = ImageF();
    }
    if (options_.strokes && !table_.empty())
      ws.problem.strokes = strokes::project_strokes(ws.model.stroke_id, table_, trust);
  }
  result.seconds.stroke_map = seconds_since(stage);

  // 4. Decompose (eq. 3-8), from the fused reflectance where B > 0 (section 7).
  stage = Clock::now();
  ws.problem.image = rgb;
  // The model's images are lent to the problem for the solve, not copied.
  if (result.warm) {
    std::swap(ws.problem.reflectance_model, ws.model.log_reflectance);
    std::swap(ws.problem.model_confidence, result.confidence);
  }
  solver::IntrinsicSolver& solver = result.warm ? warm_solver_ : cold_solver_;
  solver.solve(ws.problem, result.decomposition);
  if (result.warm) {
    std::swap(ws.problem.reflectance_model, ws.model.log_reflectance);
    std::swap(ws.problem.model_confidence, result.confidence);
  }
  result.strokes = std::move(ws.problem.strokes);
  result.seconds.decompose = seconds_since(stage);

  // 5. Fuse the frame's log-reflectance where it describes the static surface, and the geometry.
  stage = Clock::now();
  if (!result.lost()) {
    result.fused_pixels = fusable_log_reflectance(result.decomposition.log, depth, has_model ? &ws.foreground : nullptr,
                                                  options_.discontinuity, ws.fused_log_reflectance);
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
