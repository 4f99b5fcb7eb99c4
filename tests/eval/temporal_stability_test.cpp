#include "intrinsic/eval/temporal_stability.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "eval/fixtures.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

using test::expect_error;
using test::image_from;

// Powers of two keep unprojection and projection exact: a camera step of 1/32 m along x moves a
// plane at 2 m by exactly 64·(1/32)/2 = 1 pixel.
PinholeCamera camera() { return {40, 30, 64.0f, 64.0f, 19.5f, 14.5f}; }
constexpr float kDepth = 2.0f;
constexpr float kMetresPerPixel = 1.0f / 32.0f;
const double kLog12 = std::log(1.2);

Rigid3f translated_by(const Rigid3f& base, float x) {
  return base * Eigen::Translation3f(x, 0.0f, 0.0f);
}

// Frame `pixels_moved` of a camera that slides along its x axis in front of the plane z = 2 m
// (in the coordinates of the first camera, whose pose is `base`). Albedo varies along the plane
// as exp(0.5·X)·(0.2, 0.4, 0.6), so its log is linear in X and bilinear interpolation of it is exact.
SequenceFrame frame(float pixels_moved, const Rigid3f& base = Rigid3f::Identity()) {
  const PinholeCamera cam = camera();
  const float offset = pixels_moved * kMetresPerPixel;
  SequenceFrame f;
  f.world_from_camera = translated_by(base, offset);
  f.depth = ImageF(cam.width, cam.height, 1, kDepth);
  f.albedo = image_from(cam.width, cam.height, 3, [&](int x, int, int c) {
    const double plane_x = (x - cam.cx) / cam.fx * kDepth + offset;
    return std::exp(0.5 * plane_x) * 0.2 * (c + 1);
  });
  return f;
}

void scale_albedo(SequenceFrame& f, double factor, int first_column = 0) {
  for (int y = 0; y < f.albedo.height(); ++y)
    for (int x = first_column; x < f.albedo.width(); ++x)
      for (int c = 0; c < 3; ++c) f.albedo(x, y, c) = static_cast<float>(f.albedo(x, y, c) * factor);
}

TEST(TemporalStability, IdenticalAlbedoScoresZeroAtSubPixelMotion) {
  const std::vector<SequenceFrame> frames = {frame(0.0f), frame(2.5f)};
  const TemporalStability s = temporal_stability(frames, camera());
  // Source columns 0..2 land left of -0.5 in the second frame.
  EXPECT_EQ(s.pairs, 1u);
  EXPECT_EQ(s.candidates, 40u * 30u);
  EXPECT_EQ(s.outside, 3u * 30u);
  EXPECT_EQ(s.occluded, 0u);
  EXPECT_EQ(s.raw.count, 37u * 30u);
  EXPECT_LT(s.raw.max, 1e-5);
  EXPECT_LT(s.scale_aligned.max, 1e-5);
  EXPECT_DOUBLE_EQ(s.raw.fraction_within, 1.0);
}

TEST(TemporalStability, GlobalScaleChangeIsRemovedByAlignment) {
  // A base pose with rotation checks the direction of the pose composition.
  const Rigid3f base = Rigid3f(Eigen::AngleAxisf(0.4f, Eigen::Vector3f(1, 2, 3).normalized())) *
                       Eigen::Translation3f(0.3f, -1.0f, 2.0f);
  std::vector<SequenceFrame> frames = {frame(0.0f, base), frame(2.0f, base)};
  scale_albedo(frames[1], 1.2);
  const TemporalStability s = temporal_stability(frames, camera());
  EXPECT_EQ(s.raw.count, 38u * 30u);
  EXPECT_NEAR(s.raw.mean, kLog12, 1e-5);
  EXPECT_NEAR(s.raw.median, kLog12, 1e-5);
  EXPECT_NEAR(s.raw.max, kLog12, 1e-5);
  EXPECT_EQ(s.raw.fraction_within, 0.0);  // log 1.2 = 0.18 > 0.1
  EXPECT_LT(s.scale_aligned.max, 1e-5);
  // s_0 − s_1 = log 1.2 with mean zero.
  ASSERT_EQ(s.frame_log_offsets.size(), 2u);
  EXPECT_NEAR(s.frame_log_offsets[0], kLog12 / 2, 1e-6);
  EXPECT_NEAR(s.frame_log_offsets[1], -kLog12 / 2, 1e-6);
}

