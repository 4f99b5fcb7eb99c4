#include "intrinsic/video/video_summary.hpp"

#include <algorithm>
#include <cstdio>

namespace intrinsic::video {
namespace {

double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  if (values.size() % 2 == 1) return *middle;
  return 0.5 * (*middle + *std::max_element(values.begin(), middle));
}

}  // namespace

void VideoSummary::add(const FrameResult& frame) {
  ++frames_;
  lost_ += frame.lost();
  if (frame.tracked) track_.push_back(frame.seconds.track);
  raycast_.push_back(frame.seconds.raycast);
  stroke_map_.push_back(frame.seconds.stroke_map);
  decompose_.push_back(frame.seconds.decompose);
  (frame.warm ? warm_decompose_ : cold_decompose_).push_back(frame.seconds.decompose);
  fuse_.push_back(frame.seconds.fuse);
  total_.push_back(frame.seconds.total);
}

StageSeconds VideoSummary::median() const {
  StageSeconds m;
  m.track = median_of(track_);
  m.raycast = median_of(raycast_);
  m.stroke_map = median_of(stroke_map_);
  m.decompose = median_of(decompose_);
  m.fuse = median_of(fuse_);
  m.total = median_of(total_);
  return m;
}

double VideoSummary::median_warm_decompose() const { return median_of(warm_decompose_); }
double VideoSummary::median_cold_decompose() const { return median_of(cold_decompose_); }

std::string VideoSummary::brief() const {
  const StageSeconds m = median();
  char text[256];
  std::snprintf(text, sizeof text,
                "%lld frames (%lld warm, %lld lost), median ms: track %.1f, raycast %.1f, stroke map %.1f, "
                "decompose %.1f, fuse %.1f, total %.1f",
                static_cast<long long>(frames_), static_cast<long long>(warm_frames()), static_cast<long long>(lost_),
                1e3 * m.track, 1e3 * m.raycast, 1e3 * m.stroke_map, 1e3 * m.decompose, 1e3 * m.fuse, 1e3 * m.total);
  return text;
}

}  // namespace intrinsic::video
