#include "intrinsic/collection/coherent_decomposition.hpp"

#include <gtest/gtest.h>


#include "collection/scene_fixture.hpp"

namespace intrinsic::collection {
namespace {

TEST(CoherentDecomposition, CountsLayersAndEnergiesAreConsistent) {
  const auto rendered = test::render_collection({.width = 80, .height = 60, .focal = 66.0f, .point_spacing = 0.15});
  const PhotoCollection collection = rendered.collection({0, 3, 5});
  const CoherentResult result = decompose_collection(collection);
  const CoherentSummary& s = result.summary;
  EXPECT_EQ(s.counts.decomposed, 3u);
  EXPECT_EQ(s.counts.ratio_images, rendered.photos.size());
  EXPECT_EQ(s.counts.reconstructed, collection.points.size());
  EXPECT_LE(s.counts.selected, s.counts.reconstructed);
  EXPECT_GT(s.counts.selected, 50u);
  EXPECT_LE(s.counts.reliable_pairs, s.counts.candidate_pairs);
  EXPECT_GT(s.counts.reliable_pairs, s.counts.candidate_pairs / 3);
  EXPECT_GT(s.counts.coherence, 20u);
  ASSERT_EQ(s.illumination.energy.size(), 5u);  // initialisation + 4 sweeps
  for (std::size_t k = 1; k < 5; ++k) EXPECT_LE(s.illumination.energy[k], s.illumination.energy[k - 1]);
  ASSERT_EQ(result.albedo.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const int photo = collection.decomposed[k];
    const ImageF& radiance = collection.photos[photo].radiance;
    // radiance = albedo ⊙ illumination wherever the illumination is above the floor.
    for (std::size_t i = 0; i < radiance.size(); ++i)
      if (result.illumination[k].data()[i] > 1e-3f) {
        EXPECT_NEAR(result.albedo[k].data()[i] * result.illumination[k].data()[i], radiance.data()[i], 1e-5f);
      }
  }
}

TEST(CoherentDecomposition, AmbientOcclusionOptionRunsAndReportsItsStage) {
  const auto rendered = test::render_collection({.photos = 6, .width = 40, .height = 30, .focal = 34.0f});
  CoherentOptions options;
  options.ambient_occlusion = true;
  options.occlusion.rays = 16;
  const CoherentResult result = decompose_collection(rendered.collection({0, 1}), options);
  bool found = false;
  for (const auto& [stage, seconds] : result.summary.stage_seconds) found = found || stage == "ambient occlusion";
  EXPECT_TRUE(found);
  EXPECT_FALSE(result.summary.brief().empty());
}

}  // namespace
}  // namespace intrinsic::collection