TEST(TemporalStability, LocalChangeHandComputed) {
  // The second frame moved 2 px; its albedo is 1.2 times brighter from its column 20 on.
  // Source columns 2..39 land on columns 0..37: 38 x 30 correspondences, of which the 18 x 30
  // landing on columns 20..37 differ by log 1.2.
  std::vector<SequenceFrame> frames = {frame(0.0f), frame(2.0f)};
  scale_albedo(frames[1], 1.2, 20);
  const TemporalStability s = temporal_stability(frames, camera());
  const double n = 38 * 30, changed = 18 * 30;
  ASSERT_EQ(s.raw.count, 38u * 30u);
  EXPECT_NEAR(s.raw.mean, changed / n * kLog12, 1e-6);
  EXPECT_NEAR(s.raw.median, 0.0, 1e-6);  // more than half are unchanged
  EXPECT_NEAR(s.raw.fraction_within, (n - changed) / n, 1e-12);
  // The least-squares offset difference is the mean log ratio, d = changed/n · log 1.2; the
  // unchanged correspondences then err by d and the changed ones by log 1.2 − d.
  const double d = changed / n * kLog12;
  EXPECT_NEAR(s.frame_log_offsets[0] - s.frame_log_offsets[1], d, 1e-6);
  EXPECT_NEAR(s.scale_aligned.mean, ((n - changed) * d + changed * (kLog12 - d)) / n, 1e-6);
}

TEST(TemporalStability, OccludedAndInconsistentDepthIsRejected) {
  // An occluder 1 m away covers columns 10..14 of the second frame; column 20 is off by 1.5 %
  // (kept at the default 2 % tolerance), column 21 by 2.5 % (rejected).
  std::vector<SequenceFrame> frames = {frame(0.0f), frame(2.0f)};
  for (int y = 0; y < 30; ++y) {
    for (int x = 10; x <= 14; ++x) frames[1].depth(x, y) = 1.0f;
    frames[1].depth(20, y) = kDepth * 1.015f;
    frames[1].depth(21, y) = kDepth * 1.025f;
  }
  const TemporalStability s = temporal_stability(frames, camera());
  EXPECT_EQ(s.candidates, 1200u);
  EXPECT_EQ(s.outside, 60u);
  EXPECT_EQ(s.occluded, 6u * 30u);
  EXPECT_EQ(s.raw.count, 1200u - 60u - 180u);
  EXPECT_LT(s.raw.max, 1e-5);
}

TEST(TemporalStability, InvalidDepthAndMaskLimitTheSources) {
  std::vector<SequenceFrame> frames = {frame(0.0f), frame(2.0f)};
  frames[0].mask = image_from(40, 30, 1, [](int, int y, int) { return y < 10 ? 1.0 : 0.0; });
  for (int x = 0; x < 40; ++x) frames[0].depth(x, 0) = 0.0f;  // row 0 invalid
  const TemporalStability s = temporal_stability(frames, camera(), {.pixel_stride = 1});
  EXPECT_EQ(s.candidates, 9u * 40u);
  EXPECT_EQ(s.raw.count, 9u * 38u);
  const TemporalStability strided = temporal_stability(frames, camera(), {.pixel_stride = 2});
  EXPECT_EQ(strided.candidates, 4u * 20u);  // rows 2, 4, 6, 8; even columns
}

TEST(TemporalStability, FrameGapComparesEveryPairInReach) {
  // Three frames 2 px apart; the third is 1.2 times brighter. Pairs (0,1), (0,2), (1,2) with
  // 38, 36 and 38 matching columns; only pairs with frame 2 differ.
  std::vector<SequenceFrame> frames = {frame(0.0f), frame(2.0f), frame(4.0f)};
  scale_albedo(frames[2], 1.2);
  const TemporalStability consecutive = temporal_stability(frames, camera());
  EXPECT_EQ(consecutive.pairs, 2u);
  const TemporalStability s = temporal_stability(frames, camera(), {.max_frame_gap = 2});
  EXPECT_EQ(s.pairs, 3u);
  ASSERT_EQ(s.raw.count, (38u + 36u + 38u) * 30u);
  EXPECT_NEAR(s.raw.mean, (36.0 + 38.0) / (38.0 + 36.0 + 38.0) * kLog12, 1e-6);
  EXPECT_LT(s.scale_aligned.max, 1e-5);
  // s_0 = s_1, s_2 = s_0 − log 1.2, mean zero.
  EXPECT_NEAR(s.frame_log_offsets[0], kLog12 / 3, 1e-6);
  EXPECT_NEAR(s.frame_log_offsets[1], kLog12 / 3, 1e-6);
  EXPECT_NEAR(s.frame_log_offsets[2], -2 * kLog12 / 3, 1e-6);
  EXPECT_NE(s.brief().find("3 frame pairs"), std::string::npos) << s.brief();
}

TEST(TemporalStability, MisuseIsAClearError) {
  std::vector<SequenceFrame> frames = {frame(0.0f), frame(1.0f)};
  frames[1].depth = ImageF(20, 30, 1, 1.0f);
  expect_error<InvalidArgument>([&] { temporal_stability(frames, camera()); }, {"frames[1].depth", "20x30x1", "40x30x1"});
  frames[1] = frame(1.0f);
  frames[1].albedo = ImageF(40, 30, 1, 1.0f);
  expect_error<InvalidArgument>([&] { temporal_stability(frames, camera()); }, {"frames[1].albedo"});
  expect_error<InvalidArgument>([&] { temporal_stability(frames, camera(), {.max_frame_gap = 0}); },
                                {"TemporalStabilityOptions.max_frame_gap"});
}

}  // namespace
}  // namespace intrinsic::eval
