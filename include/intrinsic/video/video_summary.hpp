#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "intrinsic/video/intrinsic_video.hpp"

namespace intrinsic::video {

// Counts and per-stage median times over a run of frames (the paper's Table 1), gathered frame by
// frame: add() keeps eight numbers a frame, not the frames' images.
class VideoSummary {
 public:
  void add(const FrameResult& frame);

  std::int64_t frames() const { return frames_; }
  std::int64_t tracked_frames() const { return static_cast<std::int64_t>(track_.size()); }
  std::int64_t lost_frames() const { return lost_; }
  std::int64_t warm_frames() const { return static_cast<std::int64_t>(warm_decompose_.size()); }
  // Medians in seconds; `track` over the tracked frames only, 0 for a stage no frame ran.
  StageSeconds median() const;
  double median_warm_decompose() const;
  double median_cold_decompose() const;

  // "40 frames (39 warm, 0 lost), median ms: track 9.1, raycast 11.4, ..., total 101.8"
  std::string brief() const;

 private:
  std::int64_t frames_ = 0;
  std::int64_t lost_ = 0;
  std::vector<double> track_, raycast_, stroke_map_, decompose_, fuse_, total_;
  std::vector<double> warm_decompose_, cold_decompose_;
};

}  // namespace intrinsic::video
