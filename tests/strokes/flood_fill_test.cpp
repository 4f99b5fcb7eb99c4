#include "intrinsic/strokes/flood_fill.hpp"

#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "intrinsic/core/error.hpp"
#include "intrinsic/core/parallel.hpp"
#include "plane_volume.hpp"

namespace intrinsic::strokes {
namespace {

using test::voxels_of;
using test::plane_volume;

const Eigen::Vector3f kWarm(0.6f, 0.3f, 0.2f), kCool(0.2f, 0.3f, 0.6f), kNearWarm(0.65f, 0.3f, 0.2f);

// Pixel columns x < 80 see world x < 0 on the plane; a voxel's reflectance comes from the pixel
// nearest its projection, so voxels of x index < 0 (centres at x <= -0.005 m, projecting to
// u <= 78.9) have the left reflectance and those of index >= 0 (u >= 80.1) the right one.
volume::TsdfVolume two_halves(const Eigen::Vector3f& left, const Eigen::Vector3f& right) {
  return plane_volume([&](int x) { return x < 80 ? left : right; });
}

// Voxels that carry reflectance (fused in the band), selected by a predicate on coordinates.
template <typename Predicate>
std::set<std::int64_t> reflectance_voxels(const volume::TsdfVolume& volume, Predicate&& keep) {
  std::set<std::int64_t> out;
  const volume::ConstVoxelArrays arrays = volume.arrays();
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i)
    if (arrays.weight[i] > 0 && arrays.reflectance_weight[i] > 0 && keep(volume.voxel_coordinates(i))) out.insert(i);
  return out;
}

// Seeds: the surface voxels with reflectance at x index -30 .. -29, y index -2 .. 1.
std::set<std::int64_t> seed(volume::TsdfVolume& volume, std::uint8_t id) {
  const std::set<std::int64_t> seeds = reflectance_voxels(volume, [](const Eigen::Vector3i& v) {
    return v.x() >= -30 && v.x() <= -29 && v.y() >= -2 && v.y() <= 1;
  });
  for (const std::int64_t i : seeds) volume.arrays().stroke_id[i] = id;
  return seeds;
}

TEST(FloodFill3d, StopsAtAReflectanceEdge) {
  volume::TsdfVolume volume = two_halves(kWarm, kCool);
  const std::set<std::int64_t> seeds = seed(volume, 1);
  ASSERT_FALSE(seeds.empty());
  const std::set<std::int64_t> left = reflectance_voxels(volume, [](const Eigen::Vector3i& v) { return v.x() < 0; });
  const std::set<std::int64_t> right = reflectance_voxels(volume, [](const Eigen::Vector3i& v) { return v.x() >= 0; });
  ASSERT_GT(left.size(), 1000u);
  ASSERT_GT(right.size(), 1000u);

  const FloodFillSummary summary = flood_fill(volume, 1);
  EXPECT_EQ(voxels_of(volume, 1), left);  // the whole left half, nothing of the right
  EXPECT_EQ(summary.seeds, static_cast<std::int64_t>(seeds.size()));
  EXPECT_EQ(summary.filled, static_cast<std::int64_t>(left.size() - seeds.size()));
  EXPECT_FALSE(summary.size_limit_reached);
  EXPECT_TRUE(summary.mean_reflectance.isApprox(kWarm, 1e-4f)) << summary.mean_reflectance.transpose();
  // The fill spreads one voxel a round: from x = -30 to x = -66 (the view's left edge, at
  // -79.5 / 120 m) at least 36 rounds.
  EXPECT_GE(summary.rounds, 36);
  EXPECT_NE(summary.brief().find(std::to_string(summary.filled) + " filled"), std::string::npos) << summary.brief();
  // Every filled voxel is a surface voxel.
  for (const std::int64_t i : voxels_of(volume, 1)) ASSERT_TRUE(test::is_surface_voxel(volume, i));
}

TEST(FloodFill3d, CrossesAnEdgeSmallerThanEpsilon) {
  // |(0.65, 0.3, 0.2) - (0.6, 0.3, 0.2)| = 0.05 < 0.1.
  volume::TsdfVolume volume = two_halves(kWarm, kNearWarm);
  seed(volume, 1);
  const std::set<std::int64_t> all = reflectance_voxels(volume, [](const Eigen::Vector3i&) { return true; });
  flood_fill(volume, 1);
  EXPECT_EQ(voxels_of(volume, 1), all);
  // With epsilon below the step it stops there again.
  volume::TsdfVolume narrow = two_halves(kWarm, kNearWarm);
  seed(narrow, 1);
  FloodFillOptions options;
  options.epsilon = 0.04f;
  flood_fill(narrow, 1, options);
  EXPECT_EQ(voxels_of(narrow, 1), reflectance_voxels(narrow, [](const Eigen::Vector3i& v) { return v.x() < 0; }));
}

TEST(FloodFill3d, NeitherTakesNorCrossesOtherStrokes) {
  volume::TsdfVolume volume = two_halves(kWarm, kNearWarm);
  // A wall of stroke 2 through the whole band at x index -20, between the seeds and the rest.
  std::set<std::int64_t> wall;
  for (std::int64_t i = 0; i < volume.voxel_count(); ++i)
    if (volume.voxel_coordinates(i).x() == -20) {
      volume.arrays().stroke_id[i] = 2;
      wall.insert(i);
    }
  seed(volume, 1);
  flood_fill(volume, 1);
  EXPECT_EQ(voxels_of(volume, 1), reflectance_voxels(volume, [](const Eigen::Vector3i& v) { return v.x() < -20; }));
  EXPECT_EQ(voxels_of(volume, 2), wall);
}

TEST(FloodFill3d, SameResultForAnyThreadCount) {
  std::vector<std::vector<std::uint8_t>> ids;
  std::vector<FloodFillSummary> summaries;
  for (const int threads : {1, 2}) {
    const ScopedThreadCount scope(threads);
    volume::TsdfVolume volume = two_halves(kWarm, kNearWarm);
    seed(volume, 1);
    FloodFillOptions options;
    options.max_size = 5000;  // cut inside a round: the cut must not depend on timing either
    summaries.push_back(flood_fill(volume, 1, options));
    const volume::ConstVoxelArrays arrays = std::as_const(volume).arrays();
    ids.emplace_back(arrays.stroke_id, arrays.stroke_id + arrays.count);
  }
  EXPECT_EQ(ids[0], ids[1]);
  EXPECT_EQ(summaries[0].filled, summaries[1].filled);
  EXPECT_EQ(summaries[0].rounds, summaries[1].rounds);
  EXPECT_TRUE(summaries[0].size_limit_reached);
}

TEST(FloodFill3d, MaxSizeStopsIt) {
  volume::TsdfVolume volume = two_halves(kWarm, kCool);
  const std::set<std::int64_t> seeds = seed(volume, 1);
  FloodFillOptions options;
  options.max_size = 100;
  const FloodFillSummary summary = flood_fill(volume, 1, options);
  EXPECT_EQ(summary.filled, 100);
  EXPECT_TRUE(summary.size_limit_reached);
  EXPECT_NE(summary.brief().find("size limit reached"), std::string::npos);
  const std::set<std::int64_t> filled = voxels_of(volume, 1);
  EXPECT_EQ(filled.size(), seeds.size() + 100);
  // The first rounds stay near the seeds, far from the right half.
  for (const std::int64_t i : filled) EXPECT_LT(volume.voxel_coordinates(i).x(), 0);
}

TEST(FloodFill3d, SeedsWithoutReflectanceFillNothing) {
  volume::TsdfVolume volume = two_halves(kWarm, kCool);
  // An allocated voxel far in front of the surface: observed free space, no reflectance.
  std::int64_t free_space = -1;
  for (std::int64_t i = 0; i < volume.voxel_count() && free_space < 0; ++i)
    if (volume.weight(i) > 0 && volume.arrays().reflectance_weight[i] == 0) free_space = i;
  ASSERT_GE(free_space, 0);
  volume.arrays().stroke_id[free_space] = 1;
  const FloodFillSummary summary = flood_fill(volume, 1);
  EXPECT_EQ(summary.seeds, 1);
  EXPECT_EQ(summary.filled, 0);
  EXPECT_EQ(voxels_of(volume, 1).size(), 1u);
}

TEST(FloodFill3d, RejectsBadArguments) {
  volume::TsdfVolume volume = two_halves(kWarm, kCool);
  FloodFillOptions options;
  options.epsilon = -1.0f;
  EXPECT_THROW(flood_fill(volume, 1, options), InvalidArgument);
  options = {};
  options.max_size = -1;
  EXPECT_THROW(flood_fill(volume, 1, options), InvalidArgument);
  EXPECT_THROW(flood_fill(volume, 0), InvalidArgument);
  volume::VolumeOptions bare = test::plane_options();
  bare.attributes = false;
  volume::TsdfVolume geometry_only(bare);
  EXPECT_THROW(flood_fill(geometry_only, 1), InvalidArgument);
}

// Two colour regions side by side: columns 0..9 warm, 10..19 cool, 10 rows.
ImageF two_regions() {
  ImageF image(20, 10, 3);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x)
      for (int c = 0; c < 3; ++c) image(x, y, c) = (x < 10 ? kWarm : kCool)[c];
  return image;
}

