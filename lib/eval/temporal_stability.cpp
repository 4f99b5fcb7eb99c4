#include "intrinsic/eval/temporal_stability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "bilinear.hpp"
#include "log_offsets.hpp"
#include "intrinsic/core/color.hpp"
#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"

namespace intrinsic::eval {
namespace {

void check_frames(std::span<const SequenceFrame> frames, const PinholeCamera& camera) {
  auto check = [&](bool ok, std::size_t f, const char* layer, const ImageF& image, const std::string& want) {
    if (!ok)
      throw InvalidArgument("temporal_stability: frames[" + std::to_string(f) + "]." + layer + " is " +
                            std::to_string(image.width()) + "x" + std::to_string(image.height()) + "x" +
                            std::to_string(image.channels()) + " but must be " + want);
  };
  const std::string size = std::to_string(camera.width) + "x" + std::to_string(camera.height);
  const int channels = frames.empty() ? 0 : frames[0].albedo.channels();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const SequenceFrame& frame = frames[f];
    check(frame.albedo.same_size(camera.width, camera.height) && (channels == 1 || channels == 3) &&
              frame.albedo.channels() == channels,
          f, "albedo", frame.albedo, size + " with 1 or 3 channels, as frames[0]");
    check(frame.depth.same_size(camera.width, camera.height) && frame.depth.channels() == 1, f, "depth",
          frame.depth, size + "x1");
    check(frame.mask.empty() || (frame.mask.same_size(camera.width, camera.height) && frame.mask.channels() == 1),
          f, "mask", frame.mask, "empty or " + size + "x1");
  }
}

// The correspondences of one source row.
struct RowResult {
  std::vector<float> deltas;  // channels values per correspondence
  std::size_t candidates = 0;
  std::size_t outside = 0;
  std::size_t occluded = 0;
  double difference_sum = 0.0;
};

struct PairResult {
  int source = 0;
  int target = 0;
  std::vector<float> deltas;
};

RowResult match_row(int y, const SequenceFrame& source, const ImageF& source_log, const SequenceFrame& target,
                    const ImageF& target_log, const Rigid3f& target_from_source, const PinholeCamera& camera,
                    const TemporalStabilityOptions& options) {
  RowResult row;
  const int channels = source_log.channels();
  for (int x = 0; x < camera.width; x += options.pixel_stride) {
    const float depth = source.depth(x, y);
    if (!(depth > 0.0f) || !std::isfinite(depth)) continue;
    if (!source.mask.empty() && !(source.mask(x, y) > 0.0f)) continue;
    ++row.candidates;
    const Eigen::Vector3f point = target_from_source * camera.unproject(static_cast<float>(x), static_cast<float>(y), depth);
    if (!(point.z() > 0.0f)) {
      ++row.outside;
      continue;
    }
    const Eigen::Vector2f pixel = camera.project(point);
    if (!camera.contains(pixel)) {
      ++row.outside;
      continue;
    }
    const detail::BilinearTaps taps(pixel.x(), pixel.y(), camera.width, camera.height);
    bool consistent = true;
    for (int k = 0; k < 4 && consistent; ++k) {
      if (taps.weight[k] == 0.0f) continue;
      const float seen = target.depth(taps.x[k], taps.y[k]);
      consistent = seen > 0.0f && std::abs(seen - point.z()) <=
                                      static_cast<float>(options.max_relative_depth_difference) * point.z();
    }
    if (!consistent) {
      ++row.occluded;
      continue;
    }
    for (int c = 0; c < channels; ++c) {
      const float delta = source_log(x, y, c) - taps.sample(target_log, c);
      row.deltas.push_back(delta);
      row.difference_sum += delta;
    }
  }
  return row;
}

// The error of each correspondence, mean_c |Δ_c + offset|.
void append_errors(const std::vector<float>& deltas, int channels, double offset, std::vector<float>& errors) {
  for (std::size_t k = 0; k < deltas.size(); k += channels) {
    double sum = 0.0;
    for (int c = 0; c < channels; ++c) sum += std::abs(deltas[k + c] + offset);
    errors.push_back(static_cast<float>(sum / channels));
  }
}

}  // namespace

