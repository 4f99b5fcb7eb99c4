#include "intrinsic/video/video_summary.hpp"

#include <cstdio>

#include "intrinsic/core/statistics.hpp"

namespace intrinsic::video {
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
  m.track = intrinsic::median(track_);
  m.raycast = intrinsic::median(raycast_);
  m.stroke_map = intrinsic::median(stroke_map_);
  m.decompose = intrinsic::median(decompose_);
  m.fuse = intrinsic::median(fuse_);
  m.total = intrinsic::median(total_);
  return m;
}

double VideoSummary::median_warm_decompose() const { return intrinsic::median(warm_decompose_); }
double VideoSummary::median_cold_decompose() const { return intrinsic::median(cold_decompose_); }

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
