#include "intrinsic/eval/cross_view_coherence.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "eval/fixtures.hpp"
#include "intrinsic/core/error.hpp"

namespace intrinsic::eval {
namespace {

using test::expect_error;

// Photos whose albedo is exp(log_value) at the listed pixels and 1 elsewhere.
struct Sample {
  int photo;
  int x, y;
  double log_value;
};

std::vector<ImageF> photos(int count, std::initializer_list<Sample> samples, int channels = 1) {
  std::vector<ImageF> out(count, ImageF(6, 5, channels, 1.0f));
  for (const Sample& s : samples)
    for (int c = 0; c < channels; ++c) out[s.photo](s.x, s.y, c) = static_cast<float>(std::exp(s.log_value));
  return out;
}

PointTrack track(std::initializer_list<TrackObservation> observations) { return {observations}; }

TEST(CrossViewCoherence, HandComputedSpreads) {
  // Track A: logs 0, 0.2, 0.4 -> population std sqrt(0.08/3). Track B: photo 0 between pixels
  // (1,1) and (2,1), logs 0 and 0.2, interpolated in the log domain to 0.1, and photo 1 at 0.1 ->
  // spread 0 (interpolating the linear values would give log((1 + e^0.2)/2) = 0.1005). Track C
  // has one observation and is skipped.
  const std::vector<ImageF> albedos =
      photos(3, {{0, 3, 3, 0.0}, {1, 2, 2, 0.2}, {2, 0, 4, 0.4}, {0, 2, 1, 0.2}, {1, 4, 0, 0.1}});
  const std::vector<PointTrack> tracks = {
      track({{0, {3.0f, 3.0f}}, {1, {2.0f, 2.0f}}, {2, {0.0f, 4.0f}}}),
      track({{0, {1.5f, 1.0f}}, {1, {4.0f, 0.0f}}}),
      track({{2, {1.0f, 1.0f}}}),
  };
  const CrossViewCoherence c = cross_view_coherence(albedos, tracks);
  EXPECT_EQ(c.tracks_used, 2u);
  EXPECT_EQ(c.tracks_skipped, 1u);
  const double a = std::sqrt(0.08 / 3.0);
  EXPECT_NEAR(c.raw.max, a, 1e-6);
  EXPECT_NEAR(c.raw.mean, a / 2.0, 1e-6);
  EXPECT_NEAR(c.raw.median, a / 2.0, 1e-6);  // mean of the two
  EXPECT_DOUBLE_EQ(c.raw.fraction_within, 0.5);
}

TEST(CrossViewCoherence, PerPhotoScaleIsRemovedByAlignment) {
  // Coherent base logs 0.5 (track A, photos 0-2), -0.2 (B, photos 0-1), 0.1 (D, photos 1-2),
  // with photo offsets o = (0, 0.3, -0.6). Photo 3 is in no track.
  const double o[3] = {0.0, 0.3, -0.6};
  const std::vector<ImageF> albedos = photos(4, {{0, 0, 0, 0.5 + o[0]}, {1, 0, 0, 0.5 + o[1]}, {2, 0, 0, 0.5 + o[2]},
                                                 {0, 1, 0, -0.2 + o[0]}, {1, 1, 0, -0.2 + o[1]},
                                                 {1, 2, 0, 0.1 + o[1]}, {2, 2, 0, 0.1 + o[2]}});
  const std::vector<PointTrack> tracks = {
      track({{0, {0, 0}}, {1, {0, 0}}, {2, {0, 0}}}),
      track({{0, {1, 0}}, {1, {1, 0}}}),
      track({{1, {2, 0}}, {2, {2, 0}}}),
  };
  const CrossViewCoherence c = cross_view_coherence(albedos, tracks);
  // A: (0.5, 0.8, -0.1), deviations (0.1, 0.4, -0.5) -> sqrt(0.42/3); B: ±0.15; D: ±0.45.
  EXPECT_NEAR(c.raw.mean, (std::sqrt(0.14) + 0.15 + 0.45) / 3.0, 1e-6);
  EXPECT_NEAR(c.raw.median, std::sqrt(0.14), 1e-6);
  EXPECT_LT(c.scale_aligned.max, 1e-6);
  // s_k = mean(o) − o_k over the connected photos 0-2; the unconnected photo keeps 0.
  ASSERT_EQ(c.photo_log_offsets.size(), 4u);
  EXPECT_NEAR(c.photo_log_offsets[0], -0.1, 1e-6);
  EXPECT_NEAR(c.photo_log_offsets[1], -0.4, 1e-6);
  EXPECT_NEAR(c.photo_log_offsets[2], 0.5, 1e-6);
  EXPECT_NEAR(c.photo_log_offsets[3], 0.0, 1e-9);
}

TEST(CrossViewCoherence, ColourSpreadIsTheMeanOverChannels) {
  std::vector<ImageF> albedos(2, ImageF(3, 3, 3, 1.0f));
  albedos[1](1, 1, 0) = static_cast<float>(std::exp(0.2));
  albedos[1](1, 1, 1) = static_cast<float>(std::exp(0.4));
  // Channel stds 0.1, 0.2, 0 -> 0.1.
  const std::vector<PointTrack> tracks = {track({{0, {1, 1}}, {1, {1, 1}}})};
  EXPECT_NEAR(cross_view_coherence(albedos, tracks).raw.mean, 0.1, 1e-6);
}

TEST(CrossViewCoherence, BadTracksNameTheObservation) {
  const std::vector<ImageF> albedos = photos(2, {});
  const std::vector<PointTrack> bad_photo = {track({{0, {1, 1}}, {2, {1, 1}}})};
  expect_error<InvalidArgument>([&] { cross_view_coherence(albedos, bad_photo); },
                                {"tracks[0].observations[1]", "photo 2 is not one of the 2 photos"});
  const std::vector<PointTrack> bad_pixel = {track({{0, {1, 1}}}), track({{0, {1, 1}}, {1, {5.6f, 1}}})};
  expect_error<InvalidArgument>([&] { cross_view_coherence(albedos, bad_pixel); },
                                {"tracks[1].observations[1]", "outside photo 1 (6x5)"});
  std::vector<ImageF> mixed = photos(2, {});
  mixed[1] = ImageF(6, 5, 3);
  expect_error<InvalidArgument>([&] { cross_view_coherence(mixed, bad_photo); }, {"albedos[1]"});
  expect_error<InvalidArgument>([&] { cross_view_coherence(albedos, bad_photo, {.min_observations = 1}); },
                                {"min_observations"});
}

TEST(TracksFromColmap, MapsImagesToPhotosAndShiftsPixels) {
  io::ColmapModel model;
  for (std::uint32_t id : {5u, 9u, 11u}) {
    io::ColmapImage image;
    image.id = id;
    image.points2d.resize(3);
    image.points2d[2].xy = {10.5 + id, 20.5};
    model.images[id] = image;
  }
  io::ColmapPoint3D point;
  point.id = 7;
  point.track = {{5, 2}, {11, 2}, {9, 2}};
  model.points[7] = point;
  const std::uint32_t ids[] = {9, 5};  // image 11 is left out
  const std::vector<PointTrack> tracks = tracks_from_colmap(model, ids);
  ASSERT_EQ(tracks.size(), 1u);
  ASSERT_EQ(tracks[0].observations.size(), 2u);
  EXPECT_EQ(tracks[0].observations[0].photo, 1);  // image 5
  EXPECT_EQ(tracks[0].observations[0].pixel, Eigen::Vector2f(15.0f, 20.0f));
  EXPECT_EQ(tracks[0].observations[1].photo, 0);  // image 9
  EXPECT_EQ(tracks[0].observations[1].pixel, Eigen::Vector2f(19.0f, 20.0f));

  model.points[7].track.push_back({9, 3});
  expect_error<InvalidArgument>([&] { tracks_from_colmap(model, ids); }, {"point 7", "2D point 3"});
}

}  // namespace
}  // namespace intrinsic::eval