void TemporalStabilityOptions::validate() const {
  require(max_frame_gap >= 1, "TemporalStabilityOptions.max_frame_gap must be >= 1, is " + std::to_string(max_frame_gap));
  require(max_relative_depth_difference > 0.0 && std::isfinite(max_relative_depth_difference),
          "TemporalStabilityOptions.max_relative_depth_difference must be > 0");
  require(tolerance >= 0.0 && std::isfinite(tolerance), "TemporalStabilityOptions.tolerance must be >= 0");
  require(pixel_stride >= 1, "TemporalStabilityOptions.pixel_stride must be >= 1, is " + std::to_string(pixel_stride));
}

TemporalStability temporal_stability(std::span<const SequenceFrame> frames, const PinholeCamera& camera,
                                     const TemporalStabilityOptions& options) {
  options.validate();
  camera.validate();
  check_frames(frames, camera);
  const int frame_count = static_cast<int>(frames.size());
  const int channels = frames.empty() ? 1 : frames[0].albedo.channels();

  TemporalStability result;
  detail::LogOffsetProblem offsets(frame_count);
  std::vector<PairResult> pairs;
  // Log albedo of the frames in the current window [i, i + max_frame_gap].
  std::vector<ImageF> logs(frames.size());
  for (int i = 0; i < frame_count; ++i) {
    if (i > 0) logs[i - 1] = ImageF();
    const int last = std::min(frame_count - 1, i + options.max_frame_gap);
    for (int f = i; f <= last; ++f)
      if (logs[f].empty()) logs[f] = log_image(frames[f].albedo);
    for (int j = i + 1; j <= last; ++j) {
      const Rigid3f target_from_source = frames[j].world_from_camera.inverse() * frames[i].world_from_camera;
      const int rows = (camera.height + options.pixel_stride - 1) / options.pixel_stride;
      std::vector<RowResult> row_results(rows);
      parallel_for(rows, [&](std::int64_t first, std::int64_t end) {
        for (std::int64_t r = first; r < end; ++r)
          row_results[r] = match_row(static_cast<int>(r) * options.pixel_stride, frames[i], logs[i], frames[j],
                                     logs[j], target_from_source, camera, options);
      });
      PairResult pair{i, j, {}};
      double difference_sum = 0.0;
      for (const RowResult& row : row_results) {
        pair.deltas.insert(pair.deltas.end(), row.deltas.begin(), row.deltas.end());
        result.candidates += row.candidates;
        result.outside += row.outside;
        result.occluded += row.occluded;
        difference_sum += row.difference_sum;
      }
      offsets.add_pairs(i, j, static_cast<double>(pair.deltas.size()), difference_sum);
      pairs.push_back(std::move(pair));
      ++result.pairs;
    }
  }

  result.frame_log_offsets = offsets.solve();
  std::vector<float> raw, aligned;
  for (const PairResult& pair : pairs) {
    append_errors(pair.deltas, channels, 0.0, raw);
    append_errors(pair.deltas, channels,
                  result.frame_log_offsets[pair.source] - result.frame_log_offsets[pair.target], aligned);
  }
  result.raw = summarize(raw, options.tolerance);
  result.scale_aligned = summarize(aligned, options.tolerance);
  return result;
}

std::string TemporalStability::brief() const {
  char text[256];
  std::snprintf(text, sizeof text,
                "%zu frame pairs, %zu correspondences (%zu outside, %zu occluded): mean |dlog albedo| %.4f "
                "(scale-aligned %.4f), median %.4f (%.4f), within tolerance %.1f %% (%.1f %%)",
                pairs, raw.count, outside, occluded, raw.mean, scale_aligned.mean, raw.median,
                scale_aligned.median, 100.0 * raw.fraction_within, 100.0 * scale_aligned.fraction_within);
  return text;
}

}  // namespace intrinsic::eval
