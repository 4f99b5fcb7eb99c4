#include "intrinsic/collection/reflectance_ratios.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "collection/scene_fixture.hpp"

namespace intrinsic::collection {
namespace {

using test::CollectionSpec;
using test::render_collection;

// Every candidate pair among the collection's ground points.
std::vector<PointPair> all_pairs(const PhotoCollection& collection) {
  std::vector<PointPair> pairs;
  for (int p = 0; p < static_cast<int>(collection.points.size()); ++p)
    for (int q = p + 1; q < static_cast<int>(collection.points.size()); q += 3) pairs.push_back({p, q});
  return pairs;
}

TEST(ReflectanceRatios, ReliablePairsRecoverTheTrueReflectanceRatioWithinTwoPercent) {
  const auto rendered = render_collection({});
  const PhotoCollection collection = rendered.collection({0});
  const std::vector<PointPair> pairs = all_pairs(collection);
  const RatioResult result = estimate_reflectance_ratios(collection, pairs);
  ASSERT_GT(result.reliable.size(), pairs.size() / 4);
  double worst = 0.0;
  for (const PairRatio& ratio : result.reliable) {
    const Eigen::Vector3d truth =
        rendered.scene.albedo(collection.points[ratio.q].cast<double>()).array() /
        rendered.scene.albedo(collection.points[ratio.p].cast<double>()).array();
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(std::exp(ratio.log_ratio[c]) / truth[c] - 1.0));
  }
  EXPECT_LT(worst, 0.02);
}

TEST(ReflectanceRatios, RejectsAPairStraddlingAShadowBoundary) {
  // The sun always comes from about +x, so the box's shadow falls toward -x in every photo.
  CollectionSpec spec;
  spec.azimuth_start = -0.35;
  spec.azimuth_range = 0.7;
  const auto rendered = render_collection(spec);
  const PhotoCollection collection = rendered.collection({0});
  const auto find_point = [&](const Eigen::Vector3f& where) {
    int best = -1;
    for (int i = 0; i < static_cast<int>(collection.points.size()); ++i)
      if (best < 0 || (collection.points[i] - where).norm() < (collection.points[best] - where).norm()) best = i;
    return best;
  };
  const int shadowed = find_point({-0.875f, 0.125f, 0.0f});  // just behind the box
  const int lit = find_point({-0.875f, 1.625f, 0.0f});       // beside the shadow
  const int lit_too = find_point({1.125f, 1.125f, 0.0f});
  // The shadowed point is in shadow in most photos, the others in none.
  int in_shadow = 0;
  for (std::size_t k = 0; k < rendered.photos.size(); ++k)
    if (!rendered.scene.visible(collection.points[shadowed].cast<double>(), Eigen::Vector3d::UnitZ(),
                                collection.points[shadowed].cast<double>() + 100.0 * rendered.suns[k].direction))
      ++in_shadow;
  ASSERT_GT(in_shadow, static_cast<int>(rendered.photos.size()) / 2);

  const std::vector<PointPair> pairs = {{std::min(lit, shadowed), std::max(lit, shadowed)},
                                        {std::min(lit, lit_too), std::max(lit, lit_too)}};
  const RatioResult result = estimate_reflectance_ratios(collection, pairs);
  EXPECT_EQ(result.rejected_spread, 1u);
  ASSERT_EQ(result.reliable.size(), 1u);
  EXPECT_EQ(result.reliable[0].p, pairs[1].p);
  EXPECT_EQ(result.reliable[0].q, pairs[1].q);
}

TEST(ReflectanceRatios, RejectsPairsSeenTogetherInTooFewPhotos) {
  const auto rendered = render_collection({});
  const PhotoCollection collection = rendered.collection({0});
  RatioOptions options;
  options.min_observations = static_cast<int>(rendered.photos.size()) + 1;
  const std::vector<PointPair> pairs = {{0, 1}, {2, 3}};
  const RatioResult result = estimate_reflectance_ratios(collection, pairs, {}, options);
  EXPECT_TRUE(result.reliable.empty());
  EXPECT_EQ(result.rejected_too_few, 2u);
}

TEST(ReflectanceRatios, AmbientOcclusionCorrectionMultipliesByTheAlphaRatio) {
  const auto rendered = render_collection({});
  const PhotoCollection collection = rendered.collection({0});
  const std::vector<PointPair> pairs = all_pairs(collection);
  const RatioResult plain = estimate_reflectance_ratios(collection, pairs);
  std::vector<float> alpha(collection.points.size(), 1.0f);
  const PairRatio& first = plain.reliable.front();
  alpha[first.p] = 0.5f;
  const RatioResult corrected = estimate_reflectance_ratios(collection, pairs, alpha);
  const auto same = std::find_if(corrected.reliable.begin(), corrected.reliable.end(),
                                 [&](const PairRatio& r) { return r.p == first.p && r.q == first.q; });
  ASSERT_NE(same, corrected.reliable.end());
  // Eq. 4: the ratio R(q)/R(p) is I(q)/I(p) · α(p)/α(q).
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(same->log_ratio[c], first.log_ratio[c] + std::log(0.5f), 1e-6);
}

}  // namespace
}  // namespace intrinsic::collection
