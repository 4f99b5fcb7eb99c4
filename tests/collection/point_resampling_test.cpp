#include "intrinsic/collection/point_resampling.hpp"

#include <gtest/gtest.h>

#include <set>

#include "collection/scene_fixture.hpp"

namespace intrinsic::collection {
namespace {

// Two photos of a flat grey image; points placed by hand on pixels.
PhotoCollection two_photos() {
  PhotoCollection collection;
  for (int k = 0; k < 3; ++k) {
    CollectionPhoto photo;
    photo.camera = {10, 10, 10.0f, 10.0f, 4.5f, 4.5f};
    photo.radiance = ImageF(10, 10, 3, 0.5f);
    collection.photos.push_back(photo);
  }
  collection.decomposed = {0, 1};
  return collection;
}

TEST(PointResampling, KeepsOnePointPerPixelPreferringTheOneSeenMost) {
  PhotoCollection collection = two_photos();
  // Points 0 and 1 share pixel 12 in photo 0; point 1 is seen by more photos.
  collection.points.resize(4, Eigen::Vector3f::Zero());
  collection.observations = {{{0, 12}, {1, 40}},
                             {{0, 12}, {1, 41}, {2, 5}},
                             {{0, 30}},
                             {{2, 7}}};  // seen by no decomposed photo
  const ResamplingResult result = resample_points(collection);
  EXPECT_EQ(result.selected, (std::vector<int>{1, 2}));
}

TEST(PointResampling, NoTwoSelectedPointsShareAPixelOfAnyDecomposedPhoto) {
  const auto rendered = test::render_collection({.width = 48, .height = 36, .focal = 40.0f, .point_spacing = 0.1});
  const PhotoCollection collection = rendered.collection({0, 1, 2, 3});
  const ResamplingResult result = resample_points(collection);
  ASSERT_GT(result.selected.size(), 50u);
  std::set<std::pair<int, int>> used;
  for (const int point : result.selected)
    for (const PointObservation& o : collection.observations[point])
      if (o.photo <= 3) {
        EXPECT_TRUE(used.insert({o.photo, o.pixel}).second) << "point " << point;
      }
}

TEST(PointResampling, DropsPointsOnStrongEdgesAndCapsTheCount) {
  PhotoCollection collection = two_photos();
  // A bright column at x = 5 in both decomposed photos: pixels beside it vary strongly.
  for (int k = 0; k < 2; ++k)
    for (int y = 0; y < 10; ++y)
      for (int c = 0; c < 3; ++c) collection.photos[k].radiance(5, y, c) = 1.0f;
  collection.points.resize(3, Eigen::Vector3f::Zero());
  collection.observations = {{{0, 4 + 10 * 2}, {1, 4 + 10 * 2}},   // next to the column
                             {{0, 1 + 10 * 7}, {1, 1 + 10 * 7}},   // flat
                             {{0, 2 + 10 * 1}, {1, 2 + 10 * 1}}};  // flat
  ResamplingOptions options;
  const ResamplingResult result = resample_points(collection, options);
  EXPECT_EQ(result.dropped_on_edges, 1u);
  EXPECT_EQ(result.selected, (std::vector<int>{1, 2}));
  options.max_points = 1;
  const ResamplingResult capped = resample_points(collection, options);
  EXPECT_EQ(capped.selected.size(), 1u);
  EXPECT_EQ(capped.dropped_over_limit, 1u);
}

}  // namespace
}  // namespace intrinsic::collection
