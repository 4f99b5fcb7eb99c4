#include "intrinsic/video/video_summary.hpp"

#include <gtest/gtest.h>

namespace intrinsic::video {
namespace {

FrameResult frame(double decompose, bool warm, bool tracked, tracking::TrackingStatus status = tracking::TrackingStatus::kOk) {
  FrameResult f;
  f.warm = warm;
  f.tracked = tracked;
  f.tracking = status;
  f.seconds.track = tracked ? 0.010 : 0.0;
  f.seconds.raycast = 0.005;
  f.seconds.decompose = decompose;
  f.seconds.total = decompose + 0.015;
  return f;
}

TEST(VideoSummary, MediansAndCountsOverTheFrames) {
  VideoSummary summary;
  EXPECT_EQ(summary.median().total, 0.0);  // no frame: no stage ran
  summary.add(frame(0.100, false, false));
  summary.add(frame(0.060, true, true));
  summary.add(frame(0.080, true, true));
  summary.add(frame(0.070, true, true, tracking::TrackingStatus::kTooFewInliers));
  EXPECT_EQ(summary.frames(), 4);
  EXPECT_EQ(summary.tracked_frames(), 3);
  EXPECT_EQ(summary.lost_frames(), 1);
  EXPECT_EQ(summary.warm_frames(), 3);
  EXPECT_DOUBLE_EQ(summary.median().decompose, 0.075);  // mean of the middle two of 60, 70, 80, 100
  EXPECT_DOUBLE_EQ(summary.median_warm_decompose(), 0.070);
  EXPECT_DOUBLE_EQ(summary.median_cold_decompose(), 0.100);
  EXPECT_DOUBLE_EQ(summary.median().track, 0.010);  // the untracked first frame is not counted
  EXPECT_NE(summary.brief().find("4 frames (3 warm, 1 lost)"), std::string::npos) << summary.brief();
}

}  // namespace
}  // namespace intrinsic::video