TEST(FloodFill2d, StaysInsideTheSeedsRegion) {
  const ImageF reflectance = two_regions();
  ImageU8 ids(20, 10, 1, 0);
  ids(3, 5) = 1;
  ids(4, 5) = 1;
  const FloodFillSummary summary = flood_fill(ids, 1, reflectance);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) EXPECT_EQ(ids(x, y), x < 10 ? 1 : 0) << x << "," << y;
  EXPECT_EQ(summary.seeds, 2);
  EXPECT_EQ(summary.filled, 98);
  // A round advances one step of the 8-neighbourhood: the farthest pixels of the region, (9, 0),
  // (9, 9) and (0, 0), are 5 steps (the Chebyshev distance) from the nearer seed.
  EXPECT_EQ(summary.rounds, 5);
  EXPECT_TRUE(summary.mean_reflectance.isApprox(kWarm));
}

TEST(FloodFill2d, MaskAndOtherStrokesExcludePixels) {
  const ImageF reflectance = two_regions();
  ImageU8 ids(20, 10, 1, 0);
  ids(2, 2) = 1;
  ids(0, 9) = 2;  // another stroke's pixel
  ImageF mask(20, 10, 1, 1.0f);
  for (int y = 0; y < 10; ++y) mask(6, y) = 0.0f;  // column 6 is not solved: a wall
  const FloodFillSummary summary = flood_fill(ids, 1, reflectance, {}, mask);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 20; ++x) {
      const int expected = (x == 0 && y == 9) ? 2 : x < 6 ? 1 : 0;
      EXPECT_EQ(ids(x, y), expected) << x << "," << y;
    }
  EXPECT_EQ(summary.filled, 6 * 10 - 2);
}

TEST(FloodFill2d, MaxSizeAndEpsilon) {
  const ImageF reflectance = two_regions();
  ImageU8 ids(20, 10, 1, 0);
  ids(0, 0) = 1;
  FloodFillOptions options;
  options.max_size = 3;  // round 1 reaches (1, 0), (0, 1), (1, 1): exactly 3
  FloodFillSummary summary = flood_fill(ids, 1, reflectance, options);
  EXPECT_EQ(summary.filled, 3);
  EXPECT_TRUE(summary.size_limit_reached);
  EXPECT_EQ(ids(1, 1), 1);
  EXPECT_EQ(ids(2, 0), 0);
  // |warm - cool| = 0.566: an epsilon above it takes the whole image.
  ImageU8 all(20, 10, 1, 0);
  all(0, 0) = 1;
  options = {};
  options.epsilon = 0.6f;
  summary = flood_fill(all, 1, reflectance, options);
  EXPECT_EQ(summary.filled, 199);
}

}  // namespace
}  // namespace intrinsic::strokes
